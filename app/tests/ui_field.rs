//! UI tests of the Local field (the World Magnetic Model where the user is) with
//! `egui_kittest`: the values shown are core's `geomag::wmm2025` at the same place and date
//! (core's model is checked against NOAA's published test values), bad input says why, the
//! Calibrate mode's known field starts at the expected field, and true north turns the shown
//! heading by the declination.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::field::{
    DATE_LABEL, DECLINATION_LABEL, LATITUDE_LABEL, LONGITUDE_LABEL, NO_LOCATION_MESSAGE,
    NORTH_LABEL,
};
use imulab_core::geomag::{self, Location, ModelField};

/// The date the tests pin (the app's default, today, moves).
const DATE: &str = "2026-06-01";

/// Tall enough that the side column shows the filters, the local field and the readouts without
/// scrolling.
fn harness() -> Harness<'static, ImulabApp> {
    let mut h = common::harness(ImulabApp::new_for_tests(), egui::vec2(1400.0, 2400.0));
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.run_steps(2);
    // The section starts closed.
    h.get_by_label(imulab_app::field::SECTION_HEADING).click();
    h.run_steps(2);
    h
}

/// Type `text` into the field labelled `label`, replacing what was there.
fn type_into(h: &mut Harness<'static, ImulabApp>, label: &str, text: &str) {
    common::replace_text(h, label, text);
}

fn set_place(h: &mut Harness<'static, ImulabApp>, lat: &str, lon: &str) {
    type_into(h, LATITUDE_LABEL, lat);
    type_into(h, LONGITUDE_LABEL, lon);
    type_into(h, DATE_LABEL, DATE);
}

/// Core's model at `lat`, `lon` (0 m) on [`DATE`]: the independent truth.
fn core_field(lat: f64, lon: f64) -> ModelField {
    let location = Location::from_degrees(lat, lon, 0.0).expect("a place on the globe");
    geomag::wmm2025(&location, geomag::parse_date(DATE).expect("a date")).expect("in range")
}

#[test]
fn no_location_says_so() {
    let h = harness();
    assert!(
        h.query_by_label(NO_LOCATION_MESSAGE).is_some(),
        "no place: the panel says the field is unknown"
    );
    assert!(h.query_by_label_contains("50.00 µT").is_none());
}

#[test]
fn typing_a_place_shows_the_models_field_with_its_uncertainty() {
    let mut h = harness();
    set_place(&mut h, "52.52", "13.405");
    let f = core_field(52.52, 13.405);
    let u = &f.uncertainty;
    let d = f.declination_rad().to_degrees();
    for text in [
        format!("{:.2} µT ± {:.2}", f.total_ut(), u.total_ut),
        format!("{:.2} µT ± {:.2}", f.horizontal_ut(), u.horizontal_ut),
        format!(
            "{:.1}° ± {:.1}°",
            f.inclination_rad().to_degrees(),
            u.inclination_rad.to_degrees()
        ),
        format!(
            "{:.1}° {} ± {:.1}°",
            d.abs(),
            if d >= 0.0 { "east" } else { "west" },
            u.declination_rad.to_degrees()
        ),
    ] {
        assert!(h.query_by_label(&text).is_some(), "shown: {text}");
    }
    assert!(h.query_by_label(NO_LOCATION_MESSAGE).is_none());
    // Berlin: about 50 µT, dipping about 68°, a few degrees east.
    assert!(
        (f.total_ut() - 50.0).abs() < 2.0 && (f.inclination_rad().to_degrees() - 68.0).abs() < 2.0
    );
    // Persisted with the other settings.
    let s = &h.state().settings().field;
    assert_eq!(
        (s.latitude_deg.as_str(), s.longitude_deg.as_str()),
        ("52.52", "13.405")
    );
}

#[test]
fn bad_places_and_dates_say_why() {
    let mut h = harness();
    set_place(&mut h, "95", "10");
    assert!(
        h.query_by_label_contains("off the globe").is_some(),
        "a latitude beyond 90° is refused"
    );
    type_into(&mut h, LATITUDE_LABEL, "north");
    assert!(h.query_by_label_contains("is not a number").is_some());
    type_into(&mut h, LATITUDE_LABEL, "10");
    type_into(&mut h, DATE_LABEL, "2041-03-01");
    assert!(
        h.query_by_label_contains("too far outside WMM2025's years (2025 to 2030)")
            .is_some(),
        "a date beyond the model is refused, and the model's years said"
    );
    type_into(&mut h, DATE_LABEL, "2031-03-01");
    assert!(
        h.query_by_label_contains("extrapolated").is_some(),
        "a date just past the model's years is warned about"
    );
    type_into(&mut h, DATE_LABEL, "2026-02-30");
    assert!(h.query_by_label_contains("is not a date").is_some());
}

