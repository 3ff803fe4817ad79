//! UI tests of Learn mode with `egui_kittest` (no GPU: the 3D views draw placeholders). Values
//! are typed into the widgets as a user would; readouts are checked against core's conversions
//! (an independent computation of the same numbers), formatted the way the app formats them.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use imulab_app::ImulabApp;
use imulab_app::learn::euler::{ANGLE_LABELS, EXTRINSIC_LABEL, sequence_choice_text};
use imulab_app::learn::{angles_text, quat_text, row_text, vec_text};
use imulab_core::rotation::convert::Representations;
use imulab_core::rotation::{EulerKind, EulerSequence, quat_from_euler};

fn harness() -> Harness<'static, ImulabApp> {
    common::harness(ImulabApp::new_for_tests(), egui::vec2(1280.0, 800.0))
}

/// The app in Learn mode (chosen with the top-bar button), on the given sub-tab.
fn learn(tab: &str) -> Harness<'static, ImulabApp> {
    let mut h = harness();
    h.get_by_label("Learn").click();
    h.run_steps(2);
    assert_eq!(h.state().settings().mode, imulab_app::settings::Mode::Learn);
    h.get_by_label(tab).click();
    h.run_steps(2);
    h
}

/// Type `text` into the value labelled `label` and press Enter, as a user would.
fn type_into(h: &mut Harness<'static, ImulabApp>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.run_steps(1);
    h.get_by_label(label).type_text(text);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
}

fn set_angles(h: &mut Harness<'static, ImulabApp>, deg: [f64; 3]) {
    for (label, d) in ANGLE_LABELS.iter().zip(deg) {
        type_into(h, label, &d.to_string());
    }
}

fn expected(sequence: EulerSequence, kind: EulerKind, deg: [f64; 3]) -> Representations {
    Representations::from_quat(&quat_from_euler(sequence, kind, deg.map(f64::to_radians)))
}

fn assert_label(h: &Harness<'static, ImulabApp>, text: &str) {
    assert!(
        h.query_all_by_label(text).count() >= 1,
        "no label {text:?} on screen"
    );
}

#[test]
fn typed_angles_drive_every_readout() {
    let mut h = learn("Euler angles");
    let deg = [40.0, -25.0, 70.0];
    set_angles(&mut h, deg);
    let rep = expected(EulerSequence::ZYX, EulerKind::Intrinsic, deg);
    let q = rep.quaternion_wxyz;
    assert_label(&h, &quat_text(q));
    assert_label(&h, &quat_text(q.map(|c| -c)));
    for row in rep.earth_from_body {
        assert_label(&h, &row_text(row));
    }
    for row in rep.body_from_earth {
        assert_label(&h, &row_text(row));
    }
    assert_label(&h, &vec_text(rep.axis_angle.axis));
    // Conjugate (Eqn. 12), q·q* = 1, and log q = half the rotation vector.
    assert_label(&h, &quat_text([q[0], -q[1], -q[2], -q[3]]));
    assert_label(&h, &quat_text([1.0, 0.0, 0.0, 0.0]));
    assert_label(
        &h,
        &format!("{} rad", vec_text(rep.rotation_vector_rad.map(|x| x / 2.0))),
    );
    // The typed triplet itself, and another sequence's (intrinsic ZXZ, extrinsic XYZ).
    assert_label(&h, &angles_text(deg));
    assert_label(
        &h,
        &angles_text(*rep.euler_deg.intrinsic.get(EulerSequence::ZXZ)),
    );
    assert_label(
        &h,
        &angles_text(*rep.euler_deg.extrinsic.get(EulerSequence::XYZ)),
    );
    // Independent check of the core numbers the readouts show: C_RPY of NXP's guide (10.1 Eqn. 24).
    let c = imulab_core::rotation::frame::c_rpy(
        deg[0].to_radians(),
        deg[1].to_radians(),
        deg[2].to_radians(),
    );
    for (r, row) in c.iter().enumerate() {
        for (k, v) in row.iter().enumerate() {
            assert!((v - rep.body_from_earth[r][k]).abs() < 1e-12);
        }
    }
}

