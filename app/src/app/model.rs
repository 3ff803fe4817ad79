//! The user's device model: an OBJ file picked or handed in, drawn instead of the built-in
//! circuit board.

use crate::loader::{Background, Outcome};
use crate::render::mesh::Mesh;
use crate::settings::StoredModel;

use super::ImulabApp;

impl ImulabApp {
    pub(super) fn poll_model_pick(&mut self) {
        let Some(outcome) = self.model_pick.as_ref().and_then(Background::poll) else {
            return;
        };
        self.model_pick = None;
        match outcome {
            Outcome::Bytes { name, bytes } => self.apply_model(name, &bytes),
            Outcome::Failed { message, .. } => {
                self.show_error(format!("Could not load the model: {message}"));
            }
            Outcome::Recording { .. }
            | Outcome::Reference { .. }
            | Outcome::Cancelled
            | Outcome::Saved { .. } => {}
        }
    }

    pub(super) fn apply_model(&mut self, name: String, bytes: &[u8]) {
        match parse_model(bytes) {
            Ok(mesh) => {
                self.device_view.set_model(mesh);
                self.model = Some(
                    StoredModel::from_bytes(&name, bytes).unwrap_or(StoredModel {
                        name,
                        obj_text: String::new(),
                    }),
                );
            }
            Err(e) => self.show_error(format!("Could not load the model {name}: {e}")),
        }
    }
}

/// Parse a user's OBJ model.
fn parse_model(bytes: &[u8]) -> Result<Mesh, String> {
    Mesh::from_obj_bytes(bytes).map_err(|e| e.to_string())
}
