//! UI tests of the app's layout: the window's width decides the layout (phone, tablet,
//! desktop), nothing lies outside the window or over something else (the layout report the
//! browser tests read too), resizing works both ways, and the mouse wheel scrolls the columns.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::{Command, LayoutReport};
use imulab_app::orientation::{FilterChoice, FilterSlot};
use imulab_app::panels::top_bar::{MENU_LABEL, SAVE_SESSION_LABEL};

/// The four reference viewports of the issue: a phone, a tablet in portrait, a laptop, a desktop.
const VIEWPORTS: [(f32, f32); 4] = [
    (390.0, 844.0),
    (768.0, 1024.0),
    (1366.0, 768.0),
    (1920.0, 1080.0),
];

fn app_at(size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let mut h = common::harness(ImulabApp::new_for_tests(), size);
    common::settle_orientation(&mut h, 2);
    h
}

/// The layout report of the next frame.
fn report(h: &mut Harness<'static, ImulabApp>) -> LayoutReport {
    let bridge = h.state().bridge();
    bridge.request_layout_report();
    h.run_steps(1);
    bridge.layout_report().expect("a report was asked for")
}

/// Assert that the layout report of the next frame lists no problem.
fn assert_sound(h: &mut Harness<'static, ImulabApp>, context: &str) -> LayoutReport {
    let r = report(h);
    let problems: Vec<String> = r
        .problems
        .iter()
        .map(|p| format!("{} at {:?}", p.what, p.rect))
        .collect();
    assert!(problems.is_empty(), "{context}: {problems:#?}");
    r
}

/// The top of the plots panel in `r` (the window's bottom at 768 points without one).
fn plots_top(r: &LayoutReport) -> f32 {
    r.panels
        .iter()
        .find(|p| p.what == "plots")
        .map_or(768.0, |p| p.rect[1])
}

fn wheel(h: &Harness<'static, ImulabApp>, at: egui::Pos2, dy: f32) {
    h.hover_at(at);
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, dy),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::NONE,
    });
}

#[test]
fn on_a_phone_the_top_bar_is_the_modes_and_one_menu_with_everything_else() {
    let mut h = app_at(egui::vec2(390.0, 844.0));
    let r = assert_sound(&mut h, "phone");
    assert_eq!(r.screen, "phone");
    for (name, rect) in r.panels.iter().map(|p| (&p.what, p.rect)) {
        assert!(
            rect[0] >= -0.5 && rect[2] <= 390.5 && rect[1] >= -0.5 && rect[3] <= 844.5,
            "{name} {rect:?}"
        );
    }
    for mode in ["Orientation", "Calibrate", "Learn"] {
        h.get_by_label(mode);
    }
    assert!(h.query_by_label(SAVE_SESSION_LABEL).is_none());
    h.get_by_label(MENU_LABEL).click();
    h.run_steps(2);
    for label in [
        "Open…",
        SAVE_SESSION_LABEL,
        "Demo",
        "Connect",
        "Model",
        "View",
        "Settings",
    ] {
        h.get_by_label(label);
    }
    // A tap target is at least a finger's width high.
    let button = h.get_by_label(MENU_LABEL).rect();
    assert!(
        button.height() >= imulab_app::screen::MIN_TOUCH_TARGET - 0.5,
        "{button:?}"
    );
}

#[test]
fn every_mode_lays_out_inside_the_window_at_the_four_viewports() {
    for (w, hgt) in VIEWPORTS {
        let mut h = app_at(egui::vec2(w, hgt));
        for mode in ["Orientation", "Calibrate", "Learn"] {
            h.state()
                .bridge()
                .send(Command::SetMode { name: mode.into() });
            h.run_steps(4);
            assert_sound(&mut h, &format!("{mode} at {w}×{hgt}"));
        }
    }
}

#[test]
fn every_phone_tab_lays_out_inside_the_window() {
    let mut h = app_at(egui::vec2(390.0, 844.0));
    for tab in imulab_app::app::PhoneTab::ALL {
        h.get_by_label(tab.label()).click();
        h.run_steps(3);
        assert_sound(&mut h, tab.label());
    }
}

