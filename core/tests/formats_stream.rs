//! The incremental parser gives the same result whatever the chunk boundaries.
#![expect(
    clippy::format_push_string,
    reason = "test inputs are built with `push_str(&format!(..))` for readability"
)]

mod formats_support;

use std::io::Write;

use imulab_core::formats::{
    ParseOptions, Recording, SensorStats, Sensors, StreamParser, parse_bytes,
};

fn streamed(bytes: &[u8], chunk: usize) -> Recording {
    let mut p = StreamParser::new(ParseOptions::default());
    for c in bytes.chunks(chunk.max(1)) {
        p.feed(c);
    }
    p.into_recording().expect("parses")
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).expect("gzip");
    enc.finish().expect("gzip")
}

fn inputs() -> Vec<Vec<u8>> {
    let mut xio = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),\
         Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),\
         Magnetometer Z (uT)\r\n",
    );
    for i in 0..500 {
        let w = (f64::from(i) * 0.1).sin();
        xio.push_str(&format!(
            "{},{w},{},3,0.01,0.02,0.99,{},2,-40\r\n",
            f64::from(i) * 0.01,
            -w,
            20.0 + w
        ));
        if i == 100 {
            xio.push_str("0.999,abc,1,2,3,4,5,6,7,8\r\n1.0,NaN,1,1,0,0,1,1,1,1\r\n1,2,3\r\n");
        }
    }
    xio.push_str("5.0,1,2"); // truncated last line
    let mut generic = String::from("t;ax;ay;az;gx;gy;gz\n");
    for i in 0..5000 {
        generic.push_str(&format!("{};0,1;0,2;9,8;0,01;0,02;{}\n", i * 5, i % 7));
    }
    let motioncal = "boot\nRaw:1,2,3,4,5,6,7,8,9\nUni:0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9\nCal1:1,2\n\
                     Raw:1,2,3\nRaw:9,8,7,6,5,4,3,2,1\nnoise\nUni:1,1,1,1,1,1,1,1,1\nRaw:0,0,0,0,0,0,0,0,0"
        .to_owned();
    let xyz = "1,2,3\n4,5,6\n7,8\n9,10,11\n".to_owned();
    let mut out = vec![
        xio.into_bytes(),
        generic.into_bytes(),
        motioncal.into_bytes(),
        xyz.into_bytes(),
    ];
    if let Some(real) = formats_support::read("real/xio_fusion_sensor_data.csv") {
        out.push(real);
    }
    out
}

#[test]
fn chunk_boundaries_do_not_matter() {
    for input in inputs() {
        let whole = parse_bytes(&input, &ParseOptions::default()).expect("parses");
        let compressed = gz(&input);
        for chunk in [1, 2, 3, 7, 64, 4096, 1 << 20] {
            if input.len() > 200_000 && chunk < 7 {
                continue; // byte-by-byte on the real file is slow in debug builds
            }
            let r = streamed(&input, chunk);
            assert_eq!(r.samples, whole.samples, "chunk {chunk}");
            assert_eq!(r.warnings, whole.warnings, "chunk {chunk}");
            assert_eq!(r.format, whole.format);
            let rz = streamed(&compressed, chunk);
            assert_eq!(rz.samples, whole.samples, "gzip chunk {chunk}");
            assert_eq!(rz.warnings, whole.warnings, "gzip chunk {chunk}");
        }
    }
}

#[test]
fn take_samples_delivers_everything_once() {
    for input in inputs() {
        let whole = parse_bytes(&input, &ParseOptions::default()).expect("parses");
        let mut p = StreamParser::new(ParseOptions::default());
        let mut got = Vec::new();
        for c in input.chunks(333) {
            p.feed(c);
            got.extend(p.take_samples());
        }
        let rest = p.into_recording().expect("parses");
        got.extend(rest.samples);
        assert_eq!(got, whole.samples);
    }
}

#[test]
fn format_is_known_as_soon_as_the_header_arrives() {
    let mut p = StreamParser::new(ParseOptions::default());
    p.feed(b"Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)");
    assert_eq!(p.format(), None);
    p.feed(b"\n0,1,2,3\n");
    assert_eq!(p.format(), Some(imulab_core::formats::FormatKind::XioCsv));
    assert_eq!(p.take_samples().len(), 1);
    assert_eq!(p.lines_seen(), 2);
}

#[test]
fn sensors_settle_once_each_sensor_of_the_header_has_shown() {
    const HEADER: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
                          Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n";
    let gyro_and_mag = Sensors {
        gyro: true,
        accel: false,
        mag: true,
    };
    let mut p = StreamParser::new(ParseOptions::default());
    p.analyse_taken_samples();
    p.feed(HEADER.as_bytes());
    assert_eq!(p.settled_sensors(), None, "no sample yet");
    p.feed(b"0,1,2,3,20,0,-40\n0.01,1,2,3,20,0,-40\n");
    let _ = p.take_samples();
    // The header has no accelerometer: it need not show.
    assert_eq!(p.settled_sensors(), Some(gyro_and_mag));
    assert_eq!(p.into_recording().expect("parses").sensors, gyro_and_mag);

    // A gyroscope column that stays empty keeps the sensors unsettled.
    let mut p = StreamParser::new(ParseOptions::default());
    p.analyse_taken_samples();
    p.feed(HEADER.as_bytes());
    for i in 0..50 {
        p.feed(format!("{},,,,20,0,-40\n", f64::from(i) * 0.01).as_bytes());
        let _ = p.take_samples();
    }
    assert_eq!(p.settled_sensors(), None);
}

#[test]
fn skipping_the_statistics_changes_nothing_else() {
    // `imulab fuse` streams without the summary's per-sensor statistics: the samples, the
    // recording's analysis and every other part of the summary must be those of the full one.
    for input in inputs() {
        let run = |skip: bool| {
            let mut p = StreamParser::new(ParseOptions::default());
            p.analyse_taken_samples();
            if skip {
                p.skip_statistics();
            }
            let mut samples = Vec::new();
            for c in input.chunks(97) {
                p.feed(c);
                samples.extend(p.take_samples());
            }
            let (recording, summary) = p.into_summary().expect("parses");
            (samples, recording, summary)
        };
        let (samples, recording, mut summary) = run(false);
        let (samples_skip, recording_skip, summary_skip) = run(true);
        assert_eq!(samples_skip, samples);
        assert_eq!(summary_skip.stats, SensorStats::default());
        assert!(summary.samples == 0 || summary.stats != SensorStats::default());
        summary.stats = SensorStats::default();
        assert_eq!(summary_skip, summary);
        assert_eq!(recording_skip.samples, recording.samples);
        assert_eq!(recording_skip.sensors, recording.sensors);
        assert_eq!(recording_skip.timing, recording.timing);
        assert_eq!(recording_skip.sample_and_hold, recording.sample_and_hold);
        assert_eq!(recording_skip.warnings, recording.warnings);
    }
}
