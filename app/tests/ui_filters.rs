//! The filter picker (the app's side): built from core's registry, live parameter editing,
//! internal-state readouts, up to three filters at once (ghost models and the difference
//! plot), the choice persisted, applied to playback and live. Truth: core's filters run
//! directly over the same samples with the same parameters, and the simulator's orientation.

mod common;

use std::collections::HashMap;

use eframe::App as _;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::{Bridge, Command};
use imulab_app::live::{LiveAction, SimDeviceConfig};
use imulab_app::orientation::{FilterChoice, FilterSlot, InternalsPoint, MAX_FILTERS};
use imulab_app::panels::filters::{
    ADD_FILTER_LABEL, DETAILS_LABEL, DIFF_PLOT_TITLE, FILTERS_HEADING, FiltersInput,
    INTERNALS_PLOT_TITLE, REMOVE_FILTER_LABEL, TRUE_BIAS_CAPTION,
};
use imulab_core::filter::{FILTERS, build_filter, run_filter};
use imulab_core::formats::{ImuSample, ParseOptions, parse_bytes};

#[derive(Default)]
struct MemoryStorage(HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    // Tall enough that three filters' parameter lists (imulab's is long) leave the "+ Compare"
    // button on screen without scrolling the side panel.
    common::harness(app, egui::vec2(1280.0, 1800.0))
}

/// 20 s of the simulator (gyro bias, tumbling) as an x-io CSV recording, and its samples as
/// the app will parse them.
fn sim_recording() -> (Vec<u8>, Vec<ImuSample>) {
    let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
        duration_secs: 20.0,
        ..imulab_core::sim::demo_config()
    })
    .expect("sim");
    let bytes = imulab_app::live::recording_bytes(&out.samples);
    let samples = parse_bytes(&bytes, &ParseOptions::default())
        .expect("parse")
        .samples;
    (bytes, samples)
}

fn loaded() -> (Harness<'static, ImulabApp>, Vec<ImuSample>) {
    let (bytes, samples) = sim_recording();
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "sim.csv".to_owned(),
        bytes,
    });
    let mut h = harness(app);
    settle(&mut h);
    (h, samples)
}

/// Frames until the orientation job has finished.
fn settle(h: &mut Harness<'static, ImulabApp>) {
    common::settle_orientation(h, 1);
}

/// Core's filter `name` with `params` run over `samples` directly.
fn core_run(
    name: &str,
    params: &[(&str, f64)],
    samples: &[ImuSample],
) -> Vec<nalgebra::UnitQuaternion<f64>> {
    let mut f = build_filter(name, true).expect("build");
    for (p, v) in params {
        f.set_parameter(p, *v).expect("parameter");
    }
    run_filter(f.as_mut(), samples)
}

#[test]
fn the_picker_offers_every_registered_filter_with_its_parameters_and_state() {
    let (mut h, _) = loaded();
    h.get_by_label(FILTERS_HEADING);
    let primary = FILTERS
        .iter()
        .find(|f| f.name == imulab_app::orientation::APP_DEFAULT_FILTER)
        .expect("default in the registry");
    // The combo box shows the primary's label; opened, it lists the whole registry.
    h.get_by_label(imulab_app::panels::filters::PRIMARY_LABEL)
        .click();
    h.run_steps(2);
    for f in FILTERS {
        assert!(
            h.query_all_by_label(f.label).count() >= 1,
            "{} not offered",
            f.label
        );
    }
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    // The details (parameters, state) are collapsed by default, so that the readouts below stay
    // in view; open the primary's.
    assert!(h.query_all_by_label_contains("bias (").next().is_none());
    h.get_all_by_label(DETAILS_LABEL)
        .next()
        .expect("details")
        .click();
    h.run_steps(2);
    // Every parameter of the primary filter is listed by name.
    let params = build_filter(primary.name, true)
        .expect("build")
        .parameters();
    for p in &params {
        h.get_by_label(p.name);
    }
    // Its internal state: the default filter estimates a gyro bias.
    assert!(h.query_all_by_label_contains("bias (").count() >= 1);
    h.get_by_label(INTERNALS_PLOT_TITLE);
}

