//! Every format variant on small synthetic inputs with known values.
#![expect(
    clippy::format_push_string,
    reason = "test inputs are built with `push_str(&format!(..))` for readability"
)]

use imulab_core::formats::{
    AccelUnit, FormatKind, GyroUnit, MagUnit, ParseOptions, TimeSource, UnitSource, parse_bytes,
};

const DEG: f64 = std::f64::consts::PI / 180.0;
const G0: f64 = 9.806_65;

fn parse(text: &str) -> imulab_core::formats::Recording {
    parse_bytes(text.as_bytes(), &ParseOptions::default()).expect("parses")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

const XIO_HEADER: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),\
Magnetometer Y (uT),Magnetometer Z (uT)";

/// An x-io file of `n` rows at `rate_hz`, with smooth values.
fn xio(n: usize, rate_hz: f64) -> String {
    let mut s = format!("{XIO_HEADER}\n");
    for i in 0..n {
        let t = i as f64 / rate_hz;
        let w = (i as f64 * 0.1).sin();
        s.push_str(&format!(
            "{t},{},{},{},{},{},{},{},{},{}\n",
            10.0 * w,
            -5.0 * w,
            2.0,
            0.01 * w,
            0.02,
            0.99,
            20.0 + w,
            -3.0,
            -40.0
        ));
    }
    s
}

#[test]
fn xio_layout_converts_to_si() {
    let rec = parse(&xio(200, 100.0));
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert_eq!(rec.samples.len(), 200);
    let s = rec.samples[5];
    let w = (0.5f64).sin();
    assert!(close(s.time_secs, 0.05));
    let g = s.gyro_rad_per_s.expect("gyro");
    assert!(close(g.x, 10.0 * w * DEG) && close(g.z, 2.0 * DEG));
    let a = s.accel_m_per_s2.expect("accel");
    assert!(close(a.z, 0.99 * G0));
    let m = s.mag_ut.expect("mag");
    assert!(close(m.y, -3.0));
    assert!((rec.rate_hz().expect("rate") - 100.0).abs() < 1e-6);
    assert!(close(rec.duration_secs().expect("duration"), 1.99));
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    for n in [
        &rec.units.gyro,
        &rec.units.accel,
        &rec.units.mag,
        &rec.units.time,
    ] {
        assert_eq!(n.as_ref().expect("unit").determined_by, UnitSource::Header);
    }
}

