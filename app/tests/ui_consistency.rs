//! UI tests of what a user reads off the screen: numbers that two places show agree, and
//! readouts say what they are (the playback time of a one-minute recording, the cloud's mean
//! beside the fitted hard iron, the Learn mode's recorded orientation in the readouts' north,
//! the field lesson's labels clear of each other on a phone, the playback speed at every size,
//! the field's angles in the three modes that show them, the error plot's RMS against the
//! table's, the gimbal lesson's angles, the clouds' spheres' field strength against Calibrate's),
//! that the small cloud view never draws over its legend and that a page opens at its top.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::{Command, LayoutReport};

/// The app with a generated recording of `n` samples at 50 Hz loaded, at `size`.
fn loaded(n: usize, size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "spin.csv".to_owned(),
        bytes: common::xio_csv(n, 50.0, 30.0).into_bytes(),
    });
    let mut h = common::harness(app, size);
    common::settle_orientation(&mut h, 2);
    h
}

#[test]
fn a_recording_of_59_98_seconds_ends_at_0_59_9_as_its_info_says_59_98_s() {
    // 3000 samples at 50 Hz, like the demo: the last one at 59.98 s. The clock once split the
    // time before rounding it ("0:60.0"), then rounded it to "1:00.0" beside the info's
    // "59.98 s": it counts down to the tenth as a clock does, and the two agree.
    let mut h = loaded(3000, egui::vec2(1280.0, 800.0));
    h.get_by_label_contains(" / 0:59.9");
    for wrong in [" / 0:60.0", " / 1:00.0"] {
        assert!(h.query_by_label_contains(wrong).is_none(), "{wrong}");
    }
    if h.query_by_label("59.98 s").is_none() {
        h.get_by_label("Recording info").click();
        h.run_steps(3);
    }
    h.get_by_label("59.98 s");
}

/// The layout report of the next frame.
fn report(h: &mut Harness<'static, ImulabApp>) -> LayoutReport {
    let bridge = h.state().bridge();
    bridge.request_layout_report();
    h.run_steps(1);
    bridge.layout_report().expect("a report was asked for")
}

/// The app at `size` with the demo loaded, showing Learn's Earth's-field lesson.
fn field_lesson(size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let mut h = loaded(600, size);
    h.state().bridge().send(Command::SetMode {
        name: "Learn".into(),
    });
    h.run_steps(2);
    h.get_by_label(imulab_app::learn::LearnTab::Field.label())
        .click();
    h.run_steps(3);
    h
}

/// What the layout report of the next frame finds wrong.
fn problems(h: &mut Harness<'static, ImulabApp>) -> Vec<String> {
    report(h)
        .problems
        .iter()
        .map(|p| format!("{} at {:?}", p.what, p.rect))
        .collect()
}

#[test]
fn the_clouds_centre_is_said_to_be_the_box_centre_not_the_fitted_one() {
    // Beside the fit's hard iron (Calibrate) a bare "centre" reads as the fitted centre.
    let mut h = loaded(600, egui::vec2(1280.0, 800.0));
    for mode in ["Orientation", "Calibrate"] {
        h.state()
            .bridge()
            .send(Command::SetMode { name: mode.into() });
        h.run_steps(4);
        let labels: Vec<String> = report(&mut h).labels.into_iter().map(|l| l.what).collect();
        let headers: Vec<&String> = labels.iter().filter(|t| t.contains(" points")).collect();
        assert!(
            !headers.is_empty(),
            "{mode}: no cloud header in {labels:#?}"
        );
        for t in headers {
            assert!(t.contains("box centre ("), "{mode}: {t:?}");
        }
    }
}

#[test]
fn the_field_lessons_pictures_keep_their_texts_apart_and_inside_the_window() {
    // On a phone the two captions ran into each other and off the screen, the title into the
    // "true N" label; at every size the down part's label covered B's.
    for size in [
        egui::vec2(390.0, 844.0),
        egui::vec2(820.0, 1180.0),
        egui::vec2(1280.0, 800.0),
    ] {
        let mut h = field_lesson(size);
        let problems = problems(&mut h);
        assert!(problems.is_empty(), "{size:?}: {problems:#?}");
    }
}

