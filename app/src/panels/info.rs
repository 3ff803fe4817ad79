//! Recording details and the warnings from loading it.

use std::fmt::Write as _;

use imulab_core::formats::{FormatKind, UnitSource};

use crate::loaded_recording::LoadedRecording;

/// Draw the info panel contents.
pub fn ui(ui: &mut egui::Ui, loaded: Option<&LoadedRecording>) {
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
                ("Duration", format!("{:.2} s", loaded.duration_secs)),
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
        ui.strong(format!("Warnings ({})", rec.warnings_total));
        egui::ScrollArea::vertical()
            .id_salt("warnings")
            .max_height(160.0)
            .show(ui, |ui| {
                for w in &rec.warnings {
                    ui.label(egui::RichText::new(format!("• {w}")).small());
                }
            });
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
