//! The Calibrate mode's figures agree with each other on every panel, counts stay counts, the
//! guidance asks only what the data and the source allow, every layout keeps its parts on the
//! screen, and exports say where they went.
//!
//! Texts are read twice: from the accessibility tree (labels, buttons, progress bars) and from
//! what was painted (the point clouds' labels are painted text, not widgets).

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::{By, NodeT as _, Queryable as _};
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::calibrate::coverage::{SEND_CAL_NOT_READY_TEXT, SEND_CAL_READY_TEXT};
use imulab_app::calibrate::numbers::{
    Figures, fit_error_text, fmt_field, fmt_fit_error, fmt_rms, gaps_text, variance_text,
    wobble_text,
};
use imulab_app::calibrate::{
    CalibrateContext, CalibrateMode, CalibrateSource, FITS_HEADING, save_report_text,
};
use imulab_app::loaded_recording::LoadedRecording;
use imulab_app::panels::Action;
use imulab_core::calibration::SEND_CAL_ENABLE;
use imulab_core::formats::{ParseOptions, parse_bytes};
use nalgebra::UnitQuaternion;
use std::fmt::Write as _;

/// The texts painted in `shape` (and the shapes it groups).
fn painted(shape: &egui::Shape, out: &mut Vec<String>) {
    match shape {
        egui::Shape::Text(t) => out.push(t.galley.text().to_owned()),
        egui::Shape::Vec(v) => v.iter().for_each(|s| painted(s, out)),
        _ => {}
    }
}

/// Every text on screen: accessible labels and values, and every painted text.
fn screen_texts<State>(h: &Harness<'_, State>) -> Vec<String> {
    let mut texts: Vec<String> = h
        .query_all(By::new().include_labels())
        .flat_map(|n| {
            let node = n.accesskit_node();
            [node.label(), node.value()]
        })
        .flatten()
        .collect();
    for clipped in &h.output().shapes {
        painted(&clipped.shape, &mut texts);
    }
    texts
}

/// The numbers that follow `name ` in `text` (e.g. every "gaps 12.3" gives 12.3), except where
/// the word before `name` is one of `other_notions` (a figure of another computation, named
/// differently on purpose).
fn figures_named(text: &str, name: &str, other_notions: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    let lower = text.to_lowercase();
    let needle = format!("{name} ");
    let mut from = 0;
    while let Some(at) = lower.get(from..).and_then(|t| t.find(&needle)) {
        let start = from + at;
        from = start + needle.len();
        let before = lower.get(..start).unwrap_or("").trim_end();
        if other_notions.iter().any(|o| before.ends_with(o)) {
            continue;
        }
        let number: String = lower
            .get(from..)
            .unwrap_or("")
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        if !number.is_empty() {
            found.push(number);
        }
    }
    found
}

/// Asserts that every "gaps", "fit error", "variance", "wobble" and "residual RMS" on screen
/// is the fit's own figure, with the same decimals.
fn assert_figures_agree(texts: &[String], f: &Figures) {
    let checks = [
        ("gaps", format!("{:.1}", f.coverage.gaps_percent)),
        ("fit error", format!("{:.2}", f.fit_error_percent)),
        ("variance", format!("{:.1}", f.coverage.variance_percent)),
        ("wobble", format!("{:.1}", f.coverage.wobble_percent)),
        ("residual rms", fmt_rms(f.residual_rms)),
    ];
    for (name, expected) in &checks {
        let mut seen = 0;
        for text in texts {
            // "algebraic fit error" (before refinement) and the sphere fit's gaps that choose
            // the model are other computations, named so.
            for value in figures_named(text, name, &["algebraic", "sphere-fit"]) {
                assert_eq!(&value, expected, "{name} in {text:?}");
                seen += 1;
            }
        }
        assert!(seen >= 1, "{name} {expected} is shown: {texts:#?}");
    }
    // The Send Cal bars show the same texts as the numbers elsewhere.
    for t in [
        gaps_text(f.coverage.gaps_percent),
        variance_text(f.coverage.variance_percent),
        wobble_text(f.coverage.wobble_percent),
        fit_error_text(f.fit_error_percent),
    ] {
        assert!(
            texts.iter().any(|s| s.contains(&t)),
            "{t} on screen: {texts:#?}"
        );
    }
    // The verdict follows the thresholds shown.
    let t = SEND_CAL_ENABLE;
    let ready = f.coverage.gaps_percent < t.gaps_percent
        && f.coverage.variance_percent < t.variance_percent
        && f.coverage.wobble_percent < t.wobble_percent
        && f.fit_error_percent < t.fit_error_percent;
    assert_eq!(f.send_cal_ready, ready);
    let verdict = if ready {
        SEND_CAL_READY_TEXT
    } else {
        SEND_CAL_NOT_READY_TEXT
    };
    assert!(texts.iter().any(|s| s == verdict), "{verdict}");
    let other = if ready {
        SEND_CAL_NOT_READY_TEXT
    } else {
        SEND_CAL_READY_TEXT
    };
    assert!(!texts.iter().any(|s| s == other), "not both verdicts");
    // Where the gaps meet MotionCal's limit, the guidance says so rather than asking for more.
    if f.coverage.gaps_percent < t.gaps_percent {
        assert!(
            texts.iter().any(|s| s.contains("below MotionCal's")),
            "guidance agrees with the gap limit: {texts:#?}"
        );
    }
}

