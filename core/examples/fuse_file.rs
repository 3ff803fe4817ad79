//! Run one filter of the family over a recording with chosen parameters and write
//! `Time (s),W,X,Y,Z` (`earth_from_body`, scalar first) — what `imulab fuse` does, plus
//! parameter overrides, for benchmarks that compare with other implementations at the same
//! gains (`benches/fusion/ahrs_agreement.py`).
//!
//! ```text
//! cargo run --release -p imulab_core --example fuse_file -- FILE --filter NAME
//!     [--frame ned|enu|nwu] [--no-mag] [--every-mag] [--set NAME=VALUE]... --out FILE
//! ```
//!
//! `--every-mag` uses every magnetometer reading, also repeated (sample-and-hold) ones, as
//! most reference implementations do (`ignore_repeated_mag` off).

use std::fmt::Write as _;
use std::process::ExitCode;

use imulab_core::filter::{
    EarthFrame, Mahony, MahonyParams, OrientationFilter, SensorRemap, build_filter,
    run_filter_remapped,
};
use imulab_core::formats::{ParseOptions, parse_bytes};

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut file = None;
    let mut filter = "mahony".to_owned();
    let mut frame = EarthFrame::Ned;
    let mut use_mag = true;
    let mut every_mag = false;
    let mut sets: Vec<(String, f64)> = Vec::new();
    let mut out = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--filter" => filter = args.next().ok_or("--filter needs a name")?,
            "--frame" => {
                let f = args.next().ok_or("--frame needs ned, enu or nwu")?;
                frame = EarthFrame::parse(&f).ok_or(format!("unknown frame {f}"))?;
            }
            "--no-mag" => use_mag = false,
            "--every-mag" => every_mag = true,
            "--set" => {
                let s = args.next().ok_or("--set needs NAME=VALUE")?;
                let (name, value) = s.split_once('=').ok_or("--set needs NAME=VALUE")?;
                let value: f64 = value.parse().map_err(|e| format!("{s}: {e}"))?;
                sets.push((name.to_owned(), value));
            }
            "--out" => out = Some(args.next().ok_or("--out needs a file")?),
            _ if file.is_none() && !a.starts_with("--") => file = Some(a),
            _ => return Err(format!("unexpected argument {a}")),
        }
    }
    let file = file.ok_or("give a recording")?;
    let out = out.ok_or("give --out FILE")?;
    let bytes = std::fs::read(&file).map_err(|e| format!("{file}: {e}"))?;
    let recording =
        parse_bytes(&bytes, &ParseOptions::default()).map_err(|e| format!("{file}: {e}"))?;
    let mut f: Box<dyn OrientationFilter + Send> = if filter == "mahony" && every_mag {
        Box::new(
            Mahony::new(MahonyParams {
                use_mag,
                ignore_repeated_mag: false,
                ..MahonyParams::default()
            })
            .map_err(|e| e.to_string())?,
        )
    } else {
        build_filter(&filter, use_mag).map_err(|e| e.to_string())?
    };
    if every_mag && filter != "mahony" {
        // Filters without the parameter use every reading anyway.
        let _ = f.set_parameter("ignore_repeated_mag", 0.0);
    }
    for (name, value) in &sets {
        f.set_parameter(name, *value).map_err(|e| e.to_string())?;
    }
    let q = run_filter_remapped(&mut *f, &recording.samples, &SensorRemap::IDENTITY, frame);
    let mut text = String::with_capacity(64 * q.len() + 32);
    text.push_str("Time (s),W,X,Y,Z\n");
    for (s, q) in recording.samples.iter().zip(&q) {
        let _ = writeln!(
            text,
            "{},{:.9},{:.9},{:.9},{:.9}",
            s.time_secs, q.w, q.i, q.j, q.k
        );
    }
    std::fs::write(&out, text).map_err(|e| format!("{out}: {e}"))?;
    eprintln!("{file}: {} samples, {:?}", q.len(), f.stats());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fuse_file: {e}");
            ExitCode::FAILURE
        }
    }
}
