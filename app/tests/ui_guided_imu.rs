//! The Calibrate mode's guided gyro and accelerometer page: the simulated device plays a
//! guided session through it (prompts, a bar per pose, the turns per axis), the fit reaches
//! the simulator's truth as closely as core's own fit does, Apply puts it in force on the
//! orientation and Send Cal carries its biases; a loaded `imulab simulate --guided-imu`
//! recording works as it plays; a session without a turn about one axis names it, and an axis
//! turned past what it needs says it has enough and how much it turned; the turn bars, the
//! "Missing" line, the prompt and the fit's refusal of an axis count the same turns at every
//! moment of a session; an axis turned enough that the fit finds undetermined is refused, and
//! its bar, the "Missing" line and the prompt ask for the turn the refusal asks for, which then
//! makes the fit; the export says where the file went; the page lays out at phone, tablet and
//! laptop sizes, every turn bar's text inside its bar.

mod common;

use std::fmt::Write as _;

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::guided::progress::{HOLD_SECS, POSES_GOAL, Prompt};
use imulab_app::guided::{APPLY_IMU_LABEL, GUIDED_PAGE_LABEL, PLAY_SIM_LABEL, SIM_NOTE};
use imulab_core::calibration::imu::{ImuCalibration, StillInterval};
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use imulab_core::sim::{GuidedSession, SimConfig, grades};
use nalgebra::{UnitQuaternion, Vector3};

#[path = "../../core/tests/imu_cal_truth/mod.rs"]
mod truth;

#[path = "../../core/tests/imu_turn_sessions/mod.rs"]
mod sessions;

/// The app at `size`, a quarter of a second of app time a frame, on the guided page.
fn guided_page(size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let mut h = Harness::builder()
        .with_size(size)
        .with_step_dt(0.25)
        .build_ui_state(
            |ui, app: &mut ImulabApp| app.ui_contents(ui),
            ImulabApp::new_for_tests(),
        );
    h.run_steps(2);
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".to_owned(),
    });
    h.run_steps(2);
    h.get_by_label(GUIDED_PAGE_LABEL).click();
    h.run_steps(2);
    h
}