#[test]
fn parameter_edits_and_ghost_filters_match_core_run_directly() {
    let (mut h, samples) = loaded();
    let name = imulab_app::orientation::APP_DEFAULT_FILTER;
    let param = build_filter(name, true).expect("build").parameters()[0].clone();
    let value = (param.default * 4.0 + 0.5).clamp(param.min, param.max);
    assert!((value - param.default).abs() > 1e-9);

    // A parameter edit: the recording is recomputed with it.
    let mut slot = FilterSlot::named(name);
    slot.set_param(param.name, Some(value));
    h.state_mut().set_filters(FilterChoice {
        slots: vec![slot.clone()],
    });
    settle(&mut h);
    let edited = core_run(name, &[(param.name, value)], &samples);
    let default = core_run(name, &[], &samples);
    let loaded = h.state().recording().expect("loaded");
    let mut moved = 0.0_f64;
    for i in (0..samples.len()).step_by(97) {
        let shown = loaded.orientation.earth_from_body(i);
        assert!(shown.angle_to(&edited[i]) < 1e-9, "sample {i}");
        moved = moved.max(shown.angle_to(&default[i]));
    }
    assert!(moved > 1e-4, "the edit changed nothing ({moved} rad)");

    // A ghost from the UI: the default filter again, beside the edited primary.
    h.get_by_label(ADD_FILTER_LABEL).click();
    h.run_steps(1);
    assert_eq!(h.state().settings().filters.slots.len(), 2);
    settle(&mut h);
    h.get_by_label(DIFF_PLOT_TITLE);
    let loaded = h.state().recording().expect("loaded");
    let ghost_name = &h.state().settings().filters.slots[1].name;
    let ghost_truth = core_run(ghost_name, &[], &samples);
    let mut worst_diff = 0.0_f64;
    for i in (0..samples.len()).step_by(101) {
        let ghosts = loaded.orientation.ghosts_at(i);
        assert_eq!(ghosts.len(), 1);
        let g = ghosts[0].cast::<f64>();
        // Stored in f32 for drawing: within 0.1° (the angle of nearly equal quaternions is
        // ill-conditioned in their rounding).
        assert!(g.angle_to(&ghost_truth[i]) < 2e-3, "ghost at sample {i}");
        // The difference plot's value: the angle between the two.
        let diff = f64::from(loaded.orientation.trace()[i].diff_deg[0]);
        let want = edited[i].angle_to(&ghost_truth[i]).to_degrees();
        assert!((diff - want).abs() < 1e-3, "diff at {i}: {diff} vs {want}");
        worst_diff = worst_diff.max(diff);
    }
    assert!(worst_diff > 0.0);

    // Up to three, then the button is disabled; Remove takes a ghost away.
    h.get_by_label(ADD_FILTER_LABEL).click();
    h.run_steps(1);
    h.get_by_label(ADD_FILTER_LABEL).click();
    h.run_steps(1);
    assert_eq!(h.state().settings().filters.slots.len(), MAX_FILTERS);
    h.get_all_by_label(REMOVE_FILTER_LABEL)
        .next()
        .expect("a remove button")
        .click();
    h.run_steps(2);
    assert_eq!(h.state().settings().filters.slots.len(), MAX_FILTERS - 1);
}

#[test]
fn the_choice_persists_through_storage() {
    let mut app = ImulabApp::from_parts(None, None, Bridge::default());
    let mut slot = FilterSlot::named(imulab_app::orientation::APP_DEFAULT_FILTER);
    slot.use_mag = false;
    slot.set_param("tau_mag_secs", Some(4.0));
    let choice = FilterChoice {
        slots: vec![FilterSlot::default(), slot],
    };
    app.set_filters(choice.clone());
    let mut storage = MemoryStorage::default();
    app.save(&mut storage);
    let restored = ImulabApp::from_parts(Some(&storage), None, Bridge::default());
    assert_eq!(restored.settings().filters, choice);
}