/// Type `text` into the field labelled `label`, replacing what was there.
fn type_into(h: &mut Harness<'static, ImulabApp>, label: &str, text: &str) {
    common::replace_text(h, label, text);
}

#[test]
fn following_the_recording_in_learn_shows_the_readouts_true_heading() {
    use imulab_app::learn::quat_text;
    use imulab_core::rotation::convert::Representations;
    // Tall enough that the side column shows the local field without scrolling.
    let mut h = loaded(600, egui::vec2(1400.0, 2400.0));
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.run_steps(2);
    h.get_by_label(imulab_app::field::SECTION_HEADING).click();
    h.run_steps(2);
    h.get_by_label(imulab_app::field::NORTH_LABEL).click();
    h.run_steps(2);
    h.get_by_label("true north (typed declination)").click();
    h.run_steps(2);
    type_into(&mut h, imulab_app::field::DECLINATION_LABEL, "20");
    h.run_steps(2);
    assert!(h.query_by_label("Yaw (true)").is_some());
    let shown = h.state().shown_earth_from_body();
    let magnetic = h.state().current_earth_from_body();
    assert!(
        shown.angle_to(&magnetic) > 0.3,
        "the declination turns the view"
    );

    h.get_by_label("Learn").click();
    h.run_steps(2);
    h.get_by_label(imulab_app::learn::euler::FOLLOW_LABEL)
        .click();
    h.run_steps(3);
    let text = |q| quat_text(Representations::from_quat(q).quaternion_wxyz);
    assert!(
        h.query_all_by_label(&text(&shown)).count() >= 1,
        "Learn shows the readouts' (true-north) orientation {}",
        text(&shown)
    );
    assert!(
        h.query_by_label(&text(&magnetic)).is_none(),
        "not the magnetic one"
    );
}

#[test]
fn on_a_tablet_every_tap_target_is_a_fingers_height_and_the_layout_stays_sound() {
    use imulab_app::screen::MIN_TOUCH_TARGET;
    for size in [egui::vec2(768.0, 1024.0), egui::vec2(820.0, 1180.0)] {
        let mut h = loaded(600, size);
        for label in ["Calibrate", "Open…", "View", "Start", "Loop"] {
            let r = h.get_by_label(label).rect();
            assert!(
                r.height() >= MIN_TOUCH_TARGET - 0.5,
                "{size:?}: {label} is {r:?}"
            );
        }
        for mode in ["Orientation", "Calibrate", "Learn"] {
            h.state()
                .bridge()
                .send(Command::SetMode { name: mode.into() });
            h.run_steps(4);
            assert_eq!(report(&mut h).screen, "tablet");
            let problems = problems(&mut h);
            assert!(problems.is_empty(), "{mode} at {size:?}: {problems:#?}");
        }
    }
}

/// The three reference sizes: a phone, a tablet and a laptop.
const SIZES: [egui::Vec2; 3] = [
    egui::vec2(390.0, 844.0),
    egui::vec2(820.0, 1180.0),
    egui::vec2(1280.0, 800.0),
];

/// Every shape the last frame painted (those in a list one by one), with what clips it.
fn each_shape(h: &Harness<'static, ImulabApp>, mut visit: impl FnMut(&egui::Shape, egui::Rect)) {
    fn walk(
        shape: &egui::Shape,
        clip: egui::Rect,
        visit: &mut dyn FnMut(&egui::Shape, egui::Rect),
    ) {
        if let egui::Shape::Vec(shapes) = shape {
            for s in shapes {
                walk(s, clip, visit);
            }
        } else {
            visit(shape, clip);
        }
    }
    for clipped in &h.output().shapes {
        walk(&clipped.shape, clipped.clip_rect, &mut visit);
    }
}