/// Load `bytes` as `name` and wait until it is the recording shown (loading runs in the
/// background), its playback paused at `time_secs`.
fn load_at(h: &mut Harness<'static, ImulabApp>, name: &str, bytes: Vec<u8>, time_secs: f64) {
    h.state().bridge().send(Command::LoadBytes {
        name: name.to_owned(),
        bytes,
    });
    for _ in 0..400 {
        h.run_steps(1);
        if h.state().recording().is_some_and(|r| r.name == name) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(
        h.state().recording().is_some_and(|r| r.name == name),
        "{name} loaded"
    );
    seek(h, time_secs);
}

/// Pause playback at `time_secs`.
fn seek(h: &mut Harness<'static, ImulabApp>, time_secs: f64) {
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.state().bridge().send(Command::Seek { time_secs });
    h.run_steps(3);
}

/// The gyro bias's mean over the still intervals (the bias wanders; a constant bias can be its
/// mean), from the simulator's truth of `config`.
fn still_bias(config: &SimConfig, intervals: &[StillInterval]) -> Vector3<f64> {
    let out = imulab_core::sim::simulate(config).expect("sim");
    let still: Vec<usize> = intervals.iter().flat_map(|iv| iv.start..iv.end).collect();
    still
        .iter()
        .map(|&k| out.truth.gyro_bias_series_rad_per_s[k])
        .sum::<Vector3<f64>>()
        / still.len() as f64
}

/// The fit against the truth, within the bounds core's own test reaches on the same grade.
fn assert_near_truth(cal: &ImuCalibration, config: &SimConfig, context: &str) {
    let bias = still_bias(config, &cal.still_intervals);
    let e = truth::errors(&cal.correction(), config, &bias);
    println!("{context}: {} poses, {e:?}", cal.still_intervals.len());
    assert!(e.accel_bias_mg < 1.0, "{context}: {e:?}");
    assert!(e.accel_scale < 5e-4, "{context}: {e:?}");
    assert!(e.gyro_bias_deg_per_s < 0.01, "{context}: {e:?}");
    assert!(e.gyro_scale < 2e-3, "{context}: {e:?}");
    assert!(e.misalignment_deg < 0.12, "{context}: {e:?}");
}

#[test]
fn the_simulated_device_plays_a_guided_session_and_the_fit_reaches_its_truth() {
    let mut h = guided_page(egui::vec2(1400.0, 900.0));
    h.get_by_label(PLAY_SIM_LABEL).click();
    h.run_steps(2);
    // The simulator cannot be turned by hand, and the page says so.
    h.get_by_label(SIM_NOTE);
    let (mut held, mut turned, mut most_poses) = (false, false, 0);
    let mut hold_grew = false;
    let mut last_hold = 0.0;
    // The planned session lasts 118.5 s; 4 frames a second.
    for _ in 0..500 {
        h.run_steps(1);
        let progress = h.state().guided_mode().progress();
        match progress.prompt() {
            Some(Prompt::Hold(secs)) => {
                held = true;
                if secs > last_hold && secs < HOLD_SECS {
                    hold_grew = true;
                    // The ongoing pose's bar shows its seconds.
                    let n = progress.poses().len();
                    h.get_by_label_contains(&format!("{n} · {secs:.1} s"));
                }
                last_hold = secs;
            }
            Some(Prompt::Turn) => {
                turned = true;
                last_hold = 0.0;
            }
            _ => {}
        }
        most_poses = most_poses.max(progress.completed());
    }
    assert!(held && turned && hold_grew, "held {held}, turned {turned}");
    // The page's plan: the rest is its first attitude, then the other eleven.
    assert_eq!(most_poses, POSES_GOAL, "the rest and 11 attitudes");
    h.get_by_label_contains(&format!("Poses done: {POSES_GOAL}"));
    h.get_by_label("Every axis is turned enough for its scale.");
    let cal = h
        .state()
        .guided_mode()
        .calibration()
        .expect("a fit")
        .clone();
    let config = h
        .state()
        .live()
        .expect("live")
        .source()
        .as_sim()
        .expect("sim")
        .guided_session()
        .expect("a guided session")
        .clone();
    assert_near_truth(&cal, &config, "simulated device");

    // Apply: the live orientation uses the calibrated gyro and accelerometer.
    h.get_by_label(APPLY_IMU_LABEL).click();
    h.run_steps(2);
    h.get_by_label("The orientation uses this calibration.");
    let live = h.state().live().expect("live");
    assert_eq!(live.imu_correction(), Some(&cal.correction()));
    // Send Cal carries the biases with the magnetometer calibration.
    if live.pipeline().calibration_in_force().is_some() {
        h.state()
            .bridge()
            .send(Command::Live(imulab_app::live::LiveAction::SendCal));
        h.run_steps(4);
        let sim = h
            .state()
            .live()
            .expect("live")
            .source()
            .as_sim()
            .expect("sim");
        let stored = sim.stored_calibration().expect("a packet arrived");
        for i in 0..3 {
            let sent = f64::from(stored.gyro_offset_rad_s[i]);
            assert!(
                (sent - cal.gyro_bias_rad_per_s[i]).abs() <= 5e-4 + 1e-7,
                "{i}"
            );
            let sent = f64::from(stored.accel_offset_m_s2[i]);
            assert!(
                (sent - cal.accel_bias_m_per_s2[i]).abs() <= 5e-4 + 1e-7,
                "{i}"
            );
        }
    }
}

/// What `imulab simulate --guided-imu 16 --grade mpu6050 --seed SEED` simulates.
fn guided_config(seed: u64) -> SimConfig {
    let base = GuidedSession::default().config(SimConfig {
        seed,
        ..SimConfig::default()
    });
    grades::grade("mpu6050").expect("grade").apply(base)
}

#[test]
fn a_loaded_guided_recording_plays_through_the_page_and_the_orientation_uses_the_fit() {
    let config = guided_config(3);
    let (bytes, _, out) = common::sim_recording(&config);
    let mut h = guided_page(egui::vec2(1366.0, 768.0));
    // At 30 s: the rest and four attitudes, the fifth held for 3.5 s; no fit yet.
    load_at(&mut h, "guided.csv", bytes, 30.0);
    let progress = h.state().guided_mode().progress();
    assert_eq!(progress.completed(), 4, "poses done at 30 s");
    assert_eq!(progress.poses().len(), 5, "poses at 30 s");
    assert!(matches!(progress.prompt(), Some(Prompt::Hold(_))));
    assert!(h.state().guided_mode().calibration().is_none());
    h.get_by_label_contains("Poses done: 4");
    h.get_by_label("The fit runs once 9 poses are in.");
    // Played to the end.
    seek(&mut h, 200.0);
    let cal = h
        .state()
        .guided_mode()
        .calibration()
        .expect("a fit at the end")
        .clone();
    assert_near_truth(&cal, &config, "loaded recording");

    // The raw orientation, then the calibrated one, against the truth.
    let error = |h: &mut Harness<'static, ImulabApp>| {
        common::settle_orientation(h, 1);
        let r = h.state().recording().expect("recording");
        let n = r.samples().len();
        (0..n)
            .step_by(10)
            .map(|k| {
                let shown: UnitQuaternion<f64> = r.orientation.earth_from_body(k);
                shown.angle_to(&out.truth.earth_from_body[k]).to_degrees()
            })
            .sum::<f64>()
            / (n / 10) as f64
    };
    let raw = error(&mut h);
    h.get_by_label(APPLY_IMU_LABEL).click();
    h.run_steps(2);
    let r = h.state().recording().expect("recording");
    assert_eq!(r.imu_correction, Some(cal.correction()));
    assert_eq!(r.orientation.imu_correction(), Some(&cal.correction()));
    let calibrated = error(&mut h);
    println!("mean orientation error: raw {raw:.3}°, calibrated {calibrated:.3}°");
    assert!(calibrated < raw, "raw {raw}°, calibrated {calibrated}°");

    // An export says where the file went (or why it could not go).
    if std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some() {
        println!("notice: a session bus is reachable, skipping the save");
        return;
    }
    h.get_by_label("JSON").click();
    let mut shown = false;
    for _ in 0..200 {
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(5));
        if let (_, Some(report)) = imulab_app::platform::last_save() {
            let text = imulab_app::calibrate::save_report_text(&report);
            if text.contains("imu_calibration.json") && h.query_all_by_label(&text).next().is_some()
            {
                shown = true;
                break;
            }
        }
    }
    assert!(shown, "the save's outcome is shown beside the buttons");
}

