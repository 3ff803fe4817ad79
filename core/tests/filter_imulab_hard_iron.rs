//! imulab's hard-iron fit (`mag_hard_iron_tau_secs`) on simulated recordings: a magnet fastened
//! to the device part-way through a recording (a field fixed in the body frame) is found and
//! corrected, while a recording whose readings the disturbance tests accept, or whose
//! disturbance is fixed in the earth frame (a magnet nearby), gives the same estimates with the
//! fit on as with it off. Errors are BROAD's metrics against the simulator's truth.

use imulab_core::filter::{Imulab, ImulabParams, OrientationFilter, feed_sample, metrics};
use imulab_core::formats::ImuSample;
use imulab_core::formats::reference::reference_from_truth;
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{MagDisturbance, MotionConfig, RestPeriod, SimConfig, SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};

/// When the magnet is fastened, seconds.
const ATTACH_SECS: f64 = 30.0;

/// The magnet's field in the body frame, µT.
const MAGNET_UT: Vector3<f64> = Vector3::new(12.0, -6.0, 25.0);

/// 90 s at 100 Hz, 5 s rest at the start, then the simulator's continuous motion.
fn config(seed: u64) -> SimConfig {
    SimConfig {
        duration_secs: 90.0,
        seed,
        gyro_bias_rad_per_s: Vector3::new(0.004, -0.006, 0.005),
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        motion: MotionConfig {
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 5.0,
            }],
            ..MotionConfig::default()
        },
        ..SimConfig::default()
    }
}

fn filter(hard_iron_tau_secs: Option<f64>) -> Imulab {
    let mut p = ImulabParams::default();
    if let Some(t) = hard_iron_tau_secs {
        p.mag_hard_iron_tau_secs = t;
    }
    Imulab::new(p).expect("valid parameters")
}

fn run(f: &mut Imulab, samples: &[ImuSample]) -> Vec<UnitQuaternion<f64>> {
    let mut prev: Option<f64> = None;
    samples
        .iter()
        .map(|s| {
            feed_sample(f, s, &mut prev);
            f.earth_from_body()
        })
        .collect()
}

/// 9D total and heading RMS error (degrees) from `from_secs` on.
fn errors(est: &[UnitQuaternion<f64>], out: &SimOutput, from_secs: f64) -> [f64; 2] {
    let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
    let reference = reference_from_truth(&times, &out.truth.earth_from_body, from_secs);
    let e = metrics::broad_errors(est, &reference, false).expect("samples scored");
    [e.total_rms_rad.to_degrees(), e.heading_rms_rad.to_degrees()]
}

/// The readings with the magnet's field added from `ATTACH_SECS` on.
fn with_magnet(out: &SimOutput) -> Vec<ImuSample> {
    out.samples
        .iter()
        .map(|s| {
            let mut s = *s;
            if s.time_secs >= ATTACH_SECS {
                s.mag_ut = s.mag_ut.map(|m| m + MAGNET_UT);
            }
            s
        })
        .collect()
}

/// A magnet fastened at 30 s: with the fit the heading holds; without it every reading is
/// disturbed and the heading is the gyro's alone until the steady-field rule adopts a wrong
/// reference.
#[test]
fn a_magnet_fastened_to_the_device_is_found() {
    for seed in [3, 11] {
        let out = simulate(&config(seed)).expect("valid config");
        let given = with_magnet(&out);
        let on = errors(&run(&mut filter(None), &given), &out, ATTACH_SECS + 15.0);
        let off = errors(
            &run(&mut filter(Some(0.0)), &given),
            &out,
            ATTACH_SECS + 15.0,
        );
        let mut f = filter(None);
        run(&mut f, &given);
        let found = f.state().mag.hard_iron_offset_ut();
        println!(
            "seed {seed}: 9D heading from 45 s {:.2}° with the fit, {:.2}° without; offset \
             found {:.2?} µT",
            on[1], off[1], found
        );
        // Refined by every reading once found (a fit of the disturbed readings alone was off
        // by up to 1 µT).
        assert!(
            (found - MAGNET_UT).norm() < 0.3,
            "offset {found:?} against {MAGNET_UT:?}"
        );
        assert!(on[1] < 1.0, "heading {:.2}° with the fit", on[1]);
        assert!(
            on[1] < 0.5 * off[1],
            "with the fit {:.2}° vs without {:.2}°",
            on[1],
            off[1]
        );
    }
}