/// Every text the last frame painted (widgets' and views'), with where it is.
fn painted_texts(h: &Harness<'static, ImulabApp>) -> Vec<(String, egui::Rect)> {
    let mut out = Vec::new();
    each_shape(h, |shape, _| {
        if let egui::Shape::Text(t) = shape {
            out.push((t.galley.text().to_owned(), t.visual_bounding_rect()));
        }
    });
    out
}

/// The cloud points (small circles) the last frame painted where something of them shows
/// (not those of a scrolled-away panel), with what clips each.
fn small_circles(h: &Harness<'static, ImulabApp>) -> Vec<(egui::Pos2, f32, egui::Rect)> {
    let mut out = Vec::new();
    each_shape(h, |shape, clip| {
        if let egui::Shape::Circle(c) = shape
            && c.radius <= 5.0
            && clip.is_positive()
        {
            out.push((c.center, c.radius, clip));
        }
    });
    out
}

/// The demo at `size`, paused.
fn demo(size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let mut h = common::harness(ImulabApp::new_for_tests(), size);
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.run_steps(2);
    h
}

/// The demo at `size`, paused, in the mode `mode`.
fn demo_in(size: egui::Vec2, mode: &str) -> Harness<'static, ImulabApp> {
    let mut h = demo(size);
    h.state()
        .bridge()
        .send(Command::SetMode { name: mode.into() });
    h.run_steps(10);
    h
}

#[test]
fn the_playback_speed_reads_1_00_at_every_size() {
    // egui's slider picks its decimals from its width: "1.0×" on a phone, "1.00×" elsewhere.
    for size in SIZES {
        let h = demo(size);
        let texts: Vec<String> = painted_texts(&h).into_iter().map(|(t, _)| t).collect();
        assert!(
            texts.iter().any(|t| t == "1.00×"),
            "{size:?}: no 1.00× in {texts:?}"
        );
        assert!(!texts.iter().any(|t| t == "1.0×"), "{size:?}");
    }
}

/// The numbers of degrees written with more than one decimal in `text` (`"66.55°"`), but for
/// a latitude or longitude (`"52.5200° N"`).
fn angles_with_two_decimals(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (end, _) in text.match_indices('°') {
        let after = &text[end + '°'.len_utf8()..];
        if ["N", "S", "E,", "W,", "E ", "W "]
            .iter()
            .any(|side| after.starts_with(&format!(" {side}")))
        {
            continue;
        }
        let number: String = text[..end]
            .chars()
            .rev()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        if number.split_once('.').is_some_and(|(_, d)| d.len() > 1) {
            found.push(format!("{number}°"));
        }
    }
    found
}

#[test]
fn the_fields_angles_read_the_same_in_the_field_section_calibrate_and_learn() {
    use imulab_app::field::{DATE_LABEL, LATITUDE_LABEL, LONGITUDE_LABEL, SECTION_HEADING};
    use imulab_core::geomag::{self, Location};
    // Berlin on a fixed date: the model's inclination (about 68°) and declination (about 5°).
    let location = Location::from_degrees(52.52, 13.405, 0.0).expect("a place");
    let date = geomag::parse_date("2026-06-01").expect("a date");
    let f = geomag::wmm2025(&location, date).expect("in range");
    // One decimal, the rule for the field's angles (`imulab_app::format::field_angle_text`).
    let expected_inclination = format!("{:.1}°", f.inclination_rad().to_degrees());
    // Tall enough that the side columns show everything without scrolling.
    let mut h = demo(egui::vec2(1400.0, 2400.0));
    h.get_by_label(SECTION_HEADING).click();
    h.run_steps(2);
    type_into(&mut h, LATITUDE_LABEL, "52.52");
    type_into(&mut h, LONGITUDE_LABEL, "13.405");
    type_into(&mut h, DATE_LABEL, "2026-06-01");
    h.run_steps(2);
    let mut seen = Vec::new();
    for (mode, tab) in [
        ("Orientation", None),
        ("Calibrate", None),
        ("Learn", Some(imulab_app::learn::LearnTab::Field.label())),
    ] {
        h.state()
            .bridge()
            .send(Command::SetMode { name: mode.into() });
        h.run_steps(10);
        if let Some(tab) = tab {
            h.get_by_label(tab).click();
            h.run_steps(3);
        }
        let texts: Vec<String> = painted_texts(&h).into_iter().map(|(t, _)| t).collect();
        let field_texts: Vec<&String> = texts
            .iter()
            .filter(|t| {
                let t = t.to_lowercase();
                t.contains("inclination") || t.contains("declination") || t.contains(" ± ")
            })
            .collect();
        for t in &field_texts {
            let two = angles_with_two_decimals(t);
            assert!(two.is_empty(), "{mode}: {t:?} has {two:?}");
        }
        let shows_expected = texts.iter().any(|t| t.contains(&expected_inclination));
        assert!(
            shows_expected,
            "{mode}: the expected inclination {expected_inclination} in {field_texts:#?}"
        );
        seen.push(mode);
    }
    assert_eq!(seen.len(), 3);
}

