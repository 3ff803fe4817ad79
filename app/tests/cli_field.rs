//! `imulab field`: the World Magnetic Model's field at a place, against NOAA's published
//! WMM2025 test values, and clear refusals for places and dates the model does not cover.

use std::process::{Command, Output};

fn field(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
        .arg("field")
        .args(args)
        .output()
        .expect("runs")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = field(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn the_json_has_every_documented_key_and_noaas_test_value() {
    // NOAA's first WMM2025 test value: 2025.0, 0 km, 80° N, 0° E: F 55178.5 nT, H 6523.2,
    // X 6521.6, Y 145.9, Z 54791.5, I 83.21°, D 1.28°.
    let v = json(&["--location", "80,0,0", "--date", "2025-01-01", "--json"]);
    for key in [
        "total_ut",
        "horizontal_ut",
        "north_ut",
        "east_ut",
        "down_ut",
        "inclination_deg",
        "declination_deg",
        "model",
        "date",
    ] {
        assert!(v.get(key).is_some(), "no {key} in {v}");
    }
    let num = |k: &str| v[k].as_f64().expect(k);
    assert_eq!(v["model"], "WMM2025");
    assert_eq!(v["date"], "2025-01-01");
    for (key, want) in [
        ("total_ut", 55.1785),
        ("horizontal_ut", 6.5232),
        ("north_ut", 6.5216),
        ("east_ut", 0.1459),
        ("down_ut", 54.7915),
    ] {
        assert!(
            (num(key) - want).abs() < 0.000_06,
            "{key} {} ≠ {want}",
            num(key)
        );
    }
    assert!((num("inclination_deg") - 83.21).abs() < 0.006);
    assert!((num("declination_deg") - 1.28).abs() < 0.006);
}

#[test]
fn southern_and_western_places_parse_and_default_to_today() {
    let v = json(&["--location", "-33.9,-70.6", "--json"]);
    assert!(v["down_ut"].as_f64().expect("down") < 0.0, "{v}");
    let date = v["date"].as_str().expect("date");
    assert_eq!(date.len(), 10, "{date}");
    let text = field(&["--location", "-33.9,-70.6,500", "--date", "2026-06-01"]);
    let text = String::from_utf8(text.stdout).expect("UTF-8");
    assert!(text.contains("33.9000° S, 70.6000° W"), "{text}");
    assert!(text.contains("declination"), "{text}");
}

#[test]
fn places_and_dates_the_model_does_not_cover_are_refused_with_the_reason() {
    for (args, needle) in [
        (&["--location", "95,0"][..], "off the globe"),
        (&["--location", "10,400"][..], "off the globe"),
        (&["--location", "10"][..], "LAT,LON"),
        (
            &["--location", "10,0,2000000"][..],
            "outside the model's range",
        ),
        (
            &["--location", "10,0", "--date", "2041-01-01"][..],
            "too far outside",
        ),
        (
            &["--location", "10,0", "--date", "2026-02-30"][..],
            "YYYY-MM-DD",
        ),
    ] {
        let out = field(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(out.stdout.is_empty(), "{args:?} printed a field");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // Outside the model's years but near them: the field, with a warning naming the years.
    let out = field(&["--location", "10,0", "--date", "2031-06-01"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("2025") && err.contains("2030"), "{err}");
}