/// The app with the demo in the Calibrate mode, every comparison fit done.
fn app_in_calibrate(size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let mut h = common::harness(ImulabApp::new_for_tests(), size);
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".to_owned(),
    });
    h.run_steps(20);
    h
}

#[test]
fn every_panel_shows_the_same_figures_for_the_demo() {
    let h = app_in_calibrate(egui::vec2(1400.0, 900.0));
    let f = h
        .state()
        .calibrate_mode()
        .figures()
        .expect("the demo fits")
        .clone();
    let texts = screen_texts(&h);
    assert_figures_agree(&texts, &f);
    // The comparison table's chosen row is the same fit: its cells read the same figures.
    h.get_by_label(FITS_HEADING);
    for cell in [
        fmt_fit_error(f.fit_error_percent),
        fmt_rms(f.residual_rms),
        fmt_field(f.field_b),
    ] {
        assert!(texts.contains(&cell), "table cell {cell}");
    }
    // The demo has an accelerometer: the device pose guidance is there.
    h.get_by_label("Where to turn next");
}

/// A headerless dump of raw magnetometer counts (0.15 µT per count, as an ICM-20948), from
/// the demo's simulated motion.
fn counts_dump() -> LoadedRecording {
    let mut config = imulab_core::sim::demo_config();
    config.duration_secs = 60.0;
    config.rate_hz = 50.0;
    let out = imulab_core::sim::simulate(&config).expect("simulates");
    let mut text = String::new();
    for s in &out.samples {
        let m = s.mag_ut.expect("mag") / 0.15;
        let _ = writeln!(
            text,
            "{},{},{}",
            m.x.round() as i64,
            m.y.round() as i64,
            m.z.round() as i64
        );
    }
    let recording = parse_bytes(text.as_bytes(), &ParseOptions::default()).expect("parses");
    assert!(!recording.mag_is_scaled(), "headerless counts are not µT");
    LoadedRecording::new("counts.txt".to_owned(), recording, 5)
}

struct Direct {
    mode: CalibrateMode,
    loaded: LoadedRecording,
    source: CalibrateSource,
    actions: Vec<Action>,
}

fn direct(
    loaded: LoadedRecording,
    source: CalibrateSource,
    size: egui::Vec2,
) -> Harness<'static, Direct> {
    let mut h = Harness::builder().with_size(size).build_ui_state(
        |ui, d: &mut Direct| {
            let mut ctx = CalibrateContext {
                recording: Some(&d.loaded),
                playback_time_secs: 10.0,
                earth_from_body: UnitQuaternion::identity(),
                source: d.source,
                actions: &mut d.actions,
            };
            d.mode.ui(ui, &mut ctx);
        },
        Direct {
            mode: CalibrateMode::new(None),
            loaded,
            source,
            actions: Vec::new(),
        },
    );
    h.run_steps(20);
    h
}

#[test]
fn a_counts_dump_is_counts_everywhere_and_gets_no_device_pose() {
    let h = direct(
        counts_dump(),
        CalibrateSource::Recording,
        egui::vec2(1400.0, 900.0),
    );
    let f = h.state().mode.figures().expect("fits").clone();
    let texts = screen_texts(&h);
    assert_figures_agree(&texts, &f);
    for t in &texts {
        assert!(!t.contains("µT"), "no µT for counts: {t:?}");
    }
    // The clouds' painted labels name counts.
    assert!(
        texts
            .iter()
            .any(|t| t.contains("centre (") && t.ends_with("\u{a0}counts")),
        "cloud centre in counts: {texts:#?}"
    );
    // The clouds' spheres are the fit's, with its field strength in counts.
    let sphere = format!("B = {} counts", fmt_field(f.field_b));
    assert!(
        texts.contains(&sphere),
        "cloud sphere {sphere:?} in {texts:#?}"
    );
    // The known-field box offers the fitted B in counts, not 50.
    let field = format!("{} counts", fmt_field(f.field_b));
    assert!(
        texts.iter().any(|t| t == &field),
        "known field box shows {field}: {texts:#?}"
    );
    // Magnetometer only: the missing regions in words and on the map, no device pose.
    h.get_by_label("What is missing");
    assert!(h.query_by_label("Where to turn next").is_none());
    for t in &texts {
        assert!(!t.contains("side points along"), "no pose guidance: {t}");
        assert!(!t.contains("turn onto field"), "no pose overlay: {t}");
    }
}