#[test]
fn the_small_clouds_points_never_cover_its_header_or_legend() {
    for size in SIZES {
        let mut h = demo(size);
        if size.x < imulab_app::screen::PHONE_MAX_WIDTH {
            h.get_by_label("Cloud").click();
            h.run_steps(3);
        }
        let texts = painted_texts(&h);
        let fixed: Vec<&(String, egui::Rect)> = texts
            .iter()
            .filter(|(t, _)| t == "first" || t == "last" || t.contains(" points · box centre"))
            .collect();
        assert!(
            fixed.iter().any(|(t, _)| t == "last"),
            "{size:?}: the legend is shown"
        );
        let points: Vec<egui::Rect> = small_circles(&h)
            .into_iter()
            .map(|(c, r, clip)| {
                egui::Rect::from_center_size(c, egui::Vec2::splat(2.0 * r)).intersect(clip)
            })
            .filter(egui::Rect::is_positive)
            .collect();
        assert!(
            points.len() > 100,
            "{size:?}: the cloud is drawn ({})",
            points.len()
        );
        for (t, r) in &fixed {
            let under: Vec<&egui::Rect> = points.iter().filter(|p| p.intersects(*r)).collect();
            assert!(under.is_empty(), "{size:?}: {t:?} at {r:?} under {under:?}");
        }
        let problems = problems(&mut h);
        assert!(problems.is_empty(), "{size:?}: {problems:#?}");
    }
}

/// The panel `name` of the layout report's.
fn panel(h: &mut Harness<'static, ImulabApp>, name: &str) -> egui::Rect {
    let p = report(h)
        .panels
        .into_iter()
        .find(|p| p.what == name)
        .unwrap_or_else(|| panic!("no panel {name}"));
    egui::Rect::from_min_max(
        egui::pos2(p.rect[0], p.rect[1]),
        egui::pos2(p.rect[2], p.rect[3]),
    )
}

