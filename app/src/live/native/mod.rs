//! Native live sources: serial ports (the `serialport` crate), WebSocket and UDP. Each reads
//! on its own thread into a bounded queue that [`super::LiveSource::poll`] drains, so a slow
//! frame never loses bytes and a blocked read never freezes the UI.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

mod net;
mod serial;

use super::{Availability, LiveSource, SourceRequest};

pub(super) fn availability() -> Availability {
    Availability {
        serial: true,
        web_serial: false,
        websocket: true,
        udp: true,
        device_sensors: false,
    }
}

pub(super) fn list_serial_ports() -> Vec<(String, String)> {
    serial::list_ports()
}

pub(super) fn open(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    match request {
        SourceRequest::Serial { port, baud } => {
            Ok(Box::new(serial::SerialSource::open(port, *baud)?))
        }
        SourceRequest::WebSocket { url } => Ok(Box::new(net::WebSocketSource::open(url)?)),
        SourceRequest::Udp { port } => Ok(Box::new(net::UdpSource::open(*port)?)),
        other => Err(format!(
            "{} is not available in the desktop app yet",
            other.describe()
        )),
    }
}

/// Reopen `request` for a reconnect (natively the same as opening it).
pub(super) fn reopen(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    open(request)
}
