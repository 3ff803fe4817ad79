//! A native serial port as a [`LiveSource`] (the `serialport` crate, no libudev).
//!
//! One thread owns the port: it writes what [`LiveSource::write`] queued (Send Cal), then
//! reads with a short timeout ([`READ_TIMEOUT`]) into the bounded [`ByteQueue`] every native
//! source uses, which [`LiveSource::poll`] drains, at most `MAX_BYTES_PER_POLL` per poll.
//! Beyond its capacity (`net::QUEUE_MAX_BYTES`, a UI that stopped polling) the bytes that do not
//! fit are dropped, counted, and the source's name says so. A read error or end of file (unplug) ends the thread and makes
//! the state `Disconnected("device unplugged: <OS reason>")`; bytes that arrived before it
//! are still handed out. [`LiveSource::disconnect`] stops the thread and waits for it (at
//! most one read timeout), so the port is free to reopen at once.

// Writing into a String cannot fail.
use std::fmt::Write as _;
use std::io::{Read as _, Write as _};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::Duration;

use super::super::{LiveSource, SourceState};
use super::net::ByteQueue;

/// How long one read waits for bytes: the latency of a queued write and of a disconnect.
pub const READ_TIMEOUT: Duration = Duration::from_millis(10);

/// A serial port being read on its own thread (see the module docs).
pub struct SerialSource {
    port_name: String,
    baud: u32,
    queue: ByteQueue,
    writes: Sender<Vec<u8>>,
    thread: Option<JoinHandle<()>>,
}

impl SerialSource {
    /// Open `port` at `baud` bits per second (8N1, no flow control) and start reading.
    ///
    /// # Errors
    /// A reason a user can read: no such port, permission denied (with the Linux `dialout`
    /// hint), busy.
    pub fn open(port: &str, baud: u32) -> Result<Self, String> {
        let serial = serialport::new(port, baud)
            .timeout(READ_TIMEOUT)
            .open()
            .map_err(|e| open_error(port, &e))?;
        let queue = ByteQueue::new(SourceState::Streaming);
        let (writes, writes_rx) = mpsc::channel();
        let thread = {
            let queue = queue.clone();
            std::thread::Builder::new()
                .name(format!("serial {port}"))
                .spawn(move || run(serial, &queue, &writes_rx))
                .map_err(|e| format!("cannot start the reader thread for {port}: {e}"))?
        };
        Ok(Self {
            port_name: port.to_owned(),
            baud,
            queue,
            writes,
            thread: Some(thread),
        })
    }

    /// Bytes dropped because nobody polled them in time.
    pub fn dropped_bytes(&self) -> u64 {
        self.queue.dropped_bytes()
    }

    /// Stop the thread (the state becomes `Disconnected(reason)` unless it already is) and
    /// wait for it: at most one read timeout, so the port is free to reopen at once.
    fn stop_thread(&mut self, reason: &str) {
        self.queue.stop(reason);
        if let Some(thread) = self.thread.take() {
            // The thread only ends on its own; a panic in it has nothing left to report.
            let _ = thread.join();
        }
    }
}

fn open_error(port: &str, e: &serialport::Error) -> String {
    use serialport::ErrorKind;
    let hint = match e.kind() {
        ErrorKind::NoDevice => " (no such port, or it is in use)",
        ErrorKind::Io(std::io::ErrorKind::NotFound) => " (no such port)",
        ErrorKind::Io(std::io::ErrorKind::PermissionDenied) => {
            if cfg!(target_os = "linux") {
                " (permission denied: add yourself to the dialout group, then log in again)"
            } else {
                " (permission denied)"
            }
        }
        _ => "",
    };
    format!("cannot open {port}: {e}{hint}")
}

/// The reader/writer thread.
fn run(mut port: Box<dyn serialport::SerialPort>, queue: &ByteQueue, writes: &Receiver<Vec<u8>>) {
    let mut buf = vec![0_u8; 64 * 1024];
    let fail = |reason: String| queue.set_disconnected(format!("device unplugged: {reason}"));
    while !queue.stopped() {
        loop {
            match writes.try_recv() {
                Ok(bytes) => {
                    if let Err(e) = port.write_all(&bytes).and_then(|()| port.flush()) {
                        fail(format!("write failed: {e}"));
                        return;
                    }
                }
                Err(TryRecvError::Empty) => break,
                // The source is gone: stop.
                Err(TryRecvError::Disconnected) => return,
            }
        }
        match port.read(&mut buf) {
            Ok(0) => {
                fail("the port closed (end of file)".to_owned());
                return;
            }
            Ok(n) => queue.push(buf.get(..n).unwrap_or_default()),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::Interrupted
                ) => {}
            Err(e) => {
                fail(e.to_string());
                return;
            }
        }
    }
}

impl LiveSource for SerialSource {
    fn name(&self) -> String {
        let dropped = self.dropped_bytes();
        let mut name = format!("Serial {} ({} baud)", self.port_name, self.baud);
        if dropped > 0 {
            let _ = write!(name, " · {dropped} bytes dropped (not polled in time)");
        }
        name
    }

    crate::live::queued_poll_and_state!();

    fn disconnect(&mut self, reason: &str) {
        self.stop_thread(reason);
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        if let SourceState::Disconnected(reason) = self.state() {
            return Err(format!("the port is closed ({reason})"));
        }
        self.writes
            .send(bytes.to_vec())
            .map_err(|_| format!("{} is closed", self.port_name))
    }
}

impl Drop for SerialSource {
    fn drop(&mut self) {
        self.stop_thread("closed");
    }
}

/// The serial ports to offer: `(path, description)`, sorted by path. The description names
/// the USB device where known: `USB 16c0:0483 USB Serial (Teensyduino)`.
pub fn list_ports() -> Vec<(String, String)> {
    // Without libudev, serialport scans /sys/class/tty and panics if it does not exist (a
    // container); there are no ports to offer then.
    if cfg!(target_os = "linux") && !std::path::Path::new("/sys/class/tty").is_dir() {
        return Vec::new();
    }
    let Ok(ports) = serialport::available_ports() else {
        return Vec::new();
    };
    let mut out: Vec<(String, String)> = ports
        .into_iter()
        .map(|p| {
            let description = match p.port_type {
                serialport::SerialPortType::UsbPort(usb) => {
                    let mut d = format!("USB {:04x}:{:04x}", usb.vid, usb.pid);
                    if let Some(product) = usb.product.filter(|s| !s.is_empty()) {
                        d.push(' ');
                        d.push_str(&product);
                    }
                    if let Some(maker) = usb.manufacturer.filter(|s| !s.is_empty()) {
                        let _ = write!(d, " ({maker})");
                    }
                    if let Some(serial) = usb.serial_number.filter(|s| !s.is_empty()) {
                        let _ = write!(d, " serial {serial}");
                    }
                    d
                }
                serialport::SerialPortType::PciPort => "PCI serial port".to_owned(),
                serialport::SerialPortType::BluetoothPort => "Bluetooth serial port".to_owned(),
                serialport::SerialPortType::Unknown => "serial port".to_owned(),
            };
            (p.port_name, description)
        })
        .collect();
    out.sort();
    out.dedup_by(|a, b| a.0 == b.0);
    out
}