#[test]
fn xio_subset_and_extra_columns() {
    let text = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Barometer (hPa)\n\
                0,1,2,3,1013\n0.01,1,2,3,1013\n0.02,1,2,3,1013\n";
    let rec = parse(text);
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert!(rec.sensors.gyro && !rec.sensors.accel && !rec.sensors.mag);
    assert_eq!(rec.samples.len(), 3);
    assert!(rec.samples[0].accel_m_per_s2.is_none());
    assert!(
        rec.warnings.iter().any(|w| w.contains("Barometer (hPa)")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn ximu3_inertial_with_microsecond_timestamps() {
    let mut text = String::from(
        "Timestamp (us),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
         Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)\n",
    );
    for i in 0..100u64 {
        // 50 Hz with one dropped sample (like the x-IMU3 example log).
        let t = 19_150_794 + i * 20_000 + if i >= 50 { 20_000 } else { 0 };
        text.push_str(&format!(
            "{t},0.013032,-0.038818,0.066303,0.000251,0.002156,0.996598\n"
        ));
    }
    let rec = parse(&text);
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert!(rec.sensors.gyro && rec.sensors.accel && !rec.sensors.mag);
    assert!(close(rec.samples[0].time_secs, 19.150_794));
    assert!((rec.rate_hz().expect("rate") - 50.0).abs() < 1e-6);
    assert_eq!(rec.timing.gaps, 1);
    assert_eq!(rec.timing.first_gaps[0].after_sample, 49);
    assert_eq!(rec.units.time.as_ref().expect("time").source_unit, "us");
}

#[test]
fn ximu3_magnetometer_in_arbitrary_units() {
    let text = "Timestamp (us),X (a.u.),Y (a.u.),Z (a.u.)\n\
                19146542,-0.173422,-0.415600,-1.137092\n\
                19195649,-0.173386,-0.407326,-1.137352\n";
    let rec = parse(text);
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert!(rec.sensors.mag && !rec.sensors.gyro);
    assert!(!rec.mag_is_scaled());
    let m = rec.samples[1].mag_ut.expect("mag");
    assert!(close(m.x, -0.173_386));
    assert!(
        rec.warnings.iter().any(|w| w.contains("arbitrary units")),
        "{:?}",
        rec.warnings
    );
    let json = serde_json::to_value(rec.summary()).expect("json");
    assert!(json["stats"]["mag_counts"].is_object(), "{json}");
    assert!(json["stats"].get("mag_ut").is_none());
}

/// A generic file: `n` rows at 200 Hz, accel in m/s², gyro in rad/s, mag in µT, no units.
fn generic(delim: &str, header: &[&str], n: usize) -> String {
    let mut s = header.join(delim);
    s.push('\n');
    for i in 0..n {
        let t = i as f64 * 0.005;
        let w = (i as f64 * 0.05).sin();
        // Rotating about z at up to 0.5 rad/s: the accelerometer's direction turns with it.
        let (sn, cs) = (0.5 * w).sin_cos();
        let row = [
            t,
            9.7 * sn,
            9.7 * cs,
            0.3,
            0.02 * w,
            0.01,
            0.5 * w,
            22.0,
            5.0 + w,
            -41.0,
        ];
        let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        s.push_str(&cells.join(delim));
        s.push('\n');
    }
    s
}

#[test]
fn generic_names_with_inferred_units_are_reported() {
    let header = ["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"];
    let rec = parse(&generic(",", &header, 300));
    assert_eq!(rec.format, FormatKind::GenericCsv);
    assert!(rec.sensors.gyro && rec.sensors.accel && rec.sensors.mag);
    let a = rec.samples[10].accel_m_per_s2.expect("accel");
    assert!(close(a.z, 0.3), "accel {a:?}");
    let g = rec.samples[10].gyro_rad_per_s.expect("gyro");
    assert!(close(g.y, 0.01), "gyro {g:?}");
    let m = rec.samples[10].mag_ut.expect("mag");
    assert!(close(m.x, 22.0));
    assert!(close(rec.samples[10].time_secs, 0.05));
    for (note, unit) in [
        (&rec.units.accel, "m/s^2"),
        (&rec.units.gyro, "rad/s"),
        (&rec.units.mag, "uT"),
        (&rec.units.time, "s"),
    ] {
        let n = note.as_ref().expect("unit");
        assert_eq!(n.determined_by, UnitSource::Inferred);
        assert_eq!(n.source_unit, unit);
        assert!(n.note.is_some());
    }
    let units_warnings = rec
        .warnings
        .iter()
        .filter(|w| w.contains("inferred"))
        .count();
    assert_eq!(units_warnings, 4, "{:?}", rec.warnings);
}

#[test]
fn generic_delimiters_and_unit_suffixes() {
    let header = [
        "time (s)",
        "acc_x (m/s^2)",
        "acc_y (m/s^2)",
        "acc_z (m/s^2)",
        "gyro_x[rad/s]",
        "gyro_y[rad/s]",
        "gyro_z[rad/s]",
        "mag_x (uT)",
        "mag_y (uT)",
        "mag_z (uT)",
    ];
    let comma = parse(&generic(",", &header, 50));
    for delim in [";", "\t"] {
        let rec = parse(&generic(delim, &header, 50));
        assert_eq!(rec.samples, comma.samples, "delimiter {delim:?}");
        assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    }
    // Space-delimited needs names without spaces.
    let plain = [
        "t", "accel_x", "accel_y", "accel_z", "gyro_x", "gyro_y", "gyro_z", "mag_x", "mag_y",
        "mag_z",
    ];
    let spaced = parse(&generic(" ", &plain, 50));
    let commas = parse(&generic(",", &plain, 50));
    assert_eq!(spaced.samples, commas.samples);
    assert_eq!(
        comma.units.gyro.as_ref().expect("g").determined_by,
        UnitSource::Header
    );
}

#[test]
fn semicolon_csv_with_decimal_commas() {
    let text = "t;ax;ay;az\n0,000;0,01;0,02;0,98\n0,010;0,01;0,02;0,99\n0,020;0,01;0,02;1,00\n";
    let rec = parse(text);
    assert_eq!(rec.samples.len(), 3);
    let a = rec.samples[2].accel_m_per_s2.expect("accel");
    assert!(close(a.z, 1.0 * G0), "{a:?}");
    assert_eq!(rec.units.accel.as_ref().expect("a").source_unit, "g");
}

#[test]
fn euroc_style_header() {
    let text = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],\
                a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n\
                1403636579758555392,-0.099134701513277898,0.14730578886832138,0.02722713633111154,8.1476917083333333,-0.37592158333333331,-2.4026292499999999\n\
                1403636579763555584,-0.099134701513277898,0.14032447186034408,0.029321531433504208,8.033280791666666,-0.40861041666666664,-2.4026292499999999\n";
    let rec = parse(text);
    assert_eq!(rec.format, FormatKind::GenericCsv);
    assert!(rec.sensors.gyro && rec.sensors.accel);
    assert!((rec.rate_hz().expect("rate") - 200.0).abs() < 0.1);
    assert!(close(
        rec.samples[0].accel_m_per_s2.expect("a").x,
        8.147_691_708_333_333
    ));
}

#[test]
fn explicit_options_apply_when_the_header_is_silent() {
    let header = ["t", "ax", "ay", "az", "gx", "gy", "gz"];
    let mut text = header.join(",");
    text.push('\n');
    for i in 0..20 {
        text.push_str(&format!("{i},0,0,1,1,2,3\n"));
    }
    let options = ParseOptions {
        gyro_unit: Some(GyroUnit::DegPerS),
        accel_unit: Some(AccelUnit::G),
        time_unit: Some(imulab_core::formats::TimeUnit::Millis),
        ..ParseOptions::default()
    };
    let rec = parse_bytes(text.as_bytes(), &options).expect("parses");
    assert_eq!(
        rec.units.gyro.as_ref().expect("g").determined_by,
        UnitSource::Options
    );
    assert!(close(
        rec.samples[0].gyro_rad_per_s.expect("g").z,
        3.0 * DEG
    ));
    assert!(close(rec.samples[0].accel_m_per_s2.expect("a").z, G0));
    assert!((rec.rate_hz().expect("rate") - 1000.0).abs() < 1e-6);
    assert!(
        rec.warnings.iter().all(|w| !w.contains("inferred")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn header_units_win_over_options_with_a_warning() {
    let options = ParseOptions {
        gyro_unit: Some(GyroUnit::RadPerS),
        ..ParseOptions::default()
    };
    let rec = parse_bytes(xio(10, 100.0).as_bytes(), &options).expect("parses");
    assert_eq!(rec.units.gyro.as_ref().expect("g").source_unit, "deg/s");
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("header's unit is used")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn inference_tells_g_from_m_per_s2_and_deg_from_rad_and_gauss_from_ut() {
    let mut text = String::from("time,accx,accy,accz,gyrox,gyroy,gyroz,magx,magy,magz\n");
    for i in 0..500 {
        let w = (f64::from(i) * 0.02).sin();
        // g, deg/s (turning at up to 90 deg/s), gauss.
        text.push_str(&format!(
            "{},{},0.1,0.99,{},{},5,0.2,0.05,-0.4\n",
            f64::from(i) * 0.01,
            0.05 * w,
            90.0 * w,
            30.0 * w
        ));
    }
    let rec = parse(&text);
    assert_eq!(rec.units.accel.as_ref().expect("a").source_unit, "g");
    assert_eq!(rec.units.gyro.as_ref().expect("g").source_unit, "deg/s");
    assert_eq!(rec.units.mag.as_ref().expect("m").source_unit, "gauss");
    assert!(close(rec.samples[0].mag_ut.expect("m").x, 20.0));
    assert!(close(
        rec.samples[0].accel_m_per_s2.expect("a").z,
        0.99 * G0
    ));
}

/// 3 s of a still device at 100 Hz under `header`: the accelerometer at 1 g (in g), the gyro
/// `(0.2 ± 0.05, −0.1, ±0.025)`, what inference reads as deg/s noise.
fn still_rows(header: &str) -> String {
    let mut text = format!("{header}\n");
    for i in 0..300 {
        let n = f64::from((i * 7919) % 13) / 13.0 - 0.5;
        text.push_str(&format!(
            "{},0.01,0.02,0.99,{},{},{}\n",
            f64::from(i) * 0.01,
            0.2 + 0.1 * n,
            -0.1,
            0.05 * n
        ));
    }
    text
}

#[test]
fn a_still_device_tells_deg_per_s_noise_from_rad_per_s() {
    let rec = parse(&still_rows("t,ax,ay,az,gx,gy,gz"));
    assert_eq!(rec.units.gyro.as_ref().expect("g").source_unit, "deg/s");
}

#[test]
fn time_column_in_milliseconds_is_inferred() {
    let mut text = String::from("timestamp,mx,my,mz\n");
    for i in 0..100 {
        text.push_str(&format!("{},20,5,-40\n", 1000 + i * 10));
    }
    let rec = parse(&text);
    assert_eq!(rec.units.time.as_ref().expect("t").source_unit, "ms");
    assert!((rec.rate_hz().expect("rate") - 100.0).abs() < 1e-9);
    assert!(close(rec.samples[1].time_secs, 1.01));
}

#[test]
fn headerless_xyz_dumps_any_delimiter() {
    for text in [
        "-231,29,161\n-233,35,167\n",
        "-231;29;161\n-233;35;167\n",
        "-231 29 161\n-233  35 167\n",
        "-231\t29\t161\r\n-233\t35\t167\r\n",
    ] {
        let rec = parse(text);
        assert_eq!(rec.format, FormatKind::MagXyz, "{text:?}");
        assert_eq!(rec.samples.len(), 2);
        let m = rec.samples[1].mag_ut.expect("mag");
        assert_eq!((m.x, m.y, m.z), (-233.0, 35.0, 167.0));
        assert_eq!(rec.timing.source, TimeSource::Synthesised);
    }
    let scaled = ParseOptions {
        mag_unit: Some(MagUnit::Gauss),
        ..ParseOptions::default()
    };
    let rec = parse_bytes(b"0.2,0.1,-0.4\n", &scaled).expect("parses");
    assert!(rec.mag_is_scaled());
    assert!(close(rec.samples[0].mag_ut.expect("m").z, -40.0));
}

#[test]
fn motioncal_raw_lines_among_log_text() {
    let text = "Adafruit AHRS - IMU Calibration!\r\nCalibration filesys test\r\n\
                Raw:8192,0,-8192,16,-32,160,100,-250,400\r\n\
                Cal1:0.000,0.000,0.000,0.000,0.000,0.000,0.000,0.000,0.000,50.000\r\n\
                some other text\r\n\
                Raw:0,4096,8192,0,0,0,10,20,30\r\n";
    let rec = parse(text);
    assert_eq!(rec.format, FormatKind::MotionCal);
    assert_eq!(rec.samples.len(), 2);
    let s = rec.samples[0];
    let a = s.accel_m_per_s2.expect("a");
    assert!(close(a.x, G0) && close(a.z, -G0));
    let g = s.gyro_rad_per_s.expect("g");
    assert!(close(g.x, DEG) && close(g.y, -2.0 * DEG) && close(g.z, 10.0 * DEG));
    let m = s.mag_ut.expect("m");
    assert!(close(m.x, 10.0) && close(m.y, -25.0) && close(m.z, 40.0));
    assert!(close(rec.samples[1].time_secs, 0.01));
    assert_eq!(rec.timing.source, TimeSource::Synthesised);
    assert_eq!(
        rec.units.mag.as_ref().expect("m").determined_by,
        UnitSource::Protocol
    );
}

#[test]
fn motioncal_uni_lines_replace_their_raw_twin() {
    let text = "Raw:8028,0,0,16,0,0,100,0,0\nUni:9.61,0.00,0.00,0.0175,0.0000,0.0000,10.05,0.00,0.00\n\
                Raw:8028,0,0,16,0,0,100,0,0\nUni:9.62,0.00,0.00,0.0175,0.0000,0.0000,10.06,0.00,0.00\n\
                Uni:9.63,0.00,0.00,0.0175,0.0000,0.0000,10.07,0.00,0.00\n";
    let rec = parse(text);
    assert_eq!(rec.samples.len(), 3);
    assert!(close(rec.samples[0].accel_m_per_s2.expect("a").x, 9.61));
    assert!(close(rec.samples[1].mag_ut.expect("m").x, 10.06));
    assert!(close(rec.samples[2].gyro_rad_per_s.expect("g").x, 0.0175));
    assert!(close(rec.samples[2].time_secs, 0.02));
}

#[test]
fn sample_and_hold_and_jittery_rates() {
    // 100 Hz with ±20 % jitter, one 1 s gap, one outlier step; mag held for 5 samples (20 Hz).
    let mut text = format!("{XIO_HEADER}\n");
    let mut t = 0.0;
    let mut state: u64 = 12345;
    for i in 0..3000 {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        let jitter = ((state >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.004;
        t += 0.01 + jitter;
        if i == 1500 {
            t += 1.0;
        }
        let held = f64::from(i / 5);
        text.push_str(&format!(
            "{t},{},0,0,0,0,1,{held},1,1\n",
            f64::from(i).sin()
        ));
    }
    let rec = parse(&text);
    let rate = rec.rate_hz().expect("rate");
    assert!((rate - 100.0).abs() < 0.5, "rate {rate}");
    assert_eq!(rec.timing.gaps, 1, "{:?}", rec.timing);
    let hold = rec.sample_and_hold.mag.expect("mag");
    assert!(hold.sample_and_hold);
    assert_eq!(hold.updates, 600);
    let eff = hold.effective_rate_hz.expect("rate");
    assert!((eff - 600.0 / rec.duration_secs().expect("d")).abs() < 1e-9);
    assert!(!rec.sample_and_hold.gyro.expect("gyro").sample_and_hold);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("magnetometer is sample-and-hold")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn gzip_of_every_format_equals_plain() {
    use std::io::Write;
    let inputs = [
        xio(100, 100.0),
        "-231,29,161\n-233,35,167\n".to_owned(),
        "hello\nRaw:8192,0,-8192,16,-32,160,100,-250,400\n".to_owned(),
        generic(";", &["t", "ax", "ay", "az"], 30),
    ];
    for text in inputs {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(text.as_bytes()).expect("gzip");
        let gz = enc.finish().expect("gzip");
        let a = parse_bytes(text.as_bytes(), &ParseOptions::default()).expect("plain");
        let b = parse_bytes(&gz, &ParseOptions::default()).expect("gzip");
        assert!(b.compressed && !a.compressed);
        assert_eq!(a.samples, b.samples);
        assert_eq!(a.warnings, b.warnings);
        assert_eq!(a.format, b.format);
    }
}

#[test]
fn summary_json_has_the_documented_keys() {
    let rec = parse(&xio(50, 100.0));
    let json = serde_json::to_value(rec.summary()).expect("json");
    for key in [
        "format",
        "samples",
        "duration_secs",
        "rate_hz",
        "sensors",
        "units",
        "stats",
        "sample_and_hold",
        "warnings",
    ] {
        assert!(json.get(key).is_some(), "missing {key}: {json}");
    }
    assert_eq!(json["format"], "xio_csv");
    assert_eq!(json["samples"], 50);
    assert_eq!(json["sensors"]["gyro"], true);
    assert_eq!(json["units"]["gyro"]["source_unit"], "deg/s");
    assert_eq!(json["units"]["gyro"]["determined_by"], "header");
    let gmax = json["stats"]["gyro_rad_per_s"]["max"][2]
        .as_f64()
        .expect("number");
    assert!(close(gmax, 2.0 * DEG));
    assert!(json["stats"]["accel_m_per_s2"]["mean"].is_array());
    assert!(json["stats"]["mag_ut"]["min"].is_array());
}

#[test]
fn a_header_unit_stands_when_another_sensor_unit_is_inferred() {
    // The gyroscope's unit is in the header, the accelerometer's is not. The rates (0.2 ± 0.05
    // about x, still) are what inference would read as deg/s noise: the header's rad/s stands.
    let rec = parse(&still_rows(
        "t,ax,ay,az,gyro_x[rad/s],gyro_y[rad/s],gyro_z[rad/s]",
    ));
    let gyro = rec.units.gyro.as_ref().expect("gyro unit");
    assert_eq!(
        (gyro.source_unit.as_str(), gyro.determined_by),
        ("rad/s", UnitSource::Header)
    );
    assert!((rec.samples[0].gyro_rad_per_s.expect("gyro").y + 0.1).abs() < 1e-12);
    let accel = rec.units.accel.as_ref().expect("accel unit");
    assert_eq!(
        (accel.source_unit.as_str(), accel.determined_by),
        ("g", UnitSource::Inferred)
    );
}

#[test]
fn motioncal_raw_units_are_the_protocols_counts() {
    // MotionCal's `Raw:` line: accelerometer 8192 counts per g, gyroscope 16 counts per deg/s,
    // magnetometer 10 counts per µT (its `imuread.h`); the recording states each factor to SI.
    let rec = parse("Raw:8192,0,0,16,0,0,10,0,0\r\nRaw:0,8192,0,0,16,0,0,10,0\r\n");
    assert_eq!(rec.format, FormatKind::MotionCal);
    let factor = |u: &Option<imulab_core::formats::UnitNote>| {
        let u = u.as_ref().expect("unit");
        assert_eq!(u.determined_by, UnitSource::Protocol);
        u.scale_to_si
    };
    assert!(close(factor(&rec.units.accel), G0 / 8192.0));
    assert!(close(factor(&rec.units.gyro), DEG / 16.0));
    assert!(close(factor(&rec.units.mag), 0.1));
    // The samples agree with the stated factors.
    let s = rec.samples[0];
    assert!(close(s.accel_m_per_s2.expect("a").x, 8192.0 * G0 / 8192.0));
    assert!(close(s.gyro_rad_per_s.expect("g").x, 16.0 * DEG / 16.0));
    assert!(close(s.mag_ut.expect("m").x, 10.0 * 0.1));
}
