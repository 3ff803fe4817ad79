//! Live recording details: the x-IMU3 earth-frame setting (the device's "AHRS axes convention" is
//! not in its stream) and the recording of an orientation-only device, replayed through the
//! normal loader. Truth: orientations built here from explicit rotation matrices, and the
//! quaternions the test itself sends.

mod common;

use std::fmt::Write as _;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::live::{
    LiveAction, LivePipeline, LiveSession, LiveSource, ORIENTATION_HEADER, PipelineOptions,
    SourceState,
};
use imulab_core::filter::EarthFrame;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// `frame_from_ned` written out from the axes' names (ENU: x east, y north, z up; NWU: x
/// north, y west, z up).
fn frame_from_ned(frame: EarthFrame) -> Matrix3<f64> {
    match frame {
        EarthFrame::Ned => Matrix3::identity(),
        EarthFrame::Enu => Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
        EarthFrame::Nwu => Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
    }
}

/// The quaternion an x-IMU3 set to `frame` sends for the body at `ned_from_body`.
fn device_quaternion(
    frame: EarthFrame,
    ned_from_body: &UnitQuaternion<f64>,
) -> UnitQuaternion<f64> {
    let m = frame_from_ned(frame) * ned_from_body.to_rotation_matrix().into_inner();
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

fn ximu3_lines(frame: EarthFrame, truth: &[UnitQuaternion<f64>]) -> String {
    let mut s = String::new();
    for (i, q) in truth.iter().enumerate() {
        let d = device_quaternion(frame, q);
        writeln!(
            s,
            "Q,{},{:.6},{:.6},{:.6},{:.6}",
            1_000_000 + i * 10_000,
            d.w,
            d.i,
            d.j,
            d.k
        )
        .expect("write to a String");
    }
    s
}

fn truth_path(n: usize) -> Vec<UnitQuaternion<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            UnitQuaternion::from_euler_angles(
                (-20.0 + 40.0 * t) * DEG,
                (10.0 - 25.0 * t) * DEG,
                (30.0 + 200.0 * t) * DEG,
            )
        })
        .collect()
}

#[test]
fn ximu3_orientations_follow_the_earth_frame_setting() {
    let truth = truth_path(50);
    let last = truth.last().expect("truth");
    for device_frame in EarthFrame::ALL {
        let bytes = ximu3_lines(device_frame, &truth);
        for setting in EarthFrame::ALL {
            let mut p = LivePipeline::new(PipelineOptions {
                ximu3_earth_frame: setting,
                ..PipelineOptions::default()
            });
            p.feed(bytes.as_bytes(), 1.0);
            assert_eq!(p.device_orientations_total(), 50);
            let err = p.earth_from_body().angle_to(last) / DEG;
            if setting == device_frame {
                assert!(
                    err < 0.01,
                    "device {device_frame:?}, set {setting:?}: {err}°"
                );
                // Every orientation of the feed, in order, for the recorder.
                let all = p.new_orientations();
                assert_eq!(all.len(), 50);
                for (o, t) in all.iter().zip(&truth) {
                    assert!(o.earth_from_body.angle_to(t) / DEG < 0.01);
                }
            } else {
                assert!(
                    err > 30.0,
                    "device {device_frame:?}, set {setting:?}: only {err}°"
                );
            }
        }
    }
    // Changing the setting while connected applies to what arrives next.
    let mut p = LivePipeline::new(PipelineOptions::default());
    assert_eq!(p.ximu3_earth_frame(), EarthFrame::Nwu);
    p.set_ximu3_earth_frame(EarthFrame::Enu);
    p.feed(ximu3_lines(EarthFrame::Enu, &truth).as_bytes(), 1.0);
    assert!(p.earth_from_body().angle_to(last) / DEG < 0.01);
}

/// A source that hands out prepared chunks, one per poll.
struct Scripted {
    queue: Vec<Vec<u8>>,
}

impl LiveSource for Scripted {
    fn name(&self) -> String {
        "scripted AHRS".to_owned()
    }
    fn poll(&mut self, _now_secs: f64) -> Vec<u8> {
        if self.queue.is_empty() {
            Vec::new()
        } else {
            self.queue.remove(0)
        }
    }
    fn state(&self) -> SourceState {
        SourceState::Streaming
    }
    fn disconnect(&mut self, _reason: &str) {}
}

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    common::harness(app, egui::vec2(1280.0, 800.0))
}

#[test]
fn an_orientation_only_device_is_recorded_and_replays_as_sent() {
    // Adafruit AHRS `Quaternion:` lines (NWU on the wire), 100 of them, a turn about up.
    let n = 100;
    let nwu: Vec<UnitQuaternion<f64>> = (0..n)
        .map(|i| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), f64::from(i) * 2.0 * DEG)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 10.0 * DEG)
        })
        .collect();
    // NWU → NED: a half turn about north.
    let ned: Vec<UnitQuaternion<f64>> = nwu
        .iter()
        .map(|q| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI) * q)
        .collect();
    let chunks: Vec<Vec<u8>> = nwu
        .chunks(10)
        .map(|c| {
            let mut s = String::new();
            for q in c {
                write!(
                    s,
                    "Quaternion: {:.4}, {:.4}, {:.4}, {:.4}\r\n",
                    q.w, q.i, q.j, q.k
                )
                .expect("write to a String");
            }
            s.into_bytes()
        })
        .collect();
    let mut session = LiveSession::new(Box::new(Scripted { queue: chunks }));
    session.handle(&LiveAction::StartRecording);
    for k in 1..=20 {
        session.step(f64::from(k) * 0.1);
    }
    assert_eq!(session.pipeline().samples_total(), 0);
    assert_eq!(
        session.recorder().map(imulab_app::live::Recorder::len),
        Some(n as usize)
    );
    let files = session
        .handle(&LiveAction::StopRecording)
        .expect("a file to save");
    assert_eq!(
        files.sidecar.kind,
        imulab_app::saved_session::SIDECAR_KIND_ORIENTATIONS
    );
    let (name, bytes) = (files.file_name.clone(), files.csv.clone());
    let text = String::from_utf8(bytes.clone()).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(ORIENTATION_HEADER));
    assert_eq!(lines.count(), n as usize);
    assert!(
        session
            .note
            .as_deref()
            .is_some_and(|s| s.contains("device orientations"))
    );

    // Replay through the normal loader, with its sidecar (opened together, as in the
    // browser): the device's orientations, as sent. Without the sidecar the same rows beside a
    // recording would be taken as its reference orientation.
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: imulab_app::saved_session::sidecar_name(&name),
        bytes: files.sidecar.to_json().into_bytes(),
    });
    app.bridge().send(Command::LoadBytes { name, bytes });
    let mut h = harness(app);
    h.run_steps(4);
    let status = h.state().bridge().status();
    assert!(status.last_error.is_none(), "{:?}", status.last_error);
    assert_eq!(status.samples, n as usize);
    let rate = status.rate_hz.expect("rate");
    assert!((rate - 100.0).abs() < 1.0, "{rate} Hz");
    let loaded = h.state().recording().expect("a recording");
    assert!(loaded.orientation.has_device_orientations());
    for i in [0_usize, 17, 50, 99] {
        let t = loaded.time_of(i);
        let shown = loaded.earth_from_body_at(t);
        let err = shown.angle_to(&ned[i]) / DEG;
        assert!(err < 0.02, "sample {i}: {err}°");
    }
    // The info panel says what it is.
    h.get_by_label_contains("device orientations");
}