/// A recording at 100 Hz: 3 s still flat, then `turns` (axis, angle in degrees) each over 2 s
/// followed by a second more still than the hold the page asks for, the accelerometer reading
/// gravity, the gyro the turns.
fn turns_csv(turns: &[(Vector3<f64>, f64)]) -> String {
    let mut s = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
         Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)\n",
    );
    let rate = 100.0;
    let mut q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let mut k = 0usize;
    let mut row = |s: &mut String, q: &UnitQuaternion<f64>, w_deg: Vector3<f64>| {
        let up = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
        // A little noise, so that "still" has a variance to learn from.
        let n = |i: usize| ((k * 7 + i * 13) % 17) as f64 / 17.0 - 0.5;
        writeln!(
            s,
            "{:.3},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5}",
            k as f64 / rate,
            w_deg.x + 0.02 * n(0),
            w_deg.y + 0.02 * n(1),
            w_deg.z + 0.02 * n(2),
            up.x + 1e-3 * n(3),
            up.y + 1e-3 * n(4),
            up.z + 1e-3 * n(5),
        )
        .expect("write");
        k += 1;
    };
    for _ in 0..300 {
        row(&mut s, &q, Vector3::zeros());
    }
    for (axis, angle_deg) in turns {
        let w = axis * (angle_deg / 2.0);
        for _ in 0..200 {
            q *= UnitQuaternion::from_scaled_axis(w.map(f64::to_radians) / rate);
            row(&mut s, &q, w);
        }
        for _ in 0..((HOLD_SECS + 1.0) * rate) as usize {
            row(&mut s, &q, Vector3::zeros());
        }
    }
    s
}

