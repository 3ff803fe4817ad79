//! UI tests of what a user reads off the screen: numbers that two places show agree, and
//! readouts say what they are (the playback time of a one-minute recording, the cloud's mean
//! beside the fitted hard iron, the Learn mode's recorded orientation in the readouts' north,
//! the field lesson's labels clear of each other on a phone).

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::{Command, LayoutReport};

/// The app with a generated recording of `n` samples at 50 Hz loaded, at `size`.
fn loaded(n: usize, size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "spin.csv".to_owned(),
        bytes: common::xio_csv(n, 50.0, 30.0).into_bytes(),
    });
    let mut h = common::harness(app, size);
    common::settle_orientation(&mut h, 2);
    h
}

#[test]
fn a_recording_of_59_98_seconds_lasts_1_00_0_not_0_60_0() {
    // 3000 samples at 50 Hz, like the demo: the last one at 59.98 s.
    let h = loaded(3000, egui::vec2(1280.0, 800.0));
    h.get_by_label_contains(" / 1:00.0");
    assert!(h.query_by_label_contains(" / 0:60.0").is_none());
}

/// The layout report of the next frame.
fn report(h: &mut Harness<'static, ImulabApp>) -> LayoutReport {
    let bridge = h.state().bridge();
    bridge.request_layout_report();
    h.run_steps(1);
    bridge.layout_report().expect("a report was asked for")
}

/// What the layout report of the next frame finds wrong.
fn problems(h: &mut Harness<'static, ImulabApp>) -> Vec<String> {
    report(h)
        .problems
        .iter()
        .map(|p| format!("{} at {:?}", p.what, p.rect))
        .collect()
}

#[test]
fn the_clouds_centre_is_said_to_be_the_box_centre_not_the_fitted_one() {
    // Beside the fit's hard iron (Calibrate) a bare "centre" reads as the fitted centre.
    let mut h = loaded(600, egui::vec2(1280.0, 800.0));
    for mode in ["Orientation", "Calibrate"] {
        h.state()
            .bridge()
            .send(Command::SetMode { name: mode.into() });
        h.run_steps(4);
        let labels: Vec<String> = report(&mut h).labels.into_iter().map(|l| l.what).collect();
        let headers: Vec<&String> = labels.iter().filter(|t| t.contains(" points")).collect();
        assert!(
            !headers.is_empty(),
            "{mode}: no cloud header in {labels:#?}"
        );
        for t in headers {
            assert!(t.contains("box centre ("), "{mode}: {t:?}");
        }
    }
}

#[test]
fn the_field_lessons_pictures_keep_their_texts_apart_and_inside_the_window() {
    // On a phone the two captions ran into each other and off the screen, the title into the
    // "true N" label; at every size the down part's label covered B's.
    for size in [
        egui::vec2(390.0, 844.0),
        egui::vec2(820.0, 1180.0),
        egui::vec2(1280.0, 800.0),
    ] {
        let mut h = loaded(600, size);
        h.state().bridge().send(Command::SetMode {
            name: "Learn".into(),
        });
        h.run_steps(2);
        h.get_by_label(imulab_app::learn::LearnTab::Field.label())
            .click();
        h.run_steps(3);
        let problems = problems(&mut h);
        assert!(problems.is_empty(), "{size:?}: {problems:#?}");
    }
}

/// Type `text` into the field labelled `label`, replacing what was there.
fn type_into(h: &mut Harness<'static, ImulabApp>, label: &str, text: &str) {
    common::replace_text(h, label, text);
}

#[test]
fn following_the_recording_in_learn_shows_the_readouts_true_heading() {
    use imulab_app::learn::quat_text;
    use imulab_core::rotation::convert::Representations;
    // Tall enough that the side column shows the local field without scrolling.
    let mut h = loaded(600, egui::vec2(1400.0, 2400.0));
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.run_steps(2);
    h.get_by_label(imulab_app::field::SECTION_HEADING).click();
    h.run_steps(2);
    h.get_by_label(imulab_app::field::NORTH_LABEL).click();
    h.run_steps(2);
    h.get_by_label("true north (typed declination)").click();
    h.run_steps(2);
    type_into(&mut h, imulab_app::field::DECLINATION_LABEL, "20");
    h.run_steps(2);
    assert!(h.query_by_label("Yaw (true)").is_some());
    let shown = h.state().shown_earth_from_body();
    let magnetic = h.state().current_earth_from_body();
    assert!(
        shown.angle_to(&magnetic) > 0.3,
        "the declination turns the view"
    );

    h.get_by_label("Learn").click();
    h.run_steps(2);
    h.get_by_label(imulab_app::learn::euler::FOLLOW_LABEL)
        .click();
    h.run_steps(3);
    let text = |q| quat_text(Representations::from_quat(q).quaternion_wxyz);
    assert!(
        h.query_all_by_label(&text(&shown)).count() >= 1,
        "Learn shows the readouts' (true-north) orientation {}",
        text(&shown)
    );
    assert!(
        h.query_by_label(&text(&magnetic)).is_none(),
        "not the magnetic one"
    );
}

#[test]
fn on_a_tablet_every_tap_target_is_a_fingers_height_and_the_layout_stays_sound() {
    use imulab_app::screen::MIN_TOUCH_TARGET;
    for size in [egui::vec2(768.0, 1024.0), egui::vec2(820.0, 1180.0)] {
        let mut h = loaded(600, size);
        for label in ["Calibrate", "Open…", "View", "Start", "Loop"] {
            let r = h.get_by_label(label).rect();
            assert!(
                r.height() >= MIN_TOUCH_TARGET - 0.5,
                "{size:?}: {label} is {r:?}"
            );
        }
        for mode in ["Orientation", "Calibrate", "Learn"] {
            h.state()
                .bridge()
                .send(Command::SetMode { name: mode.into() });
            h.run_steps(4);
            assert_eq!(report(&mut h).screen, "tablet");
            let problems = problems(&mut h);
            assert!(problems.is_empty(), "{mode} at {size:?}: {problems:#?}");
        }
    }
}
