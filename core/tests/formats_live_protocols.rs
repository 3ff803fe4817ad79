//! x-IMU3 ASCII messages and Adafruit AHRS viewer lines: exact samples from hand-written
//! messages (units from the x-IMU3 user manual), device orientations against rotations built
//! independently (body axes pointing known ways; the devices' own Euler formulas re-implemented
//! here from their published sources), any chunking, mixed streams, the console count.

use std::fmt::Write as _;

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::formats::{
    DeviceOrientation, FormatKind, ImuSample, OrientationSource, ParseError, ParseOptions,
    StreamParser, parse_bytes,
};
use imulab_core::rotation::{angular_distance_rad, quat_from_wxyz, quat_from_ypr};
use nalgebra::{UnitQuaternion, Vector3};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Feed in chunks of `chunk` bytes; all samples and orientations, and lines understood.
fn stream(
    bytes: &[u8],
    chunk: usize,
) -> (Vec<ImuSample>, Vec<DeviceOrientation>, u64, StreamParser) {
    let mut p = StreamParser::new(ParseOptions::default());
    let (mut s, mut o) = (Vec::new(), Vec::new());
    for c in bytes.chunks(chunk.max(1)) {
        p.feed(c);
        s.extend(p.take_samples());
        o.extend(p.take_orientations());
    }
    let understood = p.lines_understood();
    (s, o, understood, p)
}

fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
    (a - b).norm() < 1e-12
}

/// Where the body's x and z axes point in NED for an orientation.
fn axes(q: &UnitQuaternion<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (q * Vector3::x(), q * Vector3::z())
}

fn near(a: Vector3<f64>, b: Vector3<f64>, tol: f64) -> bool {
    (a - b).norm() < tol
}

const XIMU3: &str = "{\"ping\":{\"interface\":\"USB\",\"name\":\"x-IMU3\",\"sn\":\"0123\"}}\n\
I,1000000,0.0000,0.0000,90.0000,0.0000,0.0000,1.0000\n\
M,1000500,0.5000,0.0000,-0.8000\n\
I,1002500,1.0000,2.0000,3.0000,0.1000,0.2000,0.9000\n\
Q,1002500,0.7071,0.0000,0.0000,0.7071\n\
N,1003000,Button pressed.\n\
T,1003000,25.0000\n\
B,1003000,100.0000,4.2000,2.0000\n\
U,1003000,0.0000,0.0000,0.0000,0.0000\n\
M,1004000,0.1000,0.2000,0.3000\n\
M,1054000,0.1500,0.2500,0.3500\n\
I,1055000,-1.0000,0.0000,0.0000,0.0000,-1.0000,0.0000\n\
R,1055000,1.0000,0.0000,0.0000,0.0000,1.0000,0.0000,0.0000,0.0000,1.0000\n\
A,1057500,0.0000,0.0000,90.0000\n\
F,1057500,Battery empty.\n\
I,1057500,bad,0,0,0,0,1\n\
E,1060000,0.7071,0.0000,0.0000,0.7071,0.0000,0.0000,0.0000\n";