#[test]
fn on_a_phone_the_gyro_and_accel_page_opens_at_its_top_however_it_was_left() {
    use imulab_app::guided::{GUIDED_PAGE_LABEL, MAG_PAGE_LABEL};
    let mut h = demo(egui::vec2(390.0, 844.0));
    h.get_by_label("Calibrate").click();
    h.run_steps(3);
    h.get_by_label(GUIDED_PAGE_LABEL).click();
    h.run_steps(4);
    // The page's first text where it opens the first time.
    let page = |h: &mut Harness<'static, ImulabApp>| {
        let top = panel(h, "calibrate_pages").bottom();
        let bottom = panel(h, "playback_bar").top();
        (top, bottom)
    };
    let (top, bottom) = page(&mut h);
    let (first, first_top) = painted_texts(&h)
        .into_iter()
        .filter(|(_, r)| r.top() > top && r.bottom() < bottom)
        .min_by(|a, b| a.1.top().total_cmp(&b.1.top()))
        .expect("the page shows text");
    let top_of = |h: &Harness<'static, ImulabApp>| {
        painted_texts(h)
            .into_iter()
            .find(|(t, _)| *t == first)
            .map_or(f32::INFINITY, |(_, r)| r.top())
    };
    // Scrolled down, then away to the magnetometer page and the Orientation mode, and back.
    h.event(egui::Event::PointerMoved(egui::pos2(
        195.0,
        f32::midpoint(top, bottom),
    )));
    for _ in 0..10 {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(0.0, -200.0),
            modifiers: egui::Modifiers::NONE,
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Wheel,
        });
        h.run_steps(1);
    }
    h.run_steps(4);
    let scrolled = top_of(&h);
    assert!(
        scrolled > first_top.top() + 20.0 || scrolled < first_top.top() - 20.0,
        "the test scrolled the page ({first:?} at {first_top:?}, then {scrolled})"
    );
    h.get_by_label(MAG_PAGE_LABEL).click();
    h.run_steps(3);
    h.get_by_label("Orientation").click();
    h.run_steps(3);
    h.get_by_label("Calibrate").click();
    h.run_steps(3);
    h.get_by_label(GUIDED_PAGE_LABEL).click();
    h.run_steps(4);
    let again = top_of(&h);
    assert!(
        (again - first_top.top()).abs() < 1.0,
        "{first:?} opened at {again}, first at {first_top:?}"
    );
}

#[test]
fn the_error_plots_rms_is_the_tables_figure() {
    // The table said "0.19°" and the plot's header "imulab RMS 0.2°".
    let mut h = demo(egui::vec2(1400.0, 2400.0));
    h.run_steps(4);
    let status = h.state().status();
    let reference = status.reference.expect("the demo's truth is loaded");
    let total = reference
        .rmse
        .first()
        .expect("the primary is scored")
        .total_deg;
    let figure = imulab_app::panels::reference::format_deg(total.to_radians());
    let texts: Vec<String> = painted_texts(&h).into_iter().map(|(t, _)| t).collect();
    assert!(texts.contains(&figure), "the table's {figure} in {texts:?}");
    let header = texts
        .iter()
        .find(|t| t.contains(" RMS "))
        .expect("the error plot's header");
    assert!(
        header.ends_with(&format!(" RMS {figure}")),
        "{header:?} vs {figure}"
    );
}

#[test]
fn the_learn_pages_angles_read_as_the_angles_read_back() {
    // The middle angle was "+90.000°" beside the typed "90°", and the crossing's "b set"
    // "+89.9°" beside the angles read back at "+89.90°".
    let mut h = demo_in(egui::vec2(1400.0, 2400.0), "Learn");
    // The view's α label as the Axis-angle grid beside it ("α = 35.8°" beside "+35.80°").
    let texts: Vec<String> = painted_texts(&h).into_iter().map(|(t, _)| t).collect();
    let alpha = texts
        .iter()
        .find_map(|t| t.strip_prefix("α = "))
        .expect("the view's α label");
    assert!(
        texts.iter().any(|t| t == alpha),
        "{alpha:?} in the grid: {texts:#?}"
    );
    h.get_by_label(imulab_app::learn::LearnTab::Gimbal.label())
        .click();
    h.run_steps(3);
    h.get_by_label("Go to the singularity").click();
    h.run_steps(3);
    let texts: Vec<String> = painted_texts(&h).into_iter().map(|(t, _)| t).collect();
    // The typed value is painted apart from its unit.
    for want in ["middle angle now: +90.00°", "90.00", "+89.90°", "+90.10°"] {
        assert!(texts.iter().any(|t| t == want), "{want:?} in {texts:#?}");
    }
}

#[test]
fn on_a_phone_the_widest_speed_leaves_the_speed_label_inside_the_window() {
    // Two decimals at every size make the value wider than a phone's "1.0×" was.
    let mut h = demo(egui::vec2(390.0, 844.0));
    h.state().bridge().send(Command::SetSpeed { speed: 10.0 });
    h.run_steps(3);
    let texts = painted_texts(&h);
    assert!(texts.iter().any(|(t, _)| t == "10.00×"), "{texts:?}");
    let (_, label) = texts
        .iter()
        .find(|(t, _)| t == imulab_app::panels::playback_bar::SPEED_LABEL)
        .expect("the speed label");
    assert!(label.right() <= 390.0 - 4.0, "{label:?}");
    let problems = problems(&mut h);
    assert!(problems.is_empty(), "{problems:#?}");
}