/// The guided page after a session of ten turns of 90° about x and y in turn (six about x,
/// four about y) and none about z, each about an axis that is level then (a turn about the
/// vertical changes nothing the accelerometer sees, so it would not separate two poses).
fn no_yaw_session() -> Harness<'static, ImulabApp> {
    let (x, y) = (Vector3::x(), Vector3::y());
    let turns: Vec<(Vector3<f64>, f64)> = [(x, 90.0), (x, -90.0), (y, 90.0), (y, -90.0)]
        .into_iter()
        .cycle()
        .take(10)
        .collect();
    let mut h = guided_page(egui::vec2(1366.0, 768.0));
    load_at(&mut h, "no_yaw.csv", turns_csv(&turns).into_bytes(), 200.0);
    h
}

#[test]
fn a_session_without_a_turn_about_z_says_that_turn_is_missing() {
    let h = no_yaw_session();
    let progress = h.state().guided_mode().progress();
    assert_eq!(progress.completed(), 11);
    let turned = progress.turned_rad().map(f64::to_degrees);
    assert!(
        turned.x > 300.0 && turned.y > 300.0 && turned.z < 20.0,
        "{turned:?}"
    );
    h.get_by_label_contains("Missing: a turn about z");
    // Core refuses the gyro scale of an unturned axis, with the reason.
    let e = h.state().guided_mode().fit_error().expect("refused");
    assert!(e.contains("z axis"), "{e}");
}

/// The degrees in `text` after `after` (e.g. 391 in "x: enough, 391° turned" after ", ").
fn degrees_after(text: &str, after: &str) -> f64 {
    let rest = &text[text.find(after).map_or(0, |i| i + after.len())..];
    let number: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    number.parse().unwrap_or(f64::NAN)
}

#[test]
fn an_axis_turned_past_what_it_needs_says_it_has_enough_and_how_much_it_turned() {
    // The bar of an axis turned past what its scale needs read "x: 540° of 180°".
    let h = no_yaw_session();
    let needed = h.state().guided_mode().options().min_turn_rad.to_degrees();
    assert!((needed - 180.0).abs() < 1e-9, "{needed}");
    // The one label that starts with `prefix` ("Missing: a turn about z: …" holds "z: " too).
    let label = |h: &Harness<'static, ImulabApp>, prefix: &str| {
        let found: Vec<String> = h
            .query_all_by_label_contains(prefix)
            .filter_map(|n| n.accesskit_node().label())
            .filter(|t| t.starts_with(prefix))
            .collect();
        assert_eq!(found.len(), 1, "{prefix:?}: {found:?}");
        found[0].clone()
    };
    for (axis, truth_deg) in [("x", 540.0), ("y", 360.0)] {
        let text = label(&h, &format!("{axis}: enough, "));
        let turned = degrees_after(&text, ", ");
        assert!((turned - truth_deg).abs() < 5.0, "{text:?}");
        assert!(text.ends_with("° turned (180° needed)"), "{text:?}");
    }
    // The axis not turned still counts up to what it needs.
    let z = label(&h, "z: ");
    assert!(degrees_after(&z, "z: ") < 20.0, "{z:?}");
    assert!(z.ends_with("° of 180°"), "{z:?}");
    // No bar counts past its end, and the line under the bars agrees with them.
    assert!(
        h.query_all_by_label_contains("° of ")
            .filter_map(|n| n.accesskit_node().label())
            .all(|t| degrees_after(&t, ": ") < needed),
    );
    h.get_by_label_contains("Missing: a turn about z");
}