#[test]
fn ximu3_messages_give_exact_samples_in_si() {
    for chunk in [1, 2, 3, 7, 64, 100_000] {
        let (s, o, understood, p) = stream(XIMU3.as_bytes(), chunk);
        assert_eq!(p.format(), Some(FormatKind::XImu3Ascii), "chunk {chunk}");
        // 3 inertial samples and the M that had no I after it (the bad I is skipped).
        assert_eq!(s.len(), 4, "chunk {chunk}: {s:?}");
        let g = STANDARD_GRAVITY_M_PER_S2;
        assert!((s[0].time_secs - 1.0).abs() < 1e-12);
        assert!(close(
            s[0].gyro_rad_per_s.unwrap_or_default(),
            Vector3::new(0.0, 0.0, 90.0 * DEG)
        ));
        assert!(close(
            s[0].accel_m_per_s2.unwrap_or_default(),
            Vector3::new(0.0, 0.0, g)
        ));
        assert_eq!(s[0].mag_ut, None);
        // The M at 1.0005 s joins the next I.
        assert!((s[1].time_secs - 1.0025).abs() < 1e-12);
        assert!(close(
            s[1].gyro_rad_per_s.unwrap_or_default(),
            Vector3::new(1.0, 2.0, 3.0) * DEG
        ));
        assert!(close(
            s[1].accel_m_per_s2.unwrap_or_default(),
            Vector3::new(0.1, 0.2, 0.9) * g
        ));
        assert!(close(
            s[1].mag_ut.unwrap_or_default(),
            Vector3::new(0.5, 0.0, -0.8)
        ));
        // Two M before an I: the first is a sample of its own, the second joins the I.
        assert!((s[2].time_secs - 1.004).abs() < 1e-12);
        assert_eq!(s[2].gyro_rad_per_s, None);
        assert!(close(
            s[2].mag_ut.unwrap_or_default(),
            Vector3::new(0.1, 0.2, 0.3)
        ));
        assert_eq!(o.len(), 4, "chunk {chunk}");
        // Lines used: 3 I, 3 M, Q, T, B, U, R, A, E = 13 (not: ping, N, F, the bad I).
        assert_eq!(understood, 13, "chunk {chunk}");
        assert!((s[3].time_secs - 1.055).abs() < 1e-12);
        assert!(close(
            s[3].accel_m_per_s2.unwrap_or_default(),
            Vector3::new(0.0, -g, 0.0)
        ));
        // Everything was taken live: nothing is held back.
        let rec = p.into_recording().expect("a recording");
        assert!(rec.samples.is_empty() && rec.orientations.is_empty());
    }
    let rec = parse_bytes(XIMU3.as_bytes(), &ParseOptions::default()).expect("parses");
    assert_eq!(rec.samples.len(), 4);
    assert!((rec.samples[3].time_secs - 1.055).abs() < 1e-12);
    assert!(close(
        rec.samples[3].mag_ut.unwrap_or_default(),
        Vector3::new(0.15, 0.25, 0.35)
    ));
    assert_eq!(rec.orientations.len(), 4);
    assert!(rec.sensors.gyro && rec.sensors.accel && rec.sensors.mag);
    assert!(!rec.mag_is_scaled(), "a.u. stays unscaled");
    assert!(
        rec.warnings.iter().any(|w| w.contains("a.u.")),
        "{:?}",
        rec.warnings
    );
    // With a unit given for the magnetometer it is scaled.
    let opts = ParseOptions {
        mag_unit: Some(imulab_core::formats::MagUnit::Gauss),
        ..ParseOptions::default()
    };
    let rec = parse_bytes(XIMU3.as_bytes(), &opts).expect("parses");
    assert!(close(
        rec.samples[1].mag_ut.unwrap_or_default(),
        Vector3::new(50.0, 0.0, -80.0)
    ));
}

#[test]
fn ximu3_orientations_are_earth_from_body_ned() {
    let (_, o, _, _) = stream(XIMU3.as_bytes(), 5);
    // Q: 90° about up in NWU: the body x axis points west, z up.
    let (x, z) = axes(&o[0].earth_from_body);
    assert!(near(x, Vector3::new(0.0, -1.0, 0.0), 1e-4), "{x}");
    assert!(near(z, Vector3::new(0.0, 0.0, -1.0), 1e-4), "{z}");
    assert_eq!(o[0].source, OrientationSource::XImu3Quaternion);
    assert!((o[0].time_secs - 1.0025).abs() < 1e-12);
    // R identity: the body axes are the NWU axes: x north, z up.
    let (x, z) = axes(&o[1].earth_from_body);
    assert!(
        near(x, Vector3::x(), 1e-9) && near(z, -Vector3::z(), 1e-9),
        "{x} {z}"
    );
    assert_eq!(o[1].source, OrientationSource::XImu3RotationMatrix);
    // A: yaw 90° (NWU, counter-clockwise seen from above): the same as the Q message.
    assert_eq!(o[2].source, OrientationSource::XImu3Euler);
    assert!(angular_distance_rad(&o[2].earth_from_body, &o[0].earth_from_body) < 1e-3);
    // E carries the quaternion first.
    assert!(angular_distance_rad(&o[3].earth_from_body, &o[0].earth_from_body) < 1e-9);
}

/// x-io Fusion's quaternion-to-Euler formulas (`FusionQuaternionToEuler`), degrees.
fn fusion_euler_deg(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let roll = (w * x + y * z).atan2(0.5 - y * y - x * x);
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (w * z + x * y).atan2(0.5 - y * y - z * z);
    [roll / DEG, pitch / DEG, yaw / DEG]
}

/// `Adafruit_Mahony`/`Adafruit_Madgwick` `computeAngles` and `getYaw()`'s +180°: heading, pitch, roll, deg.
fn adafruit_angles_deg(q: [f64; 4]) -> [f64; 3] {
    let [q0, q1, q2, q3] = q;
    let roll = (q0 * q1 + q2 * q3).atan2(0.5 - q1 * q1 - q2 * q2);
    let pitch = (-2.0 * (q1 * q3 - q0 * q2)).clamp(-1.0, 1.0).asin();
    let yaw = (q1 * q2 + q0 * q3).atan2(0.5 - q2 * q2 - q3 * q3);
    [yaw * 57.295_78 + 180.0, pitch * 57.295_78, roll * 57.295_78]
}

