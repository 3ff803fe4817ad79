//! Browser live sources: Web Serial, a WebSocket client and the device's own motion sensors.
//! Browser callbacks and async read loops push bytes into a bounded shared queue that
//! [`super::LiveSource::poll`] drains once a frame.

use super::{Availability, LiveSource, SourceRequest};

pub(super) fn availability() -> Availability {
    Availability {
        serial: false,
        web_serial: false,
        websocket: false,
        udp: false,
        device_sensors: false,
    }
}

pub(super) fn list_serial_ports() -> Vec<(String, String)> {
    Vec::new()
}

pub(super) fn open(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    Err(format!(
        "{} is not available in the browser yet",
        request.describe()
    ))
}