/// The reference spheres' labels painted into the cloud views this frame (those that give a
/// radius or a field strength).
fn sphere_labels(h: &mut Harness<'static, ImulabApp>) -> Vec<String> {
    report(h)
        .labels
        .into_iter()
        .map(|l| l.what)
        .filter(|t| {
            ["B = ", "|m_cal| = ", "r = ", "mean distance"]
                .iter()
                .any(|p| t.starts_with(p))
        })
        .collect()
}

#[test]
fn the_clouds_spheres_give_the_fits_field_strength_as_calibrate_does_or_say_they_are_none() {
    // The clouds labelled their sphere "r = 48.5 µT" (the points' mean distance from the box
    // centre) beside Calibrate's "B = 48.66 µT" (the fitted field strength).
    // Tall enough that the Orientation mode's small cloud has room for its labels.
    let mut h = demo_in(egui::vec2(1400.0, 2400.0), "Calibrate");
    let b = h
        .state()
        .calibrate_mode()
        .figures()
        .expect("the demo is fitted")
        .field_b;
    let fitted = format!("B = {} µT", imulab_app::calibrate::numbers::fmt_field(b));
    // The Calibrate panel says it, and both clouds (raw and corrected) say the same.
    h.get_by_label(&fitted);
    assert_eq!(sphere_labels(&mut h), [fitted.clone(), fitted.clone()]);

    // With raw readings in force the Orientation cloud's sphere is no fit, and says what it is.
    h.get_by_label(imulab_app::calibrate::USE_RAW_LABEL).click();
    h.run_steps(2);
    h.state().bridge().send(Command::SetMode {
        name: "Orientation".into(),
    });
    h.run_steps(4);
    let labels = sphere_labels(&mut h);
    assert_eq!(labels.len(), 1, "{labels:?}");
    assert!(
        labels[0].starts_with("mean distance from box centre "),
        "{labels:?}"
    );

    // With the fit in force it is the fit's sphere, and reads as Calibrate's.
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".into(),
    });
    h.run_steps(4);
    h.get_by_label(imulab_app::calibrate::APPLY_LABEL).click();
    h.run_steps(2);
    h.state().bridge().send(Command::SetMode {
        name: "Orientation".into(),
    });
    h.run_steps(4);
    assert_eq!(sphere_labels(&mut h), [fitted]);
}

#[test]
fn on_a_tablet_calibrates_two_narrow_clouds_show_their_whole_sphere() {
    // Side by side on a tablet the clouds are twice as high as wide: fitted to the height only,
    // the sphere ran off both sides.
    let h = demo_in(egui::vec2(820.0, 1180.0), "Calibrate");
    let points = small_circles(&h);
    let all = points.len();
    let cut = points
        .iter()
        .filter(|(c, _, clip)| !clip.contains(*c))
        .count();
    assert!(all > 1000, "both clouds are drawn ({all} points)");
    assert_eq!(cut, 0, "{cut} of {all} points off the views' sides");
}