fn some_rotations() -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for (yaw, pitch, roll) in [
        (0.0, 0.0, 0.0),
        (30.0, 20.0, 10.0),
        (-120.0, 45.0, -60.0),
        (170.0, -70.0, 100.0),
        (-45.0, 5.0, 175.0),
    ] {
        let q = quat_from_ypr(yaw * DEG, pitch * DEG, roll * DEG);
        out.push([q.w, q.i, q.j, q.k]);
    }
    out
}

#[test]
fn ximu3_euler_quaternion_and_matrix_messages_of_one_rotation_agree() {
    for q in some_rotations() {
        let [r, p, y] = fusion_euler_deg(q);
        let m = imulab_core::rotation::matrix_from_quat(&quat_from_wxyz(q));
        let text = format!(
            "Q,5,{:.4},{:.4},{:.4},{:.4}\nA,5,{r:.4},{p:.4},{y:.4}\nR,5,{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
            q[0],
            q[1],
            q[2],
            q[3],
            m[0][0],
            m[0][1],
            m[0][2],
            m[1][0],
            m[1][1],
            m[1][2],
            m[2][0],
            m[2][1],
            m[2][2]
        );
        let (_, o, _, _) = stream(text.as_bytes(), 3);
        assert_eq!(o.len(), 3, "{text}");
        // NED = half turn about north applied to the NWU rotation.
        let expected = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            * quat_from_wxyz(q);
        for each in &o {
            let err = angular_distance_rad(&each.earth_from_body, &expected) / DEG;
            assert!(err < 0.02, "{:?}: {err}° off for {q:?}", each.source);
        }
    }
}

#[test]
fn adafruit_orientation_and_quaternion_lines_of_one_filter_state_agree() {
    for q in some_rotations() {
        let [h, p, r] = adafruit_angles_deg(q);
        // Orientation-only stream (2 decimals, as Serial.print prints floats), both separators.
        let text = format!(
            "Adafruit AHRS example\nOrientation: {h:.2}, {p:.2}, {r:.2}\nOrientation: {h:.2} {p:.2} {r:.2}\n"
        );
        let (s, o, understood, parser) = stream(text.as_bytes(), 4);
        assert!(s.is_empty());
        assert_eq!(parser.format(), Some(FormatKind::AdafruitAhrs));
        assert_eq!(o.len(), 2);
        assert_eq!(understood, 2);
        let expected = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            * quat_from_wxyz(q);
        for each in &o {
            assert_eq!(each.source, OrientationSource::AdafruitOrientation);
            let err = angular_distance_rad(&each.earth_from_body, &expected) / DEG;
            assert!(err < 0.02, "{err}° off for {q:?} ({h}, {p}, {r})");
        }
        // Quaternion lines.
        let text = format!(
            "Quaternion: {:.4}, {:.4}, {:.4}, {:.4}\n",
            q[0], q[1], q[2], q[3]
        );
        let (_, o, _, _) = stream(text.as_bytes(), 1);
        assert_eq!(o[0].source, OrientationSource::AdafruitQuaternion);
        assert!(angular_distance_rad(&o[0].earth_from_body, &expected) / DEG < 0.02);
    }
    // Level, heading 180 (yaw 0 in NWU): body x north, body z up (the board lies flat, the
    // accelerometer reads +1 g on z).
    let (_, o, _, _) = stream(b"Orientation: 180.00, 0.00, 0.00\n", 64);
    let (x, z) = axes(&o[0].earth_from_body);
    assert!(
        near(x, Vector3::x(), 1e-9) && near(z, -Vector3::z(), 1e-9),
        "{x} {z}"
    );
}