#[test]
fn the_page_lays_out_at_phone_tablet_and_laptop_sizes() {
    let (bytes, _, _) = common::sim_recording(&guided_config(4));
    // A refused session with a turn going on: the longest prompt, bar text and refusal.
    let mut no_z = sessions::plan_by_x_and_y_turns(HOLD_SECS + 1.0);
    no_z.extend([
        sessions::Step::Turn(Vector3::z(), 200.0, 3.0),
        sessions::Step::Hold(0.6),
    ]);
    let no_z = sessions::session(&no_z, &sessions::GyroErrors::consumer());
    let no_z = xio_csv_string(&no_z, &CsvWriteOptions::default()).into_bytes();
    // Turned enough about z in one turn, held: z undetermined, the longest bar text.
    let mut one_z = sessions::plan_by_x_and_y_turns(HOLD_SECS + 1.0);
    one_z.extend([
        sessions::Step::Turn(Vector3::z(), 200.0, 3.0),
        sessions::Step::Hold(HOLD_SECS + 1.0),
    ]);
    // And the turn it asks for going on: the bar's text while it turns.
    let mut turning = one_z.clone();
    turning.extend([
        sessions::Step::Turn(Vector3::z(), 90.0, 2.0),
        sessions::Step::Hold(0.6),
    ]);
    let turning = sessions::session(&turning, &sessions::GyroErrors::consumer());
    let turning = xio_csv_string(&turning, &CsvWriteOptions::default()).into_bytes();
    let one_z = sessions::session(&one_z, &sessions::GyroErrors::consumer());
    let one_z = xio_csv_string(&one_z, &CsvWriteOptions::default()).into_bytes();
    for size in [(390.0, 844.0), (768.0, 1024.0), (1366.0, 768.0)] {
        let laid_out = |h: &mut Harness<'static, ImulabApp>, what: &str| {
            h.run_steps(2);
            let bridge = h.state().bridge();
            bridge.request_layout_report();
            h.run_steps(1);
            let report = bridge.layout_report().expect("a report");
            let problems: Vec<String> = report
                .problems
                .iter()
                .map(|p| format!("{} at {:?}", p.what, p.rect))
                .collect();
            assert!(problems.is_empty(), "{what} at {size:?}: {problems:#?}");
        };
        let mut h = guided_page(egui::vec2(size.0, size.1));
        load_at(&mut h, "guided.csv", bytes.clone(), 200.0);
        assert!(h.state().guided_mode().calibration().is_some(), "{size:?}");
        laid_out(&mut h, "a fit");
        h.get_by_label(APPLY_IMU_LABEL);
        let mut h = guided_page(egui::vec2(size.0, size.1));
        load_at(&mut h, "no_z.csv", no_z.clone(), 200.0);
        assert!(h.state().guided_mode().fit_error().is_some(), "{size:?}");
        laid_out(&mut h, "a refusal");
        h.get_by_label_contains("Now turn about z");
        assert_bar_texts_fit(&h, &format!("a refusal at {size:?}"));
        let mut h = guided_page(egui::vec2(size.0, size.1));
        load_at(&mut h, "one_z.csv", one_z.clone(), 200.0);
        let e = h.state().guided_mode().fit_error().expect("refused");
        assert!(
            e.contains("z gyro's scale and axis are not determined"),
            "{e}"
        );
        laid_out(&mut h, "an undetermined axis");
        h.get_by_label_contains("Now turn about z again");
        assert_bar_texts_fit(&h, &format!("an undetermined axis at {size:?}"));
        let mut h = guided_page(egui::vec2(size.0, size.1));
        load_at(&mut h, "turning.csv", turning.clone(), 200.0);
        laid_out(&mut h, "the turn it asks for");
        h.get_by_label_contains("z: 206°, turning again: +93° when held still");
        assert_bar_texts_fit(&h, &format!("the turn it asks for at {size:?}"));
    }
}

