//! Settings and the user's model persist through eframe storage.

use std::collections::HashMap;

use eframe::App as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Bridge;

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