#[test]
fn the_simulator_is_said_to_turn_by_itself() {
    let recording = parse_bytes(imulab_app::demo::DEMO_BYTES, &ParseOptions::default())
        .expect("the demo parses");
    let loaded = LoadedRecording::new("snapshot".to_owned(), recording, 2);
    let h = direct(
        loaded,
        CalibrateSource::Simulator,
        egui::vec2(1400.0, 900.0),
    );
    let texts = screen_texts(&h);
    if h.state()
        .mode
        .figures()
        .is_some_and(|f| f.coverage.region_counts.iter().any(|c| *c < 3))
    {
        assert!(
            texts.iter().any(|t| t.contains("turns by itself")),
            "{texts:#?}"
        );
    }
    for t in &texts {
        assert!(!t.contains("side points along"), "not turned by hand: {t}");
    }
}

/// The rectangle of the first widget labelled `label`.
fn rect_of<State>(h: &Harness<'_, State>, label: &str) -> egui::Rect {
    h.get_all_by_label(label)
        .next()
        .map_or_else(|| panic!("{label} on screen"), |n| n.rect())
}

#[test]
fn at_1366_by_768_the_fits_table_fits_and_export_is_at_the_top() {
    let h = app_in_calibrate(egui::vec2(1366.0, 768.0));
    let last_header = rect_of(&h, "residuals");
    let right_panel = rect_of(&h, "Send Cal thresholds");
    assert!(
        last_header.right() <= right_panel.left(),
        "the table's last column {last_header:?} ends before the right panel {right_panel:?}"
    );
    let export = rect_of(&h, "Export");
    assert!(
        export.bottom() < 768.0 * 0.6,
        "Export is near the top: {export:?}"
    );
}

#[test]
fn on_a_tablet_the_side_column_does_not_overlap_the_clouds() {
    let h = direct(
        counts_dump(),
        CalibrateSource::Recording,
        egui::vec2(768.0, 1024.0),
    );
    let side = rect_of(&h, "Send Cal thresholds");
    let cloud = rect_of(&h, "raw, with the fitted ellipsoid");
    assert!(side.right() <= cloud.left(), "{side:?} vs {cloud:?}");
    assert!(
        h.query_by_label(FITS_HEADING).is_some(),
        "the fits under the clouds"
    );
}

#[test]
fn on_a_phone_one_column_of_tabs_keeps_everything_on_screen() {
    let width = 390.0;
    let mut h = direct(
        counts_dump(),
        CalibrateSource::Recording,
        egui::vec2(width, 844.0),
    );
    for tab in ["Fit", "Clouds", "Coverage", "Export"] {
        let button = h.get_by_label(tab);
        assert!(
            button.rect().height() >= imulab_app::screen::MIN_TOUCH_TARGET,
            "{tab} is a tap target: {:?}",
            button.rect()
        );
        button.click();
        h.run_steps(4);
        for node in h.query_all(By::new()) {
            let node = node.accesskit_node();
            let Some(r) = node.bounding_box() else {
                continue;
            };
            let label = node.label().unwrap_or_default();
            assert!(
                r.x0 >= -0.5 && r.x1 <= f64::from(width) + 0.5,
                "{tab}: {label:?} at {r:?} is cut off"
            );
        }
    }
    // The Export tab holds the exports.
    h.get_by_label("JSON");
}

#[test]
fn an_export_says_where_the_file_went_or_why_not() {
    if std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some() {
        // A file chooser could open and wait for a person.
        println!("notice: a session bus is reachable, skipping the save");
        return;
    }
    let mut h = app_in_calibrate(egui::vec2(1400.0, 900.0));
    h.get_by_label("JSON").click();
    let name = imulab_app::calibrate::exports::ExportFormat::Json.file_name();
    let mut shown = None;
    for _ in 0..200 {
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(5));
        if let (_, Some(report)) = imulab_app::platform::last_save() {
            let text = save_report_text(&report);
            if h.query_all_by_label(&text).next().is_some() {
                shown = Some(text);
                break;
            }
        }
    }
    let text = shown.expect("the save's outcome is shown beside the buttons");
    assert!(text.contains(name), "{text}");
}