#[test]
fn the_plots_panel_gives_every_plot_a_readable_height() {
    use imulab_app::panels::plots::{COMPACT_PLOT_HEIGHT, MIN_PLOT_HEIGHT};
    // The demo has a reference: its error plot above the three signal plots, each at least a
    // tenth of the window's height (between the compact and the full minimum).
    for (w, hgt) in [(768.0, 1024.0), (1366.0, 768.0), (1920.0, 1080.0)] {
        let plot: f32 = (0.1_f32 * hgt).clamp(COMPACT_PLOT_HEIGHT, MIN_PLOT_HEIGHT);
        let mut h = app_at(egui::vec2(w, hgt));
        let r = assert_sound(&mut h, &format!("plots at {w}×{hgt}"));
        let plots = r
            .panels
            .iter()
            .find(|p| p.what == "plots")
            .unwrap_or_else(|| panic!("no plots panel at {w}×{hgt}"));
        let height = plots.rect[3] - plots.rect[1];
        assert!(
            height >= 4.0 * plot,
            "plots panel {height} high at {w}×{hgt}"
        );
    }
}

#[test]
fn on_a_phone_the_playback_bar_fits_the_window_in_two_rows() {
    let mut h = app_at(egui::vec2(390.0, 844.0));
    let r = assert_sound(&mut h, "phone");
    let bar = r
        .panels
        .iter()
        .find(|p| p.what == "playback_bar")
        .expect("the playback bar");
    assert!(bar.rect[2] <= 390.5, "{:?}", bar.rect);
    for label in [
        "Start",
        imulab_app::panels::playback_bar::POSITION_LABEL,
        imulab_app::panels::playback_bar::SPEED_LABEL,
    ] {
        // (The speed is a slider and its value box, both by that label.)
        for rect in h.get_all_by_label(label).map(|n| n.rect()) {
            assert!(
                rect.right() <= 390.5 && rect.top() >= bar.rect[1] - 0.5,
                "{label} at {rect:?}, bar {:?}",
                bar.rect
            );
        }
    }
}

#[test]
fn resizing_between_the_screen_classes_keeps_the_panels_in_the_window() {
    let mut h = app_at(egui::vec2(1920.0, 1080.0));
    for (w, hgt) in [
        (390.0, 844.0),
        (1366.0, 768.0),
        (768.0, 1024.0),
        (1920.0, 1080.0),
    ] {
        h.set_size(egui::vec2(w, hgt));
        h.run_steps(3);
        let first = assert_sound(&mut h, &format!("resized to {w}×{hgt}"));
        // And it stays: no panel grows frame after frame.
        h.run_steps(5);
        let later = report(&mut h);
        for (a, b) in first.panels.iter().zip(&later.panels) {
            assert_eq!(a.what, b.what);
            let grew = (b.rect[2] - b.rect[0]) - (a.rect[2] - a.rect[0]);
            assert!(grew.abs() < 1.0, "{} grew by {grew} at {w}×{hgt}", a.what);
        }
    }
}

#[test]
fn the_mouse_wheel_scrolls_the_filters_column() {
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    h.get_by_label(imulab_app::panels::filters::DETAILS_LABEL)
        .click();
    h.run_steps(3);
    let before = h
        .get_by_label(imulab_app::panels::filters::DETAILS_LABEL)
        .rect();
    for _ in 0..10 {
        wheel(&h, before.center(), -60.0);
        h.run_steps(1);
    }
    h.run_steps(10);
    let after = h
        .get_by_label(imulab_app::panels::filters::DETAILS_LABEL)
        .rect();
    assert!(after.top() < before.top() - 20.0, "{before:?} -> {after:?}");
}

#[test]
fn the_mouse_wheel_scrolls_the_recording_info() {
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    let before = h.get_by_label("Samples").rect();
    for _ in 0..10 {
        wheel(&h, before.center(), -60.0);
        h.run_steps(1);
    }
    h.run_steps(10);
    let after = h.get_by_label("Samples").rect();
    assert!(after.top() < before.top() - 20.0, "{before:?} -> {after:?}");
}

#[test]
fn with_three_filters_compared_the_orientation_readout_stays_in_view() {
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    let name = imulab_app::orientation::APP_DEFAULT_FILTER;
    h.state_mut().set_filters(FilterChoice {
        slots: vec![
            FilterSlot::named(name),
            FilterSlot::named("mahony"),
            FilterSlot::named("madgwick"),
        ],
    });
    common::settle_orientation(&mut h, 3);
    // The mode selector says "Orientation" too: the readout's heading is the lower one.
    let heading = h
        .get_all_by_label("Orientation")
        .map(|n| n.rect())
        .max_by(|a, b| a.top().total_cmp(&b.top()))
        .expect("the readout's heading");
    let yaw = h.get_by_label_contains("Yaw (").rect();
    let plots_top = plots_top(&report(&mut h));
    assert!(
        yaw.bottom() < plots_top,
        "{heading:?} {yaw:?} below {plots_top}"
    );
}