#[test]
fn changing_sequence_and_kind_changes_the_readouts() {
    let mut h = learn("Euler angles");
    let deg = [30.0, 50.0, -20.0];
    set_angles(&mut h, deg);
    let zyx = expected(EulerSequence::ZYX, EulerKind::Intrinsic, deg);
    assert_label(&h, &quat_text(zyx.quaternion_wxyz));

    // Extrinsic: the same numbers are now about the fixed axes.
    h.get_by_label(EXTRINSIC_LABEL).click();
    h.run_steps(2);
    let ext = expected(EulerSequence::ZYX, EulerKind::Extrinsic, deg);
    assert_ne!(
        quat_text(ext.quaternion_wxyz),
        quat_text(zyx.quaternion_wxyz)
    );
    assert_label(&h, &quat_text(ext.quaternion_wxyz));
    assert!(h.query_by_label(&quat_text(zyx.quaternion_wxyz)).is_none());
    // Extrinsic ZYX (a, b, c) is intrinsic XYZ (c, b, a).
    assert_label(&h, &angles_text([deg[2], deg[1], deg[0]]));

    // Another sequence: proper ZXZ, extrinsic.
    h.get_by_label("Sequence").click();
    h.run_steps(2);
    h.get_by_label(&sequence_choice_text(EulerSequence::ZXZ))
        .click_accesskit();
    h.run_steps(3);
    assert_eq!(
        h.get_by_label("Sequence")
            .accesskit_node()
            .value()
            .as_deref(),
        Some("ZXZ")
    );
    let zxz = expected(EulerSequence::ZXZ, EulerKind::Extrinsic, deg);
    assert_label(&h, &quat_text(zxz.quaternion_wxyz));
    for row in zxz.earth_from_body {
        assert_label(&h, &row_text(row));
    }
}

#[test]
fn nan_and_extreme_typed_angles_do_not_break_anything() {
    let mut h = learn("Euler angles");
    set_angles(&mut h, [10.0, 20.0, 30.0]);
    type_into(&mut h, ANGLE_LABELS[0], "NaN");
    type_into(&mut h, ANGLE_LABELS[1], "1e300");
    type_into(&mut h, ANGLE_LABELS[2], "-inf");
    h.run_steps(3);
    for tab in [
        "Gimbal lock",
        "Order matters",
        "Interpolation",
        "Vector rotation",
        "Hard & soft iron",
        "Euler angles",
    ] {
        h.get_by_label(tab).click();
        h.run_steps(2);
    }
    assert!(h.query_by_label_contains("NaN").is_none());
}

#[test]
fn gimbal_meter_shows_locked_at_pitch_90() {
    let mut h = learn("Gimbal lock");
    set_angles(&mut h, [30.0, 45.0, 10.0]);
    assert!(
        h.query_by_label(imulab_app::learn::gimbal::LOCKED_TEXT)
            .is_none()
    );
    type_into(&mut h, ANGLE_LABELS[1], "90");
    h.get_by_label(imulab_app::learn::gimbal::LOCKED_TEXT);
    // The first and third angles now do the same thing: at pitch +90° in intrinsic ZYX,
    // R_z(a)·R_y(90°)·R_x(c) = R_z(a − c)·R_y(90°), so (a + d, 90°, c) ≡ (a, 90°, c − d).
    let q = |a: f64, c: f64| {
        quat_from_euler(
            EulerSequence::ZYX,
            EulerKind::Intrinsic,
            [a.to_radians(), std::f64::consts::FRAC_PI_2, c.to_radians()],
        )
    };
    assert!(imulab_core::rotation::angular_distance_rad(&q(50.0, 10.0), &q(30.0, -10.0)) < 1e-9);
    h.get_by_label_contains("Only a − c matters");

    // The guided step goes there too, from anywhere.
    type_into(&mut h, ANGLE_LABELS[1], "10");
    assert!(
        h.query_by_label(imulab_app::learn::gimbal::LOCKED_TEXT)
            .is_none()
    );
    h.get_by_label("Go to the singularity").click();
    h.run_steps(2);
    h.get_by_label(imulab_app::learn::gimbal::LOCKED_TEXT);

    // A proper sequence locks at b = 0, where R_z(a)·R_x(0)·R_z(c) = R_z(a + c).
    h.get_by_label("Sequence").click();
    h.run_steps(2);
    h.get_by_label(&sequence_choice_text(EulerSequence::ZXZ))
        .click_accesskit();
    h.run_steps(2);
    h.get_by_label("Go to the singularity").click();
    h.run_steps(2);
    h.get_by_label(imulab_app::learn::gimbal::LOCKED_TEXT);
    h.get_by_label_contains("Only a + c matters");
}

