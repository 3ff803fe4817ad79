//! The browser's WebSocket client as a live source: text and binary messages (binaryType
//! `arraybuffer`) are the byte stream, in arrival order; [`LiveSource::write`] sends one
//! binary message.

use js_sys::{ArrayBuffer, Uint8Array};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::closure::Closure;
use web_sys::{BinaryType, CloseEvent, Event, MessageEvent, WebSocket};

use super::{SharedQueue, js_error_text};
use crate::live::{LiveSource, SourceState};

/// A WebSocket client source.
pub struct WebSocketSource {
    url: String,
    socket: WebSocket,
    queue: SharedQueue,
    // Kept alive while the socket may call them; cleared from the socket before being dropped.
    _on_open: Closure<dyn FnMut(Event)>,
    _on_message: Closure<dyn FnMut(MessageEvent)>,
    _on_close: Closure<dyn FnMut(CloseEvent)>,
}

impl WebSocketSource {
    /// Start connecting to `url` (`ws://` or `wss://`); never blocks.
    ///
    /// # Errors
    /// A URL the browser rejects (not ws/wss, malformed).
    pub fn open(url: &str) -> Result<Self, String> {
        let url = url.trim().to_owned();
        if !(url.starts_with("ws://") || url.starts_with("wss://")) {
            return Err(format!(
                "a WebSocket URL starts with ws:// or wss://, e.g. ws://192.168.1.20:8080 \
                 (got {url:?})"
            ));
        }
        let socket = WebSocket::new(&url).map_err(|e| js_error_text(&e))?;
        socket.set_binary_type(BinaryType::Arraybuffer);
        let queue = SharedQueue::new(SourceState::Connecting);

        let q = queue.clone();
        let on_open = Closure::<dyn FnMut(Event)>::new(move |_e: Event| q.set_streaming());
        let q = queue.clone();
        let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |e: MessageEvent| {
            let data = e.data();
            if let Some(buffer) = data.dyn_ref::<ArrayBuffer>() {
                q.push(&Uint8Array::new(buffer).to_vec());
            } else if let Some(text) = data.as_string() {
                q.push(text.as_bytes());
            }
        });
        // No error handler: the browser says nothing about the cause (on purpose), and a
        // close event always follows an error.
        let q = queue.clone();
        let target = url.clone();
        let on_close = Closure::<dyn FnMut(CloseEvent)>::new(move |e: CloseEvent| {
            let was_streaming = matches!(q.state(), SourceState::Streaming);
            let reason = e.reason();
            let reason = if !was_streaming {
                format!("cannot connect to {target} (is the server running and reachable?)")
            } else if !reason.is_empty() {
                format!("the server closed the connection: {reason}")
            } else if e.was_clean() {
                "the server closed the connection".to_owned()
            } else {
                format!("the connection was lost (code {})", e.code())
            };
            q.set_disconnected(&reason);
        });
        socket.set_onopen(Some(on_open.as_ref().unchecked_ref()));
        socket.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        socket.set_onclose(Some(on_close.as_ref().unchecked_ref()));
        Ok(Self {
            url,
            socket,
            queue,
            _on_open: on_open,
            _on_message: on_message,
            _on_close: on_close,
        })
    }

    fn shut(&mut self, reason: &str) {
        self.socket.set_onopen(None);
        self.socket.set_onmessage(None);
        self.socket.set_onclose(None);
        let _ = self.socket.close();
        self.queue.close(reason);
    }
}

impl LiveSource for WebSocketSource {
    fn name(&self) -> String {
        format!("WebSocket {}", self.url)
    }

    crate::live::queued_poll_and_state!();

    fn disconnect(&mut self, reason: &str) {
        if !self.queue.is_disconnected() {
            self.shut(reason);
        }
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        if self.socket.ready_state() != WebSocket::OPEN {
            return Err(match self.queue.state() {
                SourceState::Disconnected(reason) => format!("not connected ({reason})"),
                _ => "not connected yet".to_owned(),
            });
        }
        self.socket
            .send_with_u8_array(bytes)
            .map_err(|e| format!("cannot send: {}", js_error_text(&e)))
    }
}

impl Drop for WebSocketSource {
    fn drop(&mut self) {
        self.shut("closed");
    }
}
