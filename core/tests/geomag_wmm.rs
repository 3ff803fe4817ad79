//! imulab's World Magnetic Model against two independent truths: the test values NOAA publishes
//! with WMM2025 (its `WMM2025COF` package's README, to the table's 0.1 nT and 0.01°), and
//! `pygeomag` at 120 pseudo-random places, heights and dates (`geomag_pygeomag.json`, written by
//! `benches/geomag/pygeomag_oracle.py`).

use imulab_core::geomag::{Location, ModelField, wmm2025};

fn field(lat_deg: f64, lon_deg: f64, alt_m: f64, year: f64) -> ModelField {
    let location = Location::from_degrees(lat_deg, lon_deg, alt_m).expect("a place on the globe");
    wmm2025(&location, year).expect("a date within the model's years")
}

/// NOAA's WMM2025 test values: date, height (km), latitude, longitude, X, Y, Z, H, F (nT),
/// inclination, declination (°).
const NOAA_TEST_VALUES: [[f64; 11]; 4] = [
    [
        2025.0, 0.0, 80.0, 0.0, 6521.6, 145.9, 54791.5, 6523.2, 55178.5, 83.21, 1.28,
    ],
    [
        2025.0, 0.0, -80.0, 240.0, 6117.5, 15751.9, -52022.5, 16898.1, 54698.2, -72.00, 68.78,
    ],
    [
        2027.5, 100.0, 80.0, 0.0, 6196.7, 233.8, 52670.5, 6201.1, 53034.3, 83.29, 2.16,
    ],
    [
        2027.5, 100.0, -80.0, 240.0, 5984.0, 14760.1, -49317.7, 15927.0, 51825.7, -72.10, 67.93,
    ],
];

#[test]
fn the_field_matches_noaas_published_test_values_to_their_last_digit() {
    for [year, h_km, lat, lon, x, y, z, h, f, incl, decl] in NOAA_TEST_VALUES {
        let m = field(lat, lon, h_km * 1000.0, year);
        // The table rounds to 0.1 nT and 0.01°: the model's value must round to it.
        let nt = [
            (m.north_ut() * 1e3, x, "X"),
            (m.east_ut() * 1e3, y, "Y"),
            (m.down_ut() * 1e3, z, "Z"),
            (m.horizontal_ut() * 1e3, h, "H"),
            (m.total_ut() * 1e3, f, "F"),
        ];
        for (got, want, name) in nt {
            assert!(
                (got - want).abs() <= 0.051,
                "{name} at {lat}°, {lon}°, {h_km} km, {year}: {got:.3} nT, NOAA {want}"
            );
        }
        let deg = [
            (m.inclination_rad().to_degrees(), incl, "I"),
            (m.declination_rad().to_degrees(), decl, "D"),
        ];
        for (got, want, name) in deg {
            assert!(
                (got - want).abs() <= 0.0051,
                "{name} at {lat}°, {lon}°, {h_km} km, {year}: {got:.4}°, NOAA {want}°"
            );
        }
    }
}

#[test]
fn the_field_matches_pygeomag_everywhere_on_the_globe() {
    let doc: serde_json::Value =
        serde_json::from_str(include_str!("geomag_pygeomag.json")).unwrap();
    let points = doc["points"].as_array().unwrap();
    assert_eq!(points.len(), 120);
    let get = |p: &serde_json::Value, k: &str| p[k].as_f64().unwrap();
    let mut worst_nt = 0.0_f64;
    let mut worst_deg = 0.0_f64;
    for p in points {
        let m = field(
            get(p, "latitude_deg"),
            get(p, "longitude_deg"),
            get(p, "altitude_m"),
            get(p, "decimal_year"),
        );
        let nt = [
            (m.north_ut() * 1e3, get(p, "north_nt")),
            (m.east_ut() * 1e3, get(p, "east_nt")),
            (m.down_ut() * 1e3, get(p, "down_nt")),
            (m.total_ut() * 1e3, get(p, "total_nt")),
        ];
        for (got, want) in nt {
            worst_nt = worst_nt.max((got - want).abs());
        }
        let deg = [
            (m.inclination_rad().to_degrees(), get(p, "inclination_deg")),
            (m.declination_rad().to_degrees(), get(p, "declination_deg")),
        ];
        for (got, want) in deg {
            worst_deg = worst_deg.max((got - want).abs());
        }
    }
    println!("against pygeomag: worst {worst_nt:.2e} nT, {worst_deg:.2e}°");
    // Two implementations of the same formulas in f64: they agree to rounding (the file keeps
    // 0.001 nT and 1e-6°).
    assert!(worst_nt < 0.01, "{worst_nt} nT");
    assert!(worst_deg < 1e-5, "{worst_deg}°");
}

#[test]
fn the_stated_uncertainty_is_the_models_and_grows_where_the_horizontal_field_is_weak() {
    let equator = field(0.0, 0.0, 0.0, 2026.0);
    let near_pole = field(85.0, 140.0, 0.0, 2026.0);
    assert!((equator.uncertainty.total_ut - 0.138).abs() < 1e-12);
    assert!((equator.uncertainty.inclination_rad.to_degrees() - 0.20).abs() < 1e-12);
    assert!(near_pole.uncertainty.declination_rad > 3.0 * equator.uncertainty.declination_rad);
    // The report's formula: 0.26° and 5417 nT / H degrees in quadrature.
    let h_nt = equator.horizontal_ut() * 1e3;
    let want = 0.26_f64.hypot(5417.0 / h_nt);
    assert!((equator.uncertainty.declination_rad.to_degrees() - want).abs() < 1e-9);
}

#[test]
fn the_field_is_finite_at_the_poles_and_on_the_date_line() {
    for (lat, lon) in [
        (90.0, 0.0),
        (-90.0, 0.0),
        (0.0, 180.0),
        (0.0, -180.0),
        (45.0, 360.0),
    ] {
        let m = field(lat, lon, 0.0, 2027.0);
        assert!(m.field_ned_ut.iter().all(|v| v.is_finite()), "{lat}, {lon}");
        assert!(
            (20.0..70.0).contains(&m.total_ut()),
            "{lat}, {lon}: {}",
            m.total_ut()
        );
    }
    let a = field(10.0, -180.0, 0.0, 2027.0);
    let b = field(10.0, 180.0, 0.0, 2027.0);
    assert!((a.field_ned_ut - b.field_ned_ut).norm() < 1e-9);
}
