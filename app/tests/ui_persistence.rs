//! Settings and the user's model persist through eframe storage.

mod common;

use common::MemoryStorage;
use eframe::App as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Bridge;

#[test]
fn settings_survive_a_restart() {
    let mut storage = MemoryStorage::default();
    let mut app = ImulabApp::from_parts(None, None, Bridge::default());
    app.bridge()
        .send(imulab_app::bridge::Command::SetSpeed { speed: 2.5 });
    let mut h =
        egui_kittest::Harness::new_ui_state(|ui, app: &mut ImulabApp| app.ui_contents(ui), app);
    h.run_steps(2);
    app = h.into_state();
    app.save(&mut storage);
    assert!(storage.0.contains_key(imulab_app::settings::SETTINGS_KEY));
    let restored = ImulabApp::from_parts(Some(&storage), None, Bridge::default());
    assert!((restored.playback().speed - 2.5).abs() < 1e-12);
    assert_eq!(restored.settings(), app.settings());
}

const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 2 3 4\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

#[test]
fn a_user_model_persists_and_a_bad_one_is_an_error() {
    let app = ImulabApp::from_parts(None, None, Bridge::default());
    let bridge = app.bridge();
    let mut h =
        egui_kittest::Harness::new_ui_state(|ui, app: &mut ImulabApp| app.ui_contents(ui), app);
    bridge.send(imulab_app::bridge::Command::LoadModel {
        name: "cube.obj".to_owned(),
        bytes: CUBE_OBJ.as_bytes().to_vec(),
    });
    h.run_steps(2);
    assert_eq!(h.state().model_name(), Some("cube.obj"));
    assert!(h.state().error().is_none());

    bridge.send(imulab_app::bridge::Command::LoadModel {
        name: "broken.obj".to_owned(),
        bytes: b"this is not a model".to_vec(),
    });
    h.run_steps(2);
    assert!(h.state().error().is_some_and(|e| e.contains("broken.obj")));
    assert_eq!(
        h.state().model_name(),
        Some("cube.obj"),
        "the good model stays"
    );

    let mut storage = MemoryStorage::default();
    let mut app = h.into_state();
    app.save(&mut storage);
    let restored = ImulabApp::from_parts(Some(&storage), None, Bridge::default());
    assert_eq!(restored.model_name(), Some("cube.obj"));
}