#[test]
fn live_filters_follow_the_choice_and_keep_state_on_parameter_edits() {
    let mut h = harness(ImulabApp::new_for_tests());
    h.state()
        .bridge()
        .send(Command::Live(LiveAction::ConnectSim(
            imulab_app::live::SimDeviceConfig::default(),
        )));
    h.run_steps(1);
    h.state_mut().set_filters(FilterChoice {
        slots: vec![FilterSlot::default(), FilterSlot::default()],
    });
    // 20 s of app time (the harness steps 1/60 s a frame).
    for _ in 0..20 {
        h.run_steps(60);
    }
    let truth_err = |h: &Harness<'static, ImulabApp>| {
        let live = h.state().live().expect("live");
        let latest = live.pipeline().latest().expect("a sample");
        let truth = live
            .source()
            .as_sim()
            .expect("sim")
            .truth_at(latest.sample.time_secs)
            .expect("truth");
        latest.earth_from_body.angle_to(&truth).to_degrees()
    };
    let live = h.state().live().expect("live");
    assert!(live.pipeline().samples_total() > 1000);
    let ghosts = live.ghosts();
    assert_eq!(ghosts.len(), 1);
    // The same filter twice: the ghost is the primary.
    assert!(ghosts[0].angle_to(&live.earth_from_body()) < 1e-9);
    assert!(truth_err(&h) < 5.0, "{}°", truth_err(&h));
    let samples_before = live.pipeline().samples_total();

    // Edit the ghost's parameter: it keeps its state (no re-initialisation jump), so it stays
    // close to the primary and to the truth right after the edit.
    let mut ghost = FilterSlot::default();
    ghost.set_param("tau_mag_secs", Some(3.0));
    h.state_mut().set_filters(FilterChoice {
        slots: vec![FilterSlot::default(), ghost],
    });
    h.run_steps(6);
    let live = h.state().live().expect("live");
    assert!(live.pipeline().samples_total() > samples_before);
    let params = &live.pipeline().filters().parameters()[1];
    assert!(
        params
            .iter()
            .any(|p| p.name == "tau_mag_secs" && (p.value - 3.0).abs() < 1e-12)
    );
    let g = live.ghosts()[0];
    assert!(
        g.angle_to(&live.earth_from_body()).to_degrees() < 5.0,
        "ghost jumped after the edit"
    );
    assert!(truth_err(&h) < 5.0);
    h.get_by_label(DIFF_PLOT_TITLE);
}

/// Axis by axis, the default filter's bias estimate at the panel's current point (the playback
/// position, or the latest live sample) minus `truth`, °/s; also checks that the plotted trace
/// reaches that point and that the filter's own state agrees with it.
fn bias_error_deg_per_s(input: &FiltersInput, truth_rad_per_s: [f64; 3]) -> [f64; 3] {
    let current = input.current.expect("a current point");
    let last = input.trace.last().expect("a plotted trace");
    let point = current.internals.first().expect("the primary's internals");
    let plotted = last
        .internals
        .first()
        .expect("the primary's plotted internals");
    assert_eq!(plotted, point, "the plot reaches the current point");
    assert!(
        point.flags & InternalsPoint::HAS_BIAS != 0,
        "the default filter estimates a gyro bias"
    );
    let now = input
        .internals
        .first()
        .and_then(|i| i.gyro_bias_rad_per_s)
        .expect("the primary's bias now");
    std::array::from_fn(|k| {
        let plotted = f64::from(point.bias_rad_per_s[k]);
        assert!((plotted - now[k]).abs() < 1e-3_f64.to_radians());
        (plotted - truth_rad_per_s[k]).to_degrees()
    })
}