/// Whether two report rectangles share more than a sliver.
fn rects_overlap(a: [f32; 4], b: [f32; 4]) -> bool {
    let w = a[2].min(b[2]) - a[0].max(b[0]);
    let h = a[3].min(b[3]) - a[1].max(b[1]);
    w > 1.5 && h > 1.5
}

/// The labels the 3D views painted (the cloud's header among them), checked: none over
/// another, and none over the header. Returns the labels.
fn cloud_labels(r: &LayoutReport, context: &str) -> Vec<(String, [f32; 4])> {
    let labels: Vec<(String, [f32; 4])> =
        r.labels.iter().map(|l| (l.what.clone(), l.rect)).collect();
    assert!(
        labels.iter().any(|(says, _)| says.contains(" points")),
        "{context}: the cloud's header is noted: {labels:?}"
    );
    for (k, (a, ra)) in labels.iter().enumerate() {
        for (b, rb) in labels.iter().skip(k + 1) {
            assert!(
                !rects_overlap(*ra, *rb),
                "{context}: {a:?} at {ra:?} over {b:?} at {rb:?}"
            );
        }
    }
    labels
}

#[test]
fn the_clouds_labels_keep_off_its_header_and_inside_it_at_laptop_and_phone_size() {
    // A laptop: the cloud is a small view in the right column, too small for the labels
    // anchored in 3D.
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    let r = assert_sound(&mut h, "Orientation at 1366×768");
    let labels = cloud_labels(&r, "Orientation at 1366×768");
    let side = r
        .panels
        .iter()
        .find(|p| p.what == "side_right")
        .expect("the right column");
    // (The device view's labels, left of it, are noted too: those of the column are the
    // cloud's.)
    for (says, rect) in labels.iter().filter(|(_, r)| r[2] > side.rect[0]) {
        assert!(
            rect[0] >= side.rect[0] && rect[2] <= side.rect[2],
            "{says:?} at {rect:?} outside the right column {:?}",
            side.rect
        );
    }
    // A phone: the cloud fills the Cloud tab, with room for the sphere's and |m|'s labels.
    let mut h = app_at(egui::vec2(390.0, 844.0));
    h.get_by_label("Cloud").click();
    h.run_steps(3);
    let r = assert_sound(&mut h, "phone, Cloud tab");
    let labels = cloud_labels(&r, "phone, Cloud tab");
    assert!(
        labels.iter().any(|(says, _)| says.starts_with("B = ")
            || says.starts_with("mean distance from box centre ")),
        "the sphere's label where there is room: {labels:?}"
    );
    // The Calibrate mode's two clouds at a laptop's size: both headers and the fit's sphere
    // labels.
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".into(),
    });
    h.run_steps(4);
    let r = assert_sound(&mut h, "Calibrate at 1366×768");
    let labels = cloud_labels(&r, "Calibrate at 1366×768");
    assert!(
        labels.iter().filter(|(s, _)| s.starts_with("B = ")).count() >= 2,
        "{labels:?}"
    );
}

#[test]
fn on_a_phone_the_calibrate_clouds_fill_their_tab_with_room_for_their_labels() {
    let mut h = app_at(egui::vec2(390.0, 844.0));
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".into(),
    });
    h.run_steps(4);
    h.get_by_label("Clouds").click();
    h.run_steps(4);
    let r = assert_sound(&mut h, "phone, Calibrate's Clouds tab");
    let labels = cloud_labels(&r, "phone, Calibrate's Clouds tab");
    // Both clouds are high enough for the labels anchored in 3D: the fit's sphere is labelled
    // in each.
    assert!(
        labels.iter().filter(|(s, _)| s.starts_with("B = ")).count() >= 2,
        "{labels:?}"
    );
    // Each takes about half the page: its header is more than 200 points below the other's.
    let headers: Vec<f32> = labels
        .iter()
        .filter(|(s, _)| s.contains(" points"))
        .map(|(_, r)| r[1])
        .collect();
    assert!(
        headers.len() == 2 && headers[1] - headers[0] > 200.0,
        "the clouds' headers at {headers:?}"
    );
    // And the lower one ends within the page, above the playback bar.
    let playback_top = r
        .panels
        .iter()
        .find(|p| p.what == "playback_bar")
        .map(|p| p.rect[1])
        .expect("the playback bar");
    assert!(
        headers[1] + 200.0 < playback_top,
        "{headers:?}, {playback_top}"
    );
}