#[test]
fn calibrate_known_field_starts_at_the_expected_field() {
    let mut h = harness();
    set_place(&mut h, "-33.869", "151.209");
    let f = core_field(-33.869, 151.209);
    h.get_by_label("Calibrate").click();
    h.run_steps(10);
    assert!(
        h.query_by_label_contains("Against the local field")
            .is_some(),
        "the fit is checked against the local field"
    );
    h.get_by_label("known field strength").click();
    for _ in 0..200 {
        h.run_steps(1);
        let done = h
            .state()
            .calibrate_mode()
            .report()
            .is_some_and(|r| (r.calibration.field_strength - f.total_ut()).abs() < 0.01);
        if done {
            break;
        }
    }
    let report = h.state().calibrate_mode().report().expect("a fit");
    assert!(
        (report.calibration.field_strength - f.total_ut()).abs() < 0.006,
        "known field {} = expected {}",
        report.calibration.field_strength,
        f.total_ut()
    );
    assert!(
        h.query_by_label_contains("known field = the expected field")
            .is_some(),
        "says where the value came from"
    );
}

/// The magnetic yaw of the orientation shown, degrees (the readouts' own Euler convention).
fn magnetic_yaw(h: &Harness<'static, ImulabApp>) -> f64 {
    let q = imulab_core::rotation::canonical(&h.state().current_earth_from_body());
    imulab_app::panels::readouts::euler_zyx_deg(&q).0
}

#[test]
fn true_north_turns_the_heading_by_the_declination() {
    let mut h = harness();
    common::settle_orientation(&mut h, 2);
    assert!(h.query_by_label("Yaw (magnetic)").is_some());
    set_place(&mut h, "52.52", "13.405");
    let decl = core_field(52.52, 13.405).declination_rad().to_degrees();
    let magnetic = magnetic_yaw(&h);
    let text = |deg: f64| imulab_app::learn::format_angle_deg(deg);
    assert!(
        h.query_by_label(&text(magnetic)).is_some(),
        "magnetic yaw shown"
    );

    h.get_by_label(NORTH_LABEL).click();
    h.run_steps(2);
    h.get_by_label("true north (local declination)").click();
    h.run_steps(2);
    assert!(
        h.query_by_label("Yaw (true)").is_some(),
        "the label says true"
    );
    assert!(h.query_by_label("Yaw (magnetic)").is_none());
    let wrap = |d: f64| (d + 540.0).rem_euclid(360.0) - 180.0;
    assert!(
        h.query_by_label(&text(wrap(magnetic + decl))).is_some(),
        "true yaw = magnetic {magnetic:.2} + declination {decl:.2}"
    );

    h.get_by_label(NORTH_LABEL).click();
    h.run_steps(2);
    h.get_by_label("true north (typed declination)").click();
    h.run_steps(2);
    type_into(&mut h, DECLINATION_LABEL, "-7.5");
    assert!(h.query_by_label("Yaw (true)").is_some());
    assert!(
        h.query_by_label(&text(wrap(magnetic - 7.5))).is_some(),
        "true yaw = magnetic − 7.5°"
    );
}

#[test]
fn the_learn_lesson_draws_the_field_at_the_users_place() {
    let mut h = harness();
    set_place(&mut h, "52.52", "13.405");
    h.get_by_label("Learn").click();
    h.run_steps(2);
    h.get_by_label("Earth's field").click();
    h.run_steps(2);
    let f = core_field(52.52, 13.405);
    assert!(
        h.query_by_label(imulab_app::learn::field::LESSON_HEADING)
            .is_some()
    );
    let down = format!("{:.2} µT ± {:.2}", f.down_ut(), f.uncertainty.down_ut);
    assert!(h.query_by_label(&down).is_some(), "down component {down}");
    h.get_by_label(imulab_app::learn::field::TO_IRON_LABEL)
        .click();
    h.run_steps(2);
    assert!(
        h.query_by_label(imulab_app::learn::field::LESSON_HEADING)
            .is_none(),
        "on to the hard- and soft-iron lesson"
    );
}

#[test]
fn with_true_north_the_3d_view_and_the_readout_show_the_same_yaw() {
    let mut h = harness();
    common::settle_orientation(&mut h, 2);
    set_place(&mut h, "52.52", "13.405");
    h.get_by_label(NORTH_LABEL).click();
    h.run_steps(2);
    h.get_by_label("true north (local declination)").click();
    h.run_steps(3);
    let decl = core_field(52.52, 13.405).declination_rad().to_degrees();
    let magnetic = magnetic_yaw(&h);
    let shown = imulab_core::rotation::canonical(&h.state().shown_earth_from_body());
    let view_yaw = imulab_app::panels::readouts::euler_zyx_deg(&shown).0;
    let wrap = |d: f64| (d + 540.0).rem_euclid(360.0) - 180.0;
    assert!(
        wrap(view_yaw - magnetic - decl).abs() < 1e-6,
        "the 3D view is turned by the declination: {view_yaw} vs {magnetic} + {decl}"
    );
    assert!(
        h.query_by_label(&imulab_app::learn::format_angle_deg(view_yaw))
            .is_some(),
        "the readout shows the 3D view's yaw {view_yaw:.2}"
    );
    // And the field was evaluated when its inputs changed, not every frame.
    let before = h.state().field_evaluations();
    h.run_steps(20);
    assert_eq!(h.state().field_evaluations(), before);
}