/// The internal-state plot (collapsed by default) opened, and its caption that says the dashed
/// lines are the true bias.
fn open_internals_plot_with_truth(h: &mut Harness<'static, ImulabApp>) {
    h.get_by_label(INTERNALS_PLOT_TITLE).click();
    h.run_steps(2);
    h.get_by_label(TRUE_BIAS_CAPTION);
}

/// The default filter learns the simulated device's gyro bias (a consumer-grade residual,
/// no rest at all: the device tumbles without pause) in motion: after 60 s of samples the
/// estimate the internal-state plot draws is within 0.1 °/s of the truth on each axis, and the
/// panel is handed the truth to draw as dashed lines.
#[test]
fn live_bias_estimate_converges_to_the_simulated_devices_true_bias() {
    let config = SimDeviceConfig::default();
    let truth: [f64; 3] = config.gyro_bias_rad_per_s.into();
    assert!(truth.iter().all(|b| b.abs() > 0.3_f64.to_radians()));
    // Half a second a frame (within the device's 1 s backlog): 60 s in 120 frames.
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 1000.0))
        .with_step_dt(0.5)
        .build_ui_state(
            |ui, app: &mut ImulabApp| app.ui_contents(ui),
            ImulabApp::new_for_tests(),
        );
    h.run_steps(1);
    h.state()
        .bridge()
        .send(Command::Live(LiveAction::ConnectSim(config.clone())));
    h.run_steps(1);
    let mut errors = [f64::NAN; 3];
    for second in (10..=60).step_by(10) {
        h.run_steps(20);
        let input = h.state().filters_input();
        assert_eq!(input.true_gyro_bias_rad_per_s, Some(truth));
        errors = bias_error_deg_per_s(&input, truth);
        println!(
            "live t={second} s: bias error ({:+.4}, {:+.4}, {:+.4}) °/s",
            errors[0], errors[1], errors[2]
        );
    }
    let live = h.state().live().expect("live");
    let n = live.pipeline().samples_total();
    assert!(n >= 5900, "{n} samples (60 s at 100 Hz)");
    for (axis, e) in ["x", "y", "z"].iter().zip(errors) {
        assert!(e.abs() < 0.1, "bias {axis} off by {e:+.4} °/s after 60 s");
    }
    open_internals_plot_with_truth(&mut h);
}

/// The embedded demo (simulated, with a known gyro bias and two short rests) played in the
/// default filter: at its end the estimate is within 0.1 °/s of the simulator's bias on each
/// axis, and the panel draws that truth. A recording of unknown origin has no truth.
#[test]
fn demo_bias_estimate_converges_to_the_simulators_true_bias() {
    if !imulab_app::demo::has_demo() {
        println!("notice: no demo embedded, skipping");
        return;
    }
    let truth: [f64; 3] = imulab_core::sim::demo_config().gyro_bias_rad_per_s.into();
    let mut app = ImulabApp::new_for_tests();
    app.load_demo();
    let mut h = harness(app);
    settle(&mut h);
    let duration = h.state().recording().expect("the demo").duration_secs;
    // Paused at the end (playing on, it would loop back to the start).
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.state().bridge().send(Command::Seek {
        time_secs: duration,
    });
    h.run_steps(2);
    let input = h.state().filters_input();
    assert_eq!(input.true_gyro_bias_rad_per_s, Some(truth));
    let errors = bias_error_deg_per_s(&input, truth);
    println!(
        "demo t={duration:.1} s: bias error ({:+.4}, {:+.4}, {:+.4}) °/s",
        errors[0], errors[1], errors[2]
    );
    for (axis, e) in ["x", "y", "z"].iter().zip(errors) {
        assert!(
            e.abs() < 0.1,
            "bias {axis} off by {e:+.4} °/s at the demo's end"
        );
    }
    open_internals_plot_with_truth(&mut h);

    // A simulated recording loaded as a file: nothing says it is simulated, so no truth.
    let (h2, _) = loaded();
    assert_eq!(h2.state().filters_input().true_gyro_bias_rad_per_s, None);
}
