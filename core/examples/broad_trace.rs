//! Trace imulab's filter over one BROAD trial against the truth, for diagnosis: one CSV row
//! every `--every` samples with the error angles and the filter's internals.
//!
//! ```text
//! cargo run --release -p imulab_core --example broad_trace -- TRIAL_PREFIX [--every N]
//!     [--no-mag] [--reversed] [--param NAME=VALUE]... > trace.csv
//! ```
//! Columns: `t` (s), `mov` (movement phase), `tot`/`head`/`incl` (deg; `head` signed, 9D or 6D
//! as run, no offset removed), `head6` (signed heading error of the 6D part `q6`, deg),
//! `maghead` (signed heading error of the magnetometer's instantaneous heading, i.e. of
//! `rot_z(target)·q6`, deg), `rest`, `magdist`, `hoff` (heading offset, deg), `bx..bz` (bias,
//! deg/s), `w` (|gyro|, deg/s), `mnorm` (µT), `mdip` (dip in the 6D frame, deg), `anorm`
//! (m/s²), `tilt_sig`/`head_sig` (deg), `bias_sig` (deg/s), `mxx,myy,mzz` (the gyro error
//! model's scale errors, %), `abx..abz` (its accelerometer-bias estimate, m/s²), `adev` (the spike clip's rms deviation
//! of the specific force from its low-pass, m/s²), `hi` (the hard-iron offset in force, µT). With
//! `--reversed` the trial is played backwards (as `broad --reversed` scores it) and `t` runs
//! from its end.

use imulab_core::filter::{
    EarthFrame, Imulab, ImulabParams, OrientationFilter, feed_sample, metrics, offline,
};
use imulab_core::formats::{ParseOptions, parse_bytes, parse_reference};
use nalgebra::{UnitQuaternion, Vector3};
use std::path::PathBuf;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(prefix) = args.next() else {
        eprintln!(
            "usage: broad_trace TRIAL_PREFIX [--every N] [--no-mag] [--reversed] [--param N=V]..."
        );
        std::process::exit(2);
    };
    let mut every = 10usize;
    let mut use_mag = true;
    let mut reversed = false;
    let mut params = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--every" => every = args.next().and_then(|v| v.parse().ok()).unwrap_or(10),
            "--no-mag" => use_mag = false,
            "--reversed" => reversed = true,
            "--param" => {
                let v = args.next().unwrap_or_default();
                if let Some((n, x)) = v.split_once('=') {
                    params.push((n.to_owned(), x.parse::<f64>().unwrap_or(f64::NAN)));
                }
            }
            _ => {
                eprintln!("unknown argument {a}");
                std::process::exit(2);
            }
        }
    }
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let Some(dir) = here
        .ancestors()
        .map(|a| a.join("shared/data/broad"))
        .find(|p| p.is_dir())
    else {
        eprintln!("no BROAD data");
        std::process::exit(2);
    };
    let Some(trial) = std::fs::read_dir(&dir).ok().and_then(|rd| {
        rd.filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.starts_with(&prefix) && !n.contains(".truth.") && n.ends_with(".csv.gz"))
            .min()
    }) else {
        eprintln!("no trial {prefix}");
        std::process::exit(2);
    };
    let stem = trial.trim_end_matches(".csv.gz");
    let imu = std::fs::read(dir.join(&trial)).unwrap_or_default();
    let truth = std::fs::read(dir.join(format!("{stem}.truth.csv.gz"))).unwrap_or_default();
    let Ok(rec) = parse_bytes(&imu, &ParseOptions::default()) else {
        eprintln!("parse error");
        std::process::exit(1);
    };
    let Ok(truth) = parse_reference(&truth) else {
        eprintln!("truth parse error");
        std::process::exit(1);
    };
    let Ok(mut f) = Imulab::new(ImulabParams {
        use_mag,
        ..ImulabParams::default()
    }) else {
        std::process::exit(1);
    };
    for (n, v) in &params {
        if let Err(e) = f.set_parameter(n, *v) {
            eprintln!("{n}: {e}");
        }
    }
    let deg = 180.0 / std::f64::consts::PI;
    println!(
        "t,mov,tot,head,incl,head6,maghead,rest,magdist,hoff,bx,by,bz,w,mnorm,mdip,anorm,\
         tilt_sig,head_sig,bias_sig,mxx,myy,mzz,abx,aby,abz,adev,hi"
    );
    let samples = if reversed {
        offline::time_reversed(&rec.samples)
    } else {
        rec.samples.clone()
    };
    let n = samples.len();
    let mut prev: Option<f64> = None;
    for (i, s) in samples.iter().enumerate() {
        feed_sample(&mut f, s, &mut prev);
        let g = s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros);
        if i % every != 0 {
            continue;
        }
        let k = if reversed { n - 1 - i } else { i };
        let Some(r) = truth.get(k) else { break };
        let Some(q_ref) = r.earth_from_body else {
            continue;
        };
        let est = EarthFrame::Enu.from_ned(f.earth_from_body());
        let e = metrics::error_quaternion(&est, &q_ref);
        let a = metrics::error_angles(&e);
        let head = metrics::signed_heading_error(&e);
        let st = f.state();
        let q6 = EarthFrame::Enu.from_ned(st.q6);
        let head6 = metrics::signed_heading_error(&metrics::error_quaternion(&q6, &q_ref));
        let (mnorm, mdip, maghead) = s.mag_ut.map_or((f64::NAN, f64::NAN, f64::NAN), |m| {
            let h = st.q6 * m;
            let hor = (h.x * h.x + h.y * h.y).sqrt();
            let target = -h.y.atan2(h.x);
            let q = EarthFrame::Enu
                .from_ned(UnitQuaternion::from_axis_angle(&Vector3::z_axis(), target) * st.q6);
            let mh = metrics::signed_heading_error(&metrics::error_quaternion(&q, &q_ref));
            (m.norm(), h.z.atan2(hor) * deg, mh * deg)
        });
        let p = &st.covariance;
        let ab = st.gyro_error.accel_bias();
        println!(
            "{:.4},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{:.4},{:.5},{:.5},{:.5},{:.3},{:.3},\
             {:.3},{:.4},{:.4},{:.4},{:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.3}",
            s.time_secs,
            u8::from(r.movement),
            a.total_rad * deg,
            head * deg,
            a.inclination_rad * deg,
            head6 * deg,
            maghead,
            u8::from(st.rest),
            u8::from(st.mag.disturbed),
            st.mag.heading_offset_rad * deg,
            st.bias_rad_per_s.x * deg,
            st.bias_rad_per_s.y * deg,
            st.bias_rad_per_s.z * deg,
            g.norm() * deg,
            mnorm,
            mdip,
            s.accel_m_per_s2.map_or(f64::NAN, |a| a.norm()),
            (p[(0, 0)] + p[(1, 1)]).max(0.0).sqrt() * deg,
            p[(2, 2)].max(0.0).sqrt() * deg,
            (p[(3, 3)] + p[(4, 4)] + p[(5, 5)]).max(0.0).sqrt() * deg,
            st.gyro_error.theta[3] * 100.0,
            st.gyro_error.theta[7] * 100.0,
            st.gyro_error.theta[11] * 100.0,
            ab[0],
            ab[1],
            ab[2],
            st.accel_deviation_sq_m2_per_s4.sqrt(),
            st.mag.hard_iron_offset_ut().norm(),
        );
    }
}