/// Every turn bar's text fits inside its bar (egui clips a progress bar's text to the bar
/// rather than wrap it): measured with the font the bar lays it out in.
fn assert_bar_texts_fit(h: &Harness<'static, ImulabApp>, context: &str) {
    let spacing = h.ctx.global_style().spacing.item_spacing.x;
    let font = egui::TextStyle::Button.resolve(&h.ctx.global_style());
    for prefix in ["x: ", "y: ", "z: "] {
        for node in h.query_all_by_label_contains(prefix) {
            let Some(text) = node.accesskit_node().label() else {
                continue;
            };
            if !(text.starts_with(prefix) && text.contains('°')) {
                continue;
            }
            let width = h.ctx.fonts_mut(|f| {
                f.layout_no_wrap(text.clone(), font.clone(), egui::Color32::WHITE)
                    .size()
                    .x
            });
            let room = node.rect().width() - spacing;
            println!("{context}: {text:?} {width:.0} px in {room:.0} px");
            assert!(
                width <= room,
                "{context}: {text:?} is {width} px in {room} px"
            );
        }
    }
}

/// The labels of the page's three turn bars, x, y and z ("x: 120° of 180°", "x: enough, …").
fn turn_bars(h: &Harness<'static, ImulabApp>) -> [String; 3] {
    ["x: ", "y: ", "z: "].map(|prefix| {
        let found: Vec<String> = h
            .query_all_by_label_contains(prefix)
            .filter_map(|n| n.accesskit_node().label())
            .filter(|t| t.starts_with(prefix) && t.contains('°'))
            .collect();
        assert_eq!(found.len(), 1, "{prefix:?}: {found:?}");
        found[0].clone()
    })
}

/// The angle a turn bar shows as turned, degrees ("z: enough, 540° turned …" or "z: 40° of …").
fn bar_degrees(text: &str) -> f64 {
    degrees_after(text, if text.contains("enough") { ", " } else { ": " })
}

/// Play `samples` through the page a second at a time; at every step the turn bars, the
/// "Missing" line, the prompt and the fit's refusal of an axis must agree: a refused axis's bar
/// shows the angle the refusal quotes and does not say it has enough, an axis whose bar has
/// enough is never the one refused, an axis turned enough that the fit finds undetermined has
/// a bar and a "Missing" line that ask for the turn the refusal asks for, and no prompt says
/// the fit is below beside a refusal. Returns the page at the end.
fn play_checking_turns(name: &str, samples: &[ImuSample]) -> Harness<'static, ImulabApp> {
    let csv = xio_csv_string(samples, &CsvWriteOptions::default());
    let end = samples.last().map_or(0.0, |s| s.time_secs);
    // Tall enough for the whole side column (the refusal under the bars) without scrolling.
    let mut h = guided_page(egui::vec2(1366.0, 1600.0));
    load_at(&mut h, name, csv.into_bytes(), 1.0);
    let (mut refusals, mut undetermined) = (0, 0);
    let mut t = 1.0;
    while t < end + 1.0 {
        seek(&mut h, t);
        let bars = turn_bars(&h);
        let enough = bars.clone().map(|b| b.contains("enough"));
        let missing = |axis: &str| {
            h.query_all_by_label_contains(&format!("Missing: a turn about {axis}"))
                .next()
                .is_some()
        };
        let mode = h.state().guided_mode();
        if enough.iter().all(|&e| e) {
            assert!(!missing(""), "{t} s: {bars:?} and a turn missing");
            // The fit follows at once, not at the next pose.
            if mode.progress().completed() >= mode.options().min_poses {
                assert!(
                    mode.calibration().is_some(),
                    "{t} s: {bars:?}, {:?}",
                    mode.fit_error()
                );
            }
        }
        if let Some(e) = mode.fit_error()
            && let Some(i) = ["x", "y", "z"]
                .iter()
                .position(|a| e.contains(&format!("about its {a} axis")))
        {
            refusals += 1;
            // Both whole degrees as written: the same figure.
            let quoted = degrees_after(&e, "turned only ");
            assert!(
                (quoted - bar_degrees(&bars[i])).abs() < 0.5,
                "{t} s: {e:?} beside {bars:?}"
            );
            assert!(!enough[i], "{t} s: {e:?} beside {bars:?}");
            let axis = ["x", "y", "z"][i];
            assert!(
                missing(&format!("{axis}:")),
                "{t} s: {e:?}, {axis} not missing"
            );
            // The refusal is on the page too, not only in the state.
            h.get_by_label(&e);
        }
        if let Some(e) = mode.fit_error()
            && let Some(i) = ["x", "y", "z"]
                .iter()
                .position(|a| e.contains(&format!("the {a} gyro's scale and axis are not")))
        {
            undetermined += 1;
            let axis = ["x", "y", "z"][i];
            // Turned enough, so not that; the bar and the "Missing" line ask for what the
            // refusal asks for, in its words.
            assert!(!enough[i], "{t} s: {e:?} beside {bars:?}");
            let again = format!("about {axis} again from another attitude");
            assert!(e.contains(&again), "{e}");
            assert!(
                bars[i].contains("turn again from another attitude")
                    || bars[i].contains("turning again"),
                "{t} s: {e:?} beside {bars:?}"
            );
            h.get_by_label_contains(&format!("Missing: another turn about {axis}, from another"));
            assert!(!missing(""), "{t} s: {e:?} and a turn missing");
            h.get_by_label(&e);
        }
        if mode.fit_error().is_some() {
            assert!(
                h.query_by_label_contains("All poses in: the fit is below")
                    .is_none(),
                "{t} s: {:?} beside 'the fit is below'",
                mode.fit_error()
            );
            assert!(h.query_by_label(APPLY_IMU_LABEL).is_none(), "{t} s");
        }
        t += 1.0;
    }
    println!(
        "{name}: {refusals} seconds with an axis turned too little, {undetermined} with one undetermined"
    );
    h
}