#[test]
fn on_a_phone_the_plots_time_axis_has_several_readable_ticks() {
    // egui_plot labels its power-of-ten ticks 60 points apart at least: a phone's plot, under
    // 300 points wide, showed the ten seconds of its window with one labelled tick.
    let mut h = demo(egui::vec2(390.0, 844.0));
    h.get_by_label(imulab_app::app::PhoneTab::Plots.label())
        .click();
    h.run_steps(4);
    let texts = painted_texts(&h);
    let axis_label = texts
        .iter()
        .find(|(t, _)| t == imulab_app::panels::plots::TIME_AXIS_LABEL)
        .map(|(_, r)| *r)
        .expect("the time axis is labelled");
    // The ticks' numbers: in the line just above the axis's label.
    let mut ticks: Vec<(f64, egui::Rect)> = texts
        .iter()
        .filter(|(_, r)| r.bottom() <= axis_label.top() + 1.0 && r.top() > axis_label.top() - 30.0)
        .filter_map(|(t, r)| Some((t.parse::<f64>().ok()?, *r)))
        .collect();
    ticks.sort_by(|a, b| a.1.left().total_cmp(&b.1.left()));
    assert!(ticks.len() >= 3, "time ticks {ticks:?}");
    for pair in ticks.windows(2) {
        let ((t0, r0), (t1, r1)) = (pair[0], pair[1]);
        assert!(t1 > t0, "times in order: {ticks:?}");
        // Readable apart: more than a space between two.
        assert!(
            r1.left() - r0.right() >= 8.0,
            "{t0} at {r0:?} and {t1} at {r1:?}"
        );
        assert!(r0.left() >= 0.0 && r1.right() <= 390.0, "{ticks:?}");
    }
}

/// The lines of every text the last frame painted that contains `part`.
fn painted_rows(h: &Harness<'static, ImulabApp>, part: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    each_shape(h, |shape, _| {
        if let egui::Shape::Text(t) = shape
            && t.galley.text().contains(part)
        {
            out.push(t.galley.rows.iter().map(|r| r.text()).collect());
        }
    });
    out
}

#[test]
fn on_a_tablet_the_clouds_headers_keep_the_unit_on_its_numbers_line() {
    // Calibrate's two clouds on a tablet wrap their header, which put "µT" on a line of its own.
    for size in [egui::vec2(820.0, 1180.0), egui::vec2(768.0, 1024.0)] {
        let h = demo_in(size, "Calibrate");
        let headers = painted_rows(&h, "box centre (");
        assert!(
            headers.len() >= 2,
            "{size:?}: the two clouds' headers: {headers:?}"
        );
        for rows in &headers {
            for (k, row) in rows.iter().enumerate() {
                let row = row.trim();
                assert!(
                    !(row.starts_with("µT") || row.starts_with("counts")),
                    "{size:?}: line {k} of {rows:?} starts with the unit"
                );
            }
        }
    }
}

#[test]
fn the_field_lessons_side_view_fills_its_room_as_the_view_from_above_does() {
    // Drawn to the view from above's scale, fitted to its 67 µT ring, the side view of a
    // tablet's upright column filled a third of its room: one scale still, fitted to the
    // place's field, so that each picture fills its room.
    for size in [
        egui::vec2(820.0, 1180.0),
        egui::vec2(768.0, 1024.0),
        egui::vec2(1180.0, 820.0),
    ] {
        let h = field_lesson(size);
        let texts = painted_texts(&h);
        let find = |what: &str| -> Vec<egui::Rect> {
            texts
                .iter()
                .filter(|(t, _)| t.starts_with(what))
                .map(|(_, r)| *r)
                .collect()
        };
        let title = find("from the side, looking west")[0];
        let caption = find("inclination I = ")
            .into_iter()
            .find(|r| r.top() > title.top())
            .expect("the side view's caption");
        // The side view: below its title, above its caption, right of its title's start.
        let in_side_view = |r: &egui::Rect| {
            r.top() > title.bottom() && r.bottom() < caption.top() && r.left() >= title.left() - 8.0
        };
        let label = |what: &str| {
            texts
                .iter()
                .find(|(t, r)| t == what && in_side_view(r))
                .map_or_else(|| panic!("{size:?}: {what} in the side view"), |(_, r)| *r)
        };
        // The field's foot is on the horizon, where H's label is; B's tip is below it.
        let (h_label, b_label) = (label("H"), label("B"));
        let room = caption.top() - title.bottom();
        let drawn = b_label.center().y - h_label.center().y;
        // (Side by side, the view from above's width sets the scale: under half the side
        // view's height then, a tenth before.)
        assert!(
            drawn >= 0.45 * room,
            "{size:?}: the field drawn {drawn} points down in a room {room} high"
        );
    }
}