/// A disturbance fixed in the earth frame (a magnet nearby, 15 s) is no sphere about an
/// offset: the fit finds nothing, and the estimates are those with the fit off, to the bit.
#[test]
fn a_magnet_nearby_changes_nothing() {
    let mut c = config(5);
    c.mag_disturbances = vec![MagDisturbance {
        start_secs: 20.0,
        duration_secs: 15.0,
        field_ned_ut: Vector3::new(0.0, 30.0, 0.0),
    }];
    let out = simulate(&c).expect("valid config");
    let on = run(&mut filter(None), &out.samples);
    let off = run(&mut filter(Some(0.0)), &out.samples);
    assert_eq!(on, off);
}

/// The magnet fastened at 30 s and taken off at 60 s: the offset found goes back to none, and
/// the heading holds after it (while the offset is still in force, a corrected reading that
/// passes the tests by chance, its raw value passing too, is not used: the heading is within
/// 0.3° from 75 s, where using such readings left 0.56°).
#[test]
fn a_magnet_taken_off_leaves_no_offset() {
    let out = simulate(&config(7)).expect("valid config");
    let given: Vec<ImuSample> = with_magnet(&out)
        .into_iter()
        .zip(&out.samples)
        .map(|(s, clean)| if s.time_secs >= 60.0 { *clean } else { s })
        .collect();
    let mut f = filter(None);
    let mut prev: Option<f64> = None;
    let mut found_while_on = Vector3::zeros();
    let mut est = Vec::with_capacity(given.len());
    for s in &given {
        feed_sample(&mut f, s, &mut prev);
        est.push(f.earth_from_body());
        if s.time_secs < 60.0 {
            found_while_on = f.state().mag.hard_iron_offset_ut();
        }
    }
    let after = errors(&est, &out, 75.0);
    println!(
        "found {found_while_on:.2?} µT while on, {:.2?} µT at the end; 9D heading from 75 s \
         {:.2}°",
        f.state().mag.hard_iron_offset_ut(),
        after[1]
    );
    assert!((found_while_on - MAGNET_UT).norm() < 1.0);
    assert_eq!(f.state().mag.hard_iron_offset_ut(), Vector3::zeros());
    assert!(
        after[1] < 0.3,
        "heading {:.2}° after the magnet is off",
        after[1]
    );
}

/// The magnet fastened at 30 s and taken off at 65 s while the device lies still (60–90 s): at
/// rest every reading is one point of the sphere, so no fit can tell the offset is gone; the
/// raw readings, which pass the disturbance tests, do. The offset is dropped within 2.5 s and the
/// heading is the magnetometer's again.
#[test]
fn a_magnet_taken_off_at_rest_leaves_no_offset() {
    let mut c = config(9);
    c.motion.rest_periods.push(RestPeriod {
        start_secs: 60.0,
        duration_secs: 30.0,
    });
    let out = simulate(&c).expect("valid config");
    let off_secs = 65.0;
    let given: Vec<ImuSample> = with_magnet(&out)
        .into_iter()
        .zip(&out.samples)
        .map(|(s, clean)| if s.time_secs >= off_secs { *clean } else { s })
        .collect();
    let mut f = filter(None);
    let mut prev: Option<f64> = None;
    let mut found_while_on = Vector3::zeros();
    let mut dropped_at = None;
    let mut est = Vec::with_capacity(given.len());
    for s in &given {
        feed_sample(&mut f, s, &mut prev);
        est.push(f.earth_from_body());
        let offset = f.state().mag.hard_iron_offset_ut();
        if s.time_secs < off_secs {
            found_while_on = offset;
        } else if dropped_at.is_none() && offset == Vector3::zeros() {
            dropped_at = Some(s.time_secs);
        }
    }
    let after = errors(&est, &out, off_secs + 5.0);
    println!(
        "found {found_while_on:.2?} µT while on, dropped at {dropped_at:?} s; 9D heading from \
         {} s {:.2}°",
        off_secs + 5.0,
        after[1]
    );
    assert!((found_while_on - MAGNET_UT).norm() < 1.0);
    let dropped_at = dropped_at.expect("the offset is dropped");
    assert!(dropped_at < off_secs + 2.5, "dropped at {dropped_at} s");
    assert!(
        after[1] < 0.3,
        "heading {:.2}° after the magnet is off",
        after[1]
    );
}