#[test]
fn the_turn_bars_and_the_fits_refusal_count_the_same_turns_as_the_session_plays() {
    let errors = sessions::GyroErrors::consumer();
    let z = Vector3::z();
    // Every attitude of the plan reached by turns about x and y, held a second more than the
    // page asks; then, the z turn missing, 200° about z (level in the last attitude) with the
    // board put down only for 0.6 s as the recording ends: that turn is not between two still
    // attitudes yet, so the fit does not count it, and neither may the bar.
    let mut steps = sessions::plan_by_x_and_y_turns(HOLD_SECS + 1.0);
    steps.extend([
        sessions::Step::Turn(z, 200.0, 3.0),
        sessions::Step::Hold(0.6),
    ]);
    let h = play_checking_turns("no_z_yet.csv", &sessions::session(&steps, &errors));
    let progress = h.state().guided_mode().progress();
    assert_eq!(progress.completed(), POSES_GOAL);
    let e = h.state().guided_mode().fit_error().expect("z refused");
    assert!(e.contains("about its z axis"), "{e}");
    let [_, _, z_bar] = turn_bars(&h);
    // The turn going on shows beside the bar as what it adds once the board is held still:
    // the gyro reads its scale (1.03) times the 200° turned.
    let pending = degrees_after(&z_bar, "+");
    assert!(bar_degrees(&z_bar) < 2.0, "{z_bar:?}");
    assert!((pending - 206.0).abs() < 2.0, "{z_bar:?}");
    assert!(z_bar.ends_with("° when held still"), "{z_bar:?}");
    // Every target is taken, so the prompt says which turn is missing.
    h.get_by_label_contains("Now turn about z: stand it on an edge");
    h.get_by_label_contains("Missing: a turn about z: stand it on an edge");
    // The refusal is what the page says of the fit, not that it waits for poses.
    assert!(h.query_by_label_contains("The fit runs once").is_none());

    // The same attitudes with the turns about a level z put in, in several attitudes: the bars
    // fill, and the fit, refused while z is short, is made as soon as z has enough.
    let mut steps = sessions::plan_by_x_and_y_turns(HOLD_SECS + 1.0);
    for axis in [Vector3::x(), Vector3::y()] {
        for (axis, angle_deg) in [(axis, 90.0), (z, 120.0), (z, -60.0)] {
            steps.extend([
                sessions::Step::Turn(axis, angle_deg, 2.0),
                sessions::Step::Hold(HOLD_SECS + 1.0),
            ]);
        }
    }
    let h = play_checking_turns("z_at_last.csv", &sessions::session(&steps, &errors));
    let bars = turn_bars(&h);
    assert!(bars.iter().all(|b| b.contains("enough")), "{bars:?}");
    h.get_by_label("Every axis is turned enough for its scale.");
    let cal = h.state().guided_mode().calibration().expect("a fit");
    assert!((cal.gyro_matrix[(2, 2)] * errors.scale.z - 1.0).abs() < 2e-3);
    // The fit was made when the last pose had been held long enough, with the turns the bars
    // show (the last still mean, a little longer now, moves its turn's bias a little).
    let shown = h.state().guided_mode().progress().turned_rad();
    assert!(
        (cal.turned_rad - shown).amax() < 1e-3,
        "{:?} {shown:?}",
        cal.turned_rad
    );
}