#[test]
fn at_laptop_size_the_euler_angles_are_above_the_plots() {
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    let plots_top = plots_top(&report(&mut h));
    for label in ["Pitch", "Roll"] {
        let rect = h.get_by_label(label).rect();
        assert!(
            rect.bottom() < plots_top,
            "{label} at {rect:?}, the plots from {plots_top}"
        );
    }
    let yaw = h.get_by_label_contains("Yaw (").rect();
    assert!(yaw.bottom() < plots_top, "{yaw:?} below {plots_top}");
}

#[test]
fn with_the_simulated_device_connected_every_mode_lays_out_inside_the_window() {
    for (w, hgt) in VIEWPORTS {
        let mut h = app_at(egui::vec2(w, hgt));
        h.state()
            .bridge()
            .send(Command::Live(imulab_app::live::LiveAction::ConnectSim(
                imulab_app::live::SimDeviceConfig::default(),
            )));
        h.run_steps(6);
        for mode in ["Orientation", "Calibrate", "Learn"] {
            h.state()
                .bridge()
                .send(Command::SetMode { name: mode.into() });
            h.run_steps(4);
            assert_sound(&mut h, &format!("live, {mode} at {w}×{hgt}"));
        }
    }
}

/// The hints of how the 3D views move ("drag: orbit · …") the next frame painted.
fn view_hints(h: &mut Harness<'static, ImulabApp>) -> Vec<String> {
    report(h)
        .labels
        .into_iter()
        .map(|l| l.what)
        .filter(|says| says.starts_with("drag: orbit"))
        .collect()
}

#[test]
fn the_3d_views_hints_name_touch_gestures_on_a_phone_and_mouse_actions_on_a_laptop() {
    // A phone has no wheel to scroll and no right button: its hints said "scroll: zoom" and
    // "right-click: options". On a touch layout the views zoom with a pinch and open their
    // options on a press held still (`render::camera_input`, egui's long touch).
    let mut h = app_at(egui::vec2(390.0, 844.0));
    for tab in [
        imulab_app::app::PhoneTab::View,
        imulab_app::app::PhoneTab::Cloud,
    ] {
        h.get_by_label(tab.label()).click();
        h.run_steps(3);
        let hints = view_hints(&mut h);
        assert_eq!(hints.len(), 1, "{}: {hints:?}", tab.label());
        for hint in &hints {
            assert!(hint.contains("pinch: zoom"), "{}: {hint:?}", tab.label());
            for mouse in ["scroll", "click", "wheel"] {
                assert!(!hint.contains(mouse), "{}: {hint:?}", tab.label());
            }
        }
    }
    let mut h = app_at(egui::vec2(1366.0, 768.0));
    let hints = view_hints(&mut h);
    assert_eq!(
        hints.len(),
        2,
        "the device view's and the cloud's: {hints:?}"
    );
    for hint in &hints {
        assert!(hint.contains("scroll: zoom"), "{hint:?}");
        assert!(!hint.contains("pinch"), "{hint:?}");
    }
    // A tablet held sideways is laid out as a laptop: once touched, its hints name gestures.
    let at = egui::pos2(600.0, 200.0);
    for phase in [egui::TouchPhase::Start, egui::TouchPhase::End] {
        h.event(egui::Event::Touch {
            device_id: egui::TouchDeviceId(0),
            id: egui::TouchId(0),
            phase,
            pos: at,
            force: None,
        });
        h.run_steps(1);
    }
    let hints = view_hints(&mut h);
    assert_eq!(hints.len(), 2, "{hints:?}");
    for hint in &hints {
        assert!(hint.contains("pinch: zoom"), "touched: {hint:?}");
    }
}

#[test]
fn on_a_phone_a_press_held_on_the_3d_view_opens_its_options_as_its_hint_says() {
    // The touch hint says "hold: options": egui opens a context menu on a touch held still.
    let mut h = app_at(egui::vec2(390.0, 844.0));
    assert!(h.query_by_label("Body axes").is_none());
    let at = egui::pos2(195.0, 400.0);
    let touch = |phase| egui::Event::Touch {
        device_id: egui::TouchDeviceId(0),
        id: egui::TouchId(0),
        phase,
        pos: at,
        force: None,
    };
    let button = |pressed| egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    h.event(touch(egui::TouchPhase::Start));
    h.event(egui::Event::PointerMoved(at));
    h.event(button(true));
    // Held a second and a quarter (the harness steps a quarter of a second).
    h.run_steps(5);
    h.event(touch(egui::TouchPhase::End));
    h.event(button(false));
    h.run_steps(2);
    h.get_by_label("Body axes");
}