#[test]
fn vector_rotation_agrees_both_ways() {
    let mut h = learn("Vector rotation");
    set_angles(&mut h, [15.0, -35.0, 120.0]);
    type_into(&mut h, "V x", "0.3");
    type_into(&mut h, "V y", "-2");
    type_into(&mut h, "V z", "1.5");
    let q = quat_from_euler(
        EulerSequence::ZYX,
        EulerKind::Intrinsic,
        [15.0_f64, -35.0, 120.0].map(f64::to_radians),
    );
    let w = q * nalgebra::Vector3::new(0.3, -2.0, 1.5);
    let text = vec_text([w.x, w.y, w.z]);
    h.get_by_label(&format!(
        "{}{text}",
        imulab_app::learn::vector::W_QUAT_PREFIX
    ));
    h.get_by_label(&format!(
        "{}{text}",
        imulab_app::learn::vector::W_MATRIX_PREFIX
    ));
    h.get_by_label(imulab_app::learn::vector::AGREE_TEXT);
    // The angle from V to W by the dot product (Eqns. 19, 20), computed here independently.
    let v = nalgebra::Vector3::new(0.3, -2.0, 1.5);
    let alpha = (v.dot(&w) / (v.norm() * w.norm())).clamp(-1.0, 1.0).acos();
    assert_label(&h, &imulab_app::learn::format_angle_deg(alpha.to_degrees()));
    // Table 26's counts, counted by core.
    h.get_by_label("16 mul + 12 add = 28");
    h.get_by_label("27 mul + 18 add = 45");
    h.get_by_label("9 mul + 6 add = 15");
}

fn recovered_hard_iron(h: &Harness<'static, ImulabApp>) -> [f64; 3] {
    let prefix = imulab_app::learn::iron::RECOVERED_HARD_IRON_PREFIX;
    let node = h.get_by_label_contains(prefix);
    let label = node.accesskit_node().value().unwrap_or_default();
    let inside = label
        .split_once('(')
        .and_then(|(_, rest)| rest.split_once(')'))
        .map(|(inside, _)| inside.to_owned())
        .unwrap_or_default();
    let v: Vec<f64> = inside
        .split(',')
        .map(|s| s.trim().parse().expect("a number"))
        .collect();
    [v[0], v[1], v[2]]
}

#[test]
fn hard_iron_slider_is_recovered_by_the_fit() {
    let mut h = learn("Hard & soft iron");
    type_into(&mut h, "Hard iron x", "25");
    type_into(&mut h, "Hard iron y", "-30");
    type_into(&mut h, "Hard iron z", "7.5");
    let got = recovered_hard_iron(&h);
    for (g, want) in got.iter().zip([25.0, -30.0, 7.5]) {
        assert!((g - want).abs() < 0.3, "recovered {got:?}");
    }
    // A stronger soft iron is still recovered.
    type_into(&mut h, "Scale 1", "1.6");
    let got = recovered_hard_iron(&h);
    for (g, want) in got.iter().zip([25.0, -30.0, 7.5]) {
        assert!((g - want).abs() < 0.3, "recovered {got:?}");
    }
}

#[test]
fn order_and_interpolation_tabs_show_their_results() {
    let mut h = learn("Order matters");
    // 90° about x then 90° about z, against the other order: 120° apart.
    h.get_by_label(imulab_app::learn::order::DISTANCE_LABEL);
    h.get_by_label("120.000°");
    h.get_by_label("Interpolation").click();
    h.run_steps(2);
    let t_label = imulab_app::learn::slerp::T_LABEL;
    let t_before = h
        .get_all_by_label(t_label)
        .find_map(|n| n.accesskit_node().numeric_value());
    h.get_by_label(imulab_app::learn::slerp::PLAY_LABEL).click();
    h.run_steps(30);
    // Still playing after many frames, and t moved.
    h.get_by_label(imulab_app::learn::slerp::PAUSE_LABEL);
    let t_after = h
        .get_all_by_label(t_label)
        .find_map(|n| n.accesskit_node().numeric_value());
    assert_ne!(
        t_before.map(f64::to_bits),
        t_after.map(f64::to_bits),
        "{t_before:?} {t_after:?}"
    );
}