#[test]
fn an_axis_turned_enough_but_not_determined_is_refused_and_every_panel_asks_for_the_same_turn() {
    let errors = sessions::GyroErrors::consumer();
    let z = Vector3::z();
    // Every attitude of the plan reached by turns about x and y, then one turn of 200° about a
    // level z, held: z counts 206°, past the 180° it needs, but one turn carries one gravity
    // direction into another, as a whole family of turns about other axes would, and leaves
    // z's scale and direction free. The page offered that fit to apply and export ("z: enough").
    let mut steps = sessions::plan_by_x_and_y_turns(HOLD_SECS + 1.0);
    steps.extend([
        sessions::Step::Turn(z, 200.0, 3.0),
        sessions::Step::Hold(HOLD_SECS + 1.0),
    ]);
    let h = play_checking_turns("one_z_turn.csv", &sessions::session(&steps, &errors));
    let mode = h.state().guided_mode();
    assert_eq!(mode.progress().completed(), POSES_GOAL + 1);
    assert!(mode.calibration().is_none(), "{:?}", mode.calibration());
    let e = mode.fit_error().expect("z refused");
    println!("{e}");
    assert!(
        e.contains("the z gyro's scale and axis are not determined"),
        "{e}"
    );
    let [x_bar, y_bar, z_bar] = turn_bars(&h);
    assert!(
        x_bar.contains("enough") && y_bar.contains("enough"),
        "{x_bar} {y_bar}"
    );
    let z_deg = degrees_after(&z_bar, "z: ");
    assert!((z_deg - 206.0).abs() < 2.0, "{z_bar:?}");
    assert_eq!(
        z_bar,
        format!("z: {z_deg:.0}°, turn again from another attitude")
    );
    h.get_by_label_contains("Missing: another turn about z, from another attitude");
    // Every target is taken: the prompt asks for that turn, and no panel says the fit is in.
    h.get_by_label_contains("Now turn about z again, from another attitude");
    assert!(h.query_by_label_contains("All poses in").is_none());
    assert!(
        h.query_by_label_contains("Every axis is turned enough")
            .is_none()
    );
    assert!(h.query_by_label(APPLY_IMU_LABEL).is_none());

    // Doing what all of them ask, a quarter turn on about z, then held: the fit is made, its z
    // scale near the truth, and every panel says so.
    steps.extend([
        sessions::Step::Turn(z, 90.0, 2.0),
        sessions::Step::Hold(HOLD_SECS + 1.0),
    ]);
    let h = play_checking_turns("z_again.csv", &sessions::session(&steps, &errors));
    let bars = turn_bars(&h);
    assert!(bars.iter().all(|b| b.contains("enough")), "{bars:?}");
    h.get_by_label("Every axis is turned enough for its scale.");
    h.get_by_label_contains("All poses in: the fit is below");
    let cal = h.state().guided_mode().calibration().expect("a fit");
    let z_scale_error = cal.gyro_matrix[(2, 2)] * errors.scale.z - 1.0;
    println!(
        "after a quarter turn more: z scale error {:.4} %",
        z_scale_error * 100.0
    );
    assert!(z_scale_error.abs() < 2e-3, "{z_scale_error}");
    h.get_by_label(APPLY_IMU_LABEL);
}
