//! Recording details and the warnings from loading it; while a live source is shown, the
//! source instead (the recording comes back when live mode is left).

use std::fmt::Write as _;

use imulab_core::formats::{FormatKind, UnitSource};

use crate::loaded_recording::LoadedRecording;
use crate::playback::LiveShown;

/// Heading of the panel while a live source is shown.
pub const LIVE_SOURCE_HEADING: &str = "Live source";

/// Draw the info panel contents: the live source the app left in memory
/// ([`LiveShown::store`]) if there is one, else `loaded`.
pub fn ui(ui: &mut egui::Ui, loaded: Option<&LoadedRecording>) {
    if let Some(live) = LiveShown::load(ui.ctx()) {
        live_ui(ui, &live);
        return;
    }
    ui.strong("Recording");
    let Some(loaded) = loaded else {
        ui.weak("Nothing loaded.");
        return;
    };
    let rec = &loaded.recording;
    egui::Grid::new("info_grid")
        .num_columns(2)
        .spacing([12.0, 2.0])
        .show(ui, |ui| {
            let rows = [
                ("File", loaded.name.clone()),
                ("Format", format_name(rec.format).to_owned()),
                ("Samples", rec.samples.len().to_string()),
                (
                    "Rate",
                    loaded
                        .rate_hz
                        .map_or_else(|| "unknown".to_owned(), |r| format!("{r:.2} Hz")),
                ),
                // As the playback bar's clock counts it.
                (
                    "Duration",
                    crate::format::seconds_text(loaded.duration_secs),
                ),
                ("Sensors", sensors_text(rec.sensors)),
            ];
            for (name, value) in rows {
                ui.weak(name);
                ui.label(value);
                ui.end_row();
            }
        });
    let units = [
        (
            "gyro",
            rec.units.gyro.as_ref(),
            rec.sample_and_hold.gyro.as_ref(),
        ),
        (
            "accel",
            rec.units.accel.as_ref(),
            rec.sample_and_hold.accel.as_ref(),
        ),
        (
            "mag",
            rec.units.mag.as_ref(),
            rec.sample_and_hold.mag.as_ref(),
        ),
    ];
    ui.add_space(6.0);
    ui.strong("Units in the file");
    egui::Grid::new("units_grid")
        .num_columns(2)
        .spacing([12.0, 2.0])
        .show(ui, |ui| {
            for (name, unit, hold) in units {
                let Some(unit) = unit else { continue };
                ui.weak(name);
                let mut text =
                    format!("{} · {}", unit.source_unit, source_name(unit.determined_by));
                if let Some(hold) = hold.filter(|h| h.sample_and_hold) {
                    match hold.effective_rate_hz {
                        Some(r) => {
                            let _ = write!(text, ", held, updates at {r:.1} Hz");
                        }
                        None => text.push_str(", held"),
                    }
                }
                ui.label(text)
                    .on_hover_text(unit.note.as_deref().unwrap_or(""));
                ui.end_row();
            }
        });
    ui.add_space(6.0);
    if rec.warnings.is_empty() {
        ui.weak("No warnings.");
    } else {
        // In the panel's own scroll area: a second one inside it would take the wheel.
        ui.strong(format!("Warnings ({})", rec.warnings_total));
        for w in &rec.warnings {
            ui.label(format!("• {w}"));
        }
    }
}

/// The live source: what it is, what arrives and how fast, the recording state.
fn live_ui(ui: &mut egui::Ui, live: &LiveShown) {
    ui.strong(LIVE_SOURCE_HEADING);
    egui::Grid::new("live_info_grid")
        .num_columns(2)
        .spacing([12.0, 2.0])
        .show(ui, |ui| {
            let mut rows = vec![
                ("Source", live.source.clone()),
                ("State", live.state.clone()),
                (
                    "Format",
                    live.format.map_or("detecting…", format_name).to_owned(),
                ),
                ("Samples received", live.samples.to_string()),
                (
                    "Rate",
                    live.rate_hz
                        .map_or_else(|| "measuring…".to_owned(), |r| format!("{r:.1} Hz")),
                ),
                (
                    "Recording",
                    live.recording_samples
                        .map_or_else(|| "no".to_owned(), |n| format!("{n} samples")),
                ),
            ];
            if live.device_orientations > 0 {
                rows.push(("Device orientations", live.device_orientations.to_string()));
            }
            rows.push(("Units", live_units(live.format).to_owned()));
            for (name, value) in rows {
                ui.weak(name);
                ui.add(egui::Label::new(value).wrap());
                ui.end_row();
            }
        });
    ui.add_space(6.0);
    ui.weak("The loaded recording is back when you close live mode.");
}

/// The units a live line format carries (the parser turns them into SI inside).
fn live_units(format: Option<FormatKind>) -> &'static str {
    match format {
        Some(FormatKind::MotionCal) => {
            "fixed by the protocol: Raw: in 1/16 °/s, 1/8192 g, 0.1 µT; Uni: rad/s, m/s², µT"
        }
        Some(FormatKind::XImu3Ascii) => {
            "fixed by the protocol: °/s, g; magnetometer in a.u. (1 ≈ the field at calibration)"
        }
        Some(FormatKind::AdafruitAhrs) => "orientation only",
        Some(FormatKind::XioCsv | FormatKind::GenericCsv | FormatKind::MagXyz) => {
            "from the header, or inferred from magnitudes"
        }
        None => "once the format is known",
    }
}

fn format_name(format: FormatKind) -> &'static str {
    match format {
        FormatKind::XioCsv => "x-io CSV",
        FormatKind::GenericCsv => "CSV with a header",
        FormatKind::MagXyz => "x,y,z magnetometer dump",
        FormatKind::MotionCal => "MotionCal serial log",
        FormatKind::XImu3Ascii => "x-IMU3 ASCII messages",
        FormatKind::AdafruitAhrs => "Adafruit AHRS orientation lines",
    }
}

fn source_name(source: UnitSource) -> &'static str {
    match source {
        UnitSource::Header => "from the header",
        UnitSource::Options => "from the options",
        UnitSource::Protocol => "fixed by the protocol",
        UnitSource::Inferred => "inferred from magnitudes",
        UnitSource::Unknown => "unknown",
        UnitSource::Synthesised => "synthesised",
    }
}

fn sensors_text(s: imulab_core::formats::Sensors) -> String {
    let names: Vec<&str> = [(s.gyro, "gyro"), (s.accel, "accel"), (s.mag, "mag")]
        .into_iter()
        .filter_map(|(present, name)| present.then_some(name))
        .collect();
    if names.is_empty() {
        "none".to_owned()
    } else {
        names.join(", ")
    }
}