#[test]
fn euler_tab_can_follow_the_recording() {
    let mut h = learn("Euler angles");
    h.state()
        .bridge()
        .send(imulab_app::bridge::Command::SetPlaying { playing: false });
    h.state()
        .bridge()
        .send(imulab_app::bridge::Command::Seek { time_secs: 20.0 });
    h.run_steps(3);
    if h.state().recording().is_none() {
        println!("notice: no embedded demo recording, skipping");
        return;
    }
    h.get_by_label(imulab_app::learn::euler::FOLLOW_LABEL)
        .click();
    h.run_steps(3);
    let recorded = h.state().current_earth_from_body();
    let rep = Representations::from_quat(&recorded);
    assert_label(&h, &quat_text(rep.quaternion_wxyz));
    // The sliders show the recorded angles (intrinsic ZYX, the default sequence).
    let angles = *rep.euler_deg.intrinsic.get(EulerSequence::ZYX);
    assert_label(&h, &angles_text(angles));
    // And back to the sliders.
    h.get_by_label(imulab_app::learn::euler::FOLLOW_LABEL)
        .click();
    h.run_steps(2);
    assert_label(&h, &quat_text(rep.quaternion_wxyz));
}

#[test]
fn every_tab_draws_in_a_narrow_window() {
    let mut h = Harness::builder()
        .with_size(egui::vec2(560.0, 640.0))
        .build_ui_state(
            |ui, app: &mut ImulabApp| app.ui_contents(ui),
            ImulabApp::new_for_tests(),
        );
    h.run_steps(2);
    h.get_by_label("Learn").click();
    h.run_steps(2);
    for tab in imulab_app::learn::LearnTab::ALL {
        h.get_by_label(tab.label()).click();
        h.run_steps(2);
    }
    assert_eq!(h.state().settings().mode, imulab_app::settings::Mode::Learn);
}

#[test]
fn on_a_phone_the_tabs_and_the_source_wrap_within_the_screen() {
    use imulab_app::learn::{LearnContext, LearnMode, LearnTab, SOURCE_TEXT};
    let width = 390.0;
    // The sliders beside the typed values have no accessible name of their own (the typed
    // value carries it, and tests find the value by it), which the check would flag.
    let mut h = Harness::builder()
        .with_size(egui::vec2(width, 844.0))
        .with_accessibility_check(false)
        .build_ui_state(
            |ui, mode: &mut LearnMode| {
                let mut actions = Vec::new();
                let mut ctx = LearnContext {
                    recorded_earth_from_body: None,
                    actions: &mut actions,
                };
                mode.ui(ui, &mut ctx);
            },
            LearnMode::new(None),
        );
    h.run_steps(2);
    for tab in LearnTab::ALL {
        let button = h.get_by_label(tab.label());
        let r = button.rect();
        assert!(
            r.height() >= imulab_app::screen::MIN_TOUCH_TARGET && r.right() <= width,
            "{tab:?}: a tap target on the screen: {r:?}"
        );
        button.click();
        h.run_steps(2);
        assert_eq!(h.state().tab(), tab);
        let source = h.get_by_label(SOURCE_TEXT).rect();
        assert!(
            source.left() >= 0.0 && source.right() <= width,
            "the source note wraps within the screen: {source:?}"
        );
    }
}

#[test]
fn on_an_upright_tablet_the_two_views_of_a_tab_are_one_above_the_other() {
    // Side by side, a tablet's views were strips 190 points wide and 930 high, the scene small
    // in the middle of each; a laptop keeps them side by side.
    for ((w, hgt), stacked) in [((820.0, 1180.0), true), ((1366.0, 768.0), false)] {
        let mut h = common::harness(ImulabApp::new_for_tests(), egui::vec2(w, hgt));
        h.get_by_label("Learn").click();
        h.run_steps(2);
        for (tab, first, second) in [
            (
                "Order matters",
                "q2·q1: q1 first, then q2",
                "q1·q2: q2 first, then q1",
            ),
            (
                "Interpolation",
                "slerp: shortest arc, constant rate",
                "Euler lerp: yaw, pitch, roll each linear",
            ),
            (
                "Hard & soft iron",
                "Raw readings m (what the sensor sees)",
                "Calibrated m_cal = S·(m − h)",
            ),
        ] {
            h.get_by_label(tab).click();
            h.run_steps(3);
            let (a, b) = (h.get_by_label(first).rect(), h.get_by_label(second).rect());
            let context = format!("{tab} at {w}×{hgt}: {first:?} at {a:?}, {second:?} at {b:?}");
            if stacked {
                // The second view starts half-way down, at the first's left edge.
                assert!(
                    b.top() > a.bottom() + 0.35 * hgt && (b.left() - a.left()).abs() < 1.0,
                    "{context}"
                );
            } else {
                assert!(
                    (b.top() - a.top()).abs() < 1.0 && b.left() > a.right(),
                    "{context}"
                );
            }
        }
    }
}