#[test]
fn adafruit_lines_mixed_with_raw_lines_and_log_text() {
    // calibrated_orientation.ino: Raw: line, Orientation: line, timing text, per update;
    // ahrs_fusion_usb.ino: Orientation: and Quaternion: of the same state.
    let mut text = String::from("Failed to find sensors\r\n");
    for i in 0..20 {
        let _ = write!(text, "Raw:{i},0,8192,0,0,0,200,0,-450\r\n");
        text.push_str("Orientation: 180.00, 0.00, 0.00\r\n");
        text.push_str("Quaternion: 1.0000, 0.0000, 0.0000, 0.0000\r\n");
        text.push_str("Took 3 ms\r\n");
    }
    for chunk in [1, 5, 33, 10_000] {
        let (s, o, understood, p) = stream(text.as_bytes(), chunk);
        assert_eq!(p.format(), Some(FormatKind::MotionCal));
        // The last Raw: is held back for its possible Uni: twin.
        assert_eq!(s.len(), 19, "chunk {chunk}");
        // The first Orientation: line comes before any Quaternion: line; after that the
        // Quaternion: lines (the same state, more digits) are the ones used.
        assert_eq!(o.len(), 21, "chunk {chunk}");
        assert_eq!(o[0].source, OrientationSource::AdafruitOrientation);
        assert!(
            o[1..]
                .iter()
                .all(|x| x.source == OrientationSource::AdafruitQuaternion)
        );
        // Orientations carry the time of their sample (100 Hz assumed).
        assert!(
            (o[20].time_secs - 0.19).abs() < 1e-12,
            "{}",
            o[20].time_secs
        );
        assert!(angular_distance_rad(&o[0].earth_from_body, &o[1].earth_from_body) < 1e-9);
        // Raw, Orientation, Quaternion understood; "Took 3 ms" and the log line are not.
        assert_eq!(understood, 60, "chunk {chunk}");
    }
}

#[test]
fn orientation_only_files_say_so_and_bad_lines_never_panic() {
    let err = parse_bytes(b"Quaternion: 1, 0, 0, 0\n", &ParseOptions::default());
    match err {
        Err(ParseError::NoSamples { format, reason }) => {
            assert_eq!(format, FormatKind::AdafruitAhrs);
            assert!(reason.contains("orientation-only"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    let nasty: &[&[u8]] = &[
        b"Quaternion: 0, 0, 0, 0\n",
        b"Quaternion: nan, 1, 2, 3\n",
        b"Orientation: 1, 2\n",
        b"Orientation: 1e400, 2, 3\n",
        b"I,1,2,3\nI,99999999999999999999999,1,2,3,4,5,6\nM,1,inf,0,0\nQ,1,0,0,0,0\n",
        b"R,1,9,9,9,9,9,9,9,9,9\nA,1,1,2,3\nI,\nZ,1,2\n,\nI,1,\xff\xfe,1,1,1,1,1\n",
    ];
    for bytes in nasty {
        for chunk in [1, 4, 1000] {
            let _ = stream(bytes, chunk);
        }
        let _ = parse_bytes(bytes, &ParseOptions::default());
    }
    // A zero quaternion and a non-rotation matrix are skipped, not shown.
    let (_, o, _, _) = stream(b"Q,1,1,0,0,0\nQ,2,0,0,0,0\nR,3,9,9,9,9,9,9,9,9,9\n", 7);
    assert_eq!(o.len(), 1);
}

#[test]
fn the_recording_notes_how_many_orientation_lines_it_read() {
    // Per update: a Raw: line, an Orientation: line and a Quaternion: line of the same state.
    // All 40 orientation lines are read; the first Orientation: and the 20 Quaternion: lines
    // give the 21 device orientations.
    let mut text = String::new();
    for i in 0..20 {
        let _ = writeln!(text, "Raw:{i},0,8192,0,0,0,200,0,-450");
        text.push_str("Orientation: 180.00, 0.00, 0.00\n");
        text.push_str("Quaternion: 1.0000, 0.0000, 0.0000, 0.0000\n");
    }
    let rec = parse_bytes(text.as_bytes(), &ParseOptions::default()).expect("parses");
    assert_eq!(rec.orientations.len(), 21);
    let note = "40 Orientation:/Quaternion: lines; 21 device orientations";
    assert!(
        rec.warnings.iter().any(|w| w.contains(note)),
        "{:?}",
        rec.warnings
    );
    // Without orientation lines, no such note.
    let raw_only = "Raw:1,0,8192,0,0,0,200,0,-450\nRaw:2,0,8192,0,0,0,200,0,-450\n";
    let rec = parse_bytes(raw_only.as_bytes(), &ParseOptions::default()).expect("parses");
    assert!(
        !rec.warnings.iter().any(|w| w.contains("Orientation:")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn serial_accessory_messages_count_as_data_messages_read() {
    // The 13 data messages of the hand-written stream, and an `S` (serial accessory) message:
    // read, not used, counted; `N` and `F` are the 2 notification/error messages.
    let text = format!("{XIMU3}S,1061000,accessory text\n");
    let rec = parse_bytes(text.as_bytes(), &ParseOptions::default()).expect("parses");
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("14 x-IMU3 data messages read; 2 notification/error messages")),
        "{:?}",
        rec.warnings
    );
}
