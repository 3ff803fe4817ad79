//! Parsing throughput of the x-io CSV layout (plain and gzip), in rows per second.
//!
//! Run: `cargo bench -p imulab_core --bench parse`. The input is the x-io Fusion example
//! (`../shared/data/real/xio_fusion_sensor_data.csv`) repeated to about 1 million rows, or a
//! synthesised x-io file of the same shape when the shared data is absent.

mod common;

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;

use common::ThreadCpuTime;
use criterion::measurement::{Measurement, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imulab_core::formats::write::gzip;
use imulab_core::formats::{ParseOptions, StreamParser, parse_bytes};

const TARGET_ROWS: usize = 1_000_000;

fn shared_example() -> Option<Vec<u8>> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .map(|d| d.join("shared/data/real/xio_fusion_sensor_data.csv"))
        .find(|p| p.is_file())
        .and_then(|p| std::fs::read(p).ok())
}

/// A synthesised x-io file: header plus `rows` rows of plausible values.
fn synthesised(rows: usize) -> Vec<u8> {
    let mut out = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),\
         Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),\
         Magnetometer Z (uT)\n",
    );
    for i in 0..rows {
        let t = i as f64 * 0.010_078_907;
        let s = (i as f64 * 0.01).sin();
        let _ = writeln!(
            out,
            "{t},{:.7},{:.7},{:.7},{:.9},{:.9},{:.7},{:.5},{:.6},{:.5}",
            0.1 * s,
            -0.15 * s,
            0.108 * s,
            0.001 * s,
            -0.02 * s,
            0.997 + 0.001 * s,
            15.3 + s,
            0.43 - s,
            -41.06 + s
        );
    }
    out.into_bytes()
}

/// About `TARGET_ROWS` rows of x-io CSV (one header) and its row count.
fn xio_buffer() -> (Vec<u8>, usize) {
    match shared_example() {
        Some(file) => {
            let nl = file.iter().position(|&b| b == b'\n').map_or(0, |p| p + 1);
            let (header, body) = file.split_at(nl);
            let body_rows = memchr::memchr_iter(b'\n', body).count().max(1);
            let copies = TARGET_ROWS.div_ceil(body_rows);
            let mut out = Vec::with_capacity(header.len() + body.len() * copies);
            out.extend_from_slice(header);
            for _ in 0..copies {
                out.extend_from_slice(body);
            }
            (out, body_rows * copies)
        }
        None => (synthesised(TARGET_ROWS), TARGET_ROWS),
    }
}

fn bench<M: Measurement>(c: &mut Criterion<M>, label: &str) {
    let (plain, rows) = xio_buffer();
    let gz = gzip(&plain);
    let options = ParseOptions::default();
    let mut group = c.benchmark_group(format!("parse_xio_{label}"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(rows as u64));
    group.bench_function("plain_whole_buffer", |b| {
        b.iter(|| {
            let rec = parse_bytes(black_box(&plain), &options).expect("parses");
            assert_eq!(rec.samples.len(), rows);
            rec
        });
    });
    group.bench_function("plain_64k_chunks", |b| {
        b.iter(|| {
            let mut p = StreamParser::new(options.clone());
            for chunk in plain.chunks(64 * 1024) {
                p.feed(black_box(chunk));
            }
            p.into_recording().expect("parses")
        });
    });
    group.bench_function("gzip_whole_buffer", |b| {
        b.iter(|| parse_bytes(black_box(&gz), &options).expect("parses"));
    });
    group.finish();

    // Number parsing alone: std's parser against the fast path (which gives identical bits).
    let fields: Vec<&[u8]> = plain
        .split(|&b| b == b'\n' || b == b',')
        .skip(10)
        .take(2_000_000)
        .filter(|f| !f.is_empty())
        .collect();
    let mut group = c.benchmark_group(format!("parse_f64_{label}"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(fields.len() as u64));
    group.bench_function("std_str_parse", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for f in &fields {
                let s = std::str::from_utf8(f).expect("ascii");
                sum += s.parse::<f64>().unwrap_or(0.0);
            }
            sum
        });
    });
    group.bench_function("imulab_fast_path", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for f in &fields {
                sum += imulab_core::formats::parse_number(f).unwrap_or(0.0);
            }
            sum
        });
    });
    group.finish();
}

fn wall(c: &mut Criterion) {
    bench(c, "wall");
}

fn cpu(c: &mut Criterion<ThreadCpuTime>) {
    bench(c, "cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime { wall: WallTime });
    targets = cpu
}
criterion_main!(wall_time, cpu_time);
