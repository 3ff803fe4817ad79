//! Network sources of the desktop app: a WebSocket client (the `tungstenite` crate, `ws://`
//! only) and a UDP listener. Each runs on its own thread that pushes what arrives into a
//! bounded [`ByteQueue`]; [`LiveSource::poll`] drains it without blocking.
//!
//! The byte stream is the concatenation of the messages (WebSocket text and binary messages
//! alike) or datagrams, in arrival order; lines may span messages. [`LiveSource::write`] on a
//! WebSocket sends one binary message (Send Cal).

use std::collections::VecDeque;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest as _;
use tungstenite::handshake::HandshakeError;
use tungstenite::protocol::WebSocket;
use tungstenite::{Message, client};

use super::super::{LiveSource, MAX_BYTES_PER_POLL, SourceState};

/// Most bytes waiting in a source's queue, 4 MiB (about 15 s of a 1 kHz `Raw:` stream); what
/// arrives beyond it is dropped and counted.
pub const QUEUE_MAX_BYTES: usize = 4 * 1024 * 1024;

/// Time allowed for the TCP connect and for the WebSocket handshake, each.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);

/// How long the socket threads block in one read before looking at their stop flag and (for
/// the WebSocket) the outgoing messages.
const READ_SLICE: Duration = Duration::from_millis(20);

/// What a reader thread shares with its source.
#[derive(Debug)]
struct Shared {
    bytes: VecDeque<u8>,
    dropped_bytes: u64,
    state: SourceState,
}

/// The bounded queue between a reader thread and [`LiveSource::poll`], with the source's state
/// and the thread's stop flag: shared by every native source (serial ports, WebSocket, UDP).
#[derive(Clone, Debug)]
pub(super) struct ByteQueue {
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
}

impl ByteQueue {
    pub(super) fn new(state: SourceState) -> Self {
        Self {
            shared: Arc::new(Mutex::new(Shared {
                bytes: VecDeque::new(),
                dropped_bytes: 0,
                state,
            })),
            stop: Arc::new(AtomicBool::new(false)),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Shared> {
        // The reader only appends bytes and assigns the state: a panic elsewhere while holding
        // the lock cannot leave them half-written, so a poisoned lock is still usable.
        self.shared.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Reader side: append what arrived (dropping what does not fit).
    pub(super) fn push(&self, data: &[u8]) {
        let mut s = self.lock();
        let room = QUEUE_MAX_BYTES.saturating_sub(s.bytes.len());
        let (kept, dropped) = data.split_at(data.len().min(room));
        s.bytes.extend(kept);
        if !dropped.is_empty() {
            if s.dropped_bytes == 0 {
                log::warn!("live source queue full: dropping bytes until the app catches up");
            }
            s.dropped_bytes += dropped.len() as u64;
        }
    }

    /// Reader side: the source is streaming (unless it was stopped meanwhile).
    pub(super) fn set_streaming(&self) {
        let mut s = self.lock();
        if matches!(s.state, SourceState::Connecting) {
            s.state = SourceState::Streaming;
        }
    }

    /// Reader side: the connection ended for `reason` (the first reason wins).
    pub(super) fn set_disconnected(&self, reason: String) {
        let mut s = self.lock();
        if !matches!(s.state, SourceState::Disconnected(_)) {
            s.state = SourceState::Disconnected(reason);
        }
    }

    pub(super) fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Source side: at most [`MAX_BYTES_PER_POLL`] bytes, oldest first. Bytes that arrived
    /// before the remote end closed are still handed over.
    pub(super) fn drain(&self) -> Vec<u8> {
        let mut s = self.lock();
        let n = s.bytes.len().min(MAX_BYTES_PER_POLL);
        s.bytes.drain(..n).collect()
    }

    pub(super) fn state(&self) -> SourceState {
        self.lock().state.clone()
    }

    /// Source side: stop the thread, forget queued bytes.
    pub(super) fn stop(&self, reason: &str) {
        self.stop.store(true, Ordering::Relaxed);
        let mut s = self.lock();
        s.bytes.clear();
        if !matches!(s.state, SourceState::Disconnected(_)) {
            s.state = SourceState::Disconnected(reason.to_owned());
        }
    }

    /// Bytes dropped because the queue was full.
    pub(super) fn dropped_bytes(&self) -> u64 {
        self.lock().dropped_bytes
    }
}

fn spawn(name: &str, body: impl FnOnce() + Send + 'static) -> Result<(), String> {
    std::thread::Builder::new()
        .name(name.to_owned())
        .spawn(body)
        .map(|_| ())
        .map_err(|e| format!("cannot start a thread: {e}"))
}

// ---------------------------------------------------------------------------------------------
// WebSocket

/// A WebSocket client source (see the module docs).
pub struct WebSocketSource {
    url: String,
    queue: ByteQueue,
    outgoing: Sender<Vec<u8>>,
}

impl WebSocketSource {
    /// Check `url` and start connecting on a thread (never blocks).
    ///
    /// # Errors
    /// A malformed URL, a `wss://` URL (no TLS in the desktop app), a thread that cannot start.
    pub fn open(url: &str) -> Result<Self, String> {
        let url = url.trim().to_owned();
        let (host, port) = ws_host_port(&url)?;
        let request = url
            .as_str()
            .into_client_request()
            .map_err(|e| format!("not a WebSocket URL ({e}): {url}"))?;
        let queue = ByteQueue::new(SourceState::Connecting);
        let (outgoing, rx) = channel();
        let thread_queue = queue.clone();
        let thread_url = url.clone();
        spawn("imulab websocket", move || {
            ws_thread(&thread_url, &host, port, request, &thread_queue, &rx);
        })?;
        Ok(Self {
            url,
            queue,
            outgoing,
        })
    }
}

/// Host and port of a `ws://` URL (port 80 when absent).
fn ws_host_port(url: &str) -> Result<(String, u16), String> {
    if url.starts_with("wss://") {
        return Err(
            "wss:// (TLS) is not supported in the desktop app: use ws://, or the web app".into(),
        );
    }
    let Some(rest) = url.strip_prefix("ws://") else {
        return Err(format!(
            "a WebSocket URL starts with ws://, e.g. ws://192.168.1.20:8080 (got {url:?})"
        ));
    };
    let authority = rest.split(['/', '?', '#']).next().unwrap_or_default();
    let authority = authority.rsplit('@').next().unwrap_or_default();
    if authority.is_empty() {
        return Err(format!("no host in {url:?}"));
    }
    // `[v6]:port`, `host:port` or `host`.
    let (host, port) = if let Some(v6) = authority.strip_prefix('[') {
        let (host, after) = v6
            .split_once(']')
            .ok_or_else(|| format!("unclosed [ in {url:?}"))?;
        (host, after.strip_prefix(':'))
    } else {
        match authority.rsplit_once(':') {
            Some((host, port)) => (host, Some(port)),
            None => (authority, None),
        }
    };
    let port = match port {
        None | Some("") => 80,
        Some(p) => p
            .parse::<u16>()
            .map_err(|_| format!("bad port {p:?} in {url:?}"))?,
    };
    Ok((host.to_owned(), port))
}

/// Resolve and connect with a timeout, trying each address.
fn tcp_connect(host: &str, port: u16) -> Result<TcpStream, String> {
    let addrs: Vec<SocketAddr> = (host, port)
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve {host}: {e}"))?
        .collect();
    let mut last = format!("{host} has no address");
    for addr in &addrs {
        match TcpStream::connect_timeout(addr, CONNECT_TIMEOUT) {
            Ok(stream) => return Ok(stream),
            Err(e) => last = format!("cannot connect to {addr}: {}", io_reason(&e)),
        }
    }
    Err(last)
}

fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        ErrorKind::ConnectionRefused => "connection refused (is the server running?)".to_owned(),
        ErrorKind::TimedOut | ErrorKind::WouldBlock => "timed out".to_owned(),
        ErrorKind::ConnectionReset | ErrorKind::ConnectionAborted | ErrorKind::BrokenPipe => {
            "the connection was lost".to_owned()
        }
        _ => e.to_string(),
    }
}

fn ws_reason(e: &tungstenite::Error) -> String {
    match e {
        tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed => {
            "the server closed the connection".to_owned()
        }
        tungstenite::Error::Io(io) => io_reason(io),
        tungstenite::Error::Http(response) => format!(
            "the server refused the WebSocket (HTTP {})",
            response.status()
        ),
        other => other.to_string(),
    }
}

fn is_timeout(e: &tungstenite::Error) -> bool {
    matches!(e, tungstenite::Error::Io(io)
        if matches!(io.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted))
}

/// Connect and run the handshake, giving up after [`CONNECT_TIMEOUT`] or when stopped.
fn ws_connect(
    host: &str,
    port: u16,
    request: tungstenite::handshake::client::Request,
    queue: &ByteQueue,
) -> Result<WebSocket<TcpStream>, String> {
    let stream = tcp_connect(host, port)?;
    // Nagle would hold small Send Cal messages back.
    let _ = stream.set_nodelay(true);
    stream
        .set_read_timeout(Some(READ_SLICE))
        .map_err(|e| format!("socket: {e}"))?;
    let deadline = Instant::now() + CONNECT_TIMEOUT;
    let mut attempt = client(request, stream);
    loop {
        match attempt {
            Ok((ws, _response)) => return Ok(ws),
            Err(HandshakeError::Failure(e)) => return Err(format!("handshake: {}", ws_reason(&e))),
            Err(HandshakeError::Interrupted(mid)) => {
                if queue.stopped() {
                    return Err("stopped".to_owned());
                }
                if Instant::now() > deadline {
                    return Err("the server did not answer the WebSocket handshake".to_owned());
                }
                attempt = mid.handshake();
            }
        }
    }
}

fn ws_thread(
    url: &str,
    host: &str,
    port: u16,
    request: tungstenite::handshake::client::Request,
    queue: &ByteQueue,
    outgoing: &Receiver<Vec<u8>>,
) {
    let mut ws = match ws_connect(host, port, request, queue) {
        Ok(ws) => ws,
        Err(reason) => {
            queue.set_disconnected(format!("{url}: {reason}"));
            return;
        }
    };
    queue.set_streaming();
    let reason = loop {
        if queue.stopped() {
            let _ = ws.close(None);
            let _ = ws.flush();
            return;
        }
        // Outgoing first (Send Cal), then up to one read slice of incoming.
        match outgoing.try_recv() {
            Ok(bytes) => {
                if let Err(e) = ws.send(Message::binary(bytes)) {
                    break ws_reason(&e);
                }
                continue;
            }
            Err(TryRecvError::Empty | TryRecvError::Disconnected) => {}
        }
        match ws.read() {
            Ok(Message::Text(text)) => queue.push(text.as_bytes()),
            Ok(Message::Binary(bytes)) => queue.push(&bytes),
            Ok(Message::Close(frame)) => {
                // tungstenite queued the close reply: send it before dropping the socket.
                let _ = ws.flush();
                break match frame {
                    Some(f) if !f.reason.is_empty() => {
                        format!("the server closed the connection: {}", f.reason)
                    }
                    _ => "the server closed the connection".to_owned(),
                };
            }
            // Pings are answered by tungstenite on the next read or write.
            Ok(Message::Ping(_) | Message::Pong(_) | Message::Frame(_)) => {}
            Err(e) if is_timeout(&e) => {
                // A read timeout may leave a pong or close reply queued: push it out.
                if let Err(e) = ws.flush()
                    && !is_timeout(&e)
                {
                    break ws_reason(&e);
                }
            }
            Err(e) => break ws_reason(&e),
        }
    };
    queue.set_disconnected(reason);
}

impl LiveSource for WebSocketSource {
    fn name(&self) -> String {
        format!("WebSocket {}", self.url)
    }

    crate::live::queued_poll_and_state!();

    fn disconnect(&mut self, reason: &str) {
        self.queue.stop(reason);
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        match self.queue.state() {
            SourceState::Disconnected(reason) => Err(format!("not connected ({reason})")),
            SourceState::Connecting | SourceState::Streaming => self
                .outgoing
                .send(bytes.to_vec())
                .map_err(|_| "the connection has ended".to_owned()),
        }
    }
}

impl Drop for WebSocketSource {
    fn drop(&mut self) {
        self.queue.stop("closed");
    }
}

// ---------------------------------------------------------------------------------------------
// UDP

/// A UDP listener source: every datagram to the port, from anyone, is part of the stream.
pub struct UdpSource {
    port: u16,
    queue: ByteQueue,
}

impl UdpSource {
    /// Bind `0.0.0.0:port` (port 0: any free port, see [`Self::local_port`]) and listen on a
    /// thread.
    ///
    /// # Errors
    /// The port is in use or not allowed; a thread that cannot start.
    pub fn open(port: u16) -> Result<Self, String> {
        let socket = UdpSocket::bind(("0.0.0.0", port)).map_err(|e| match e.kind() {
            ErrorKind::AddrInUse => format!("UDP port {port} is already in use"),
            ErrorKind::PermissionDenied => {
                format!("not allowed to listen on UDP port {port} (ports below 1024 need root)")
            }
            _ => format!("cannot listen on UDP port {port}: {e}"),
        })?;
        let port = socket.local_addr().map_or(port, |a| a.port());
        socket
            .set_read_timeout(Some(READ_SLICE))
            .map_err(|e| format!("socket: {e}"))?;
        let queue = ByteQueue::new(SourceState::Streaming);
        let thread_queue = queue.clone();
        spawn("imulab udp", move || udp_thread(&socket, &thread_queue))?;
        Ok(Self { port, queue })
    }

    /// The port listened on.
    #[cfg(test)]
    pub fn local_port(&self) -> u16 {
        self.port
    }
}

fn udp_thread(socket: &UdpSocket, queue: &ByteQueue) {
    let mut buf = vec![0u8; 65_536];
    while !queue.stopped() {
        match socket.recv_from(&mut buf) {
            Ok((n, _from)) => queue.push(buf.get(..n).unwrap_or_default()),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock
                        | ErrorKind::TimedOut
                        | ErrorKind::Interrupted
                        // An ICMP "port unreachable" for an earlier send (Windows): not fatal.
                        | ErrorKind::ConnectionReset
                ) => {}
            Err(e) => {
                queue.set_disconnected(format!("UDP socket: {e}"));
                return;
            }
        }
    }
}

impl LiveSource for UdpSource {
    fn name(&self) -> String {
        format!("UDP port {}", self.port)
    }

    crate::live::queued_poll_and_state!();

    fn disconnect(&mut self, reason: &str) {
        self.queue.stop(reason);
    }
}

impl Drop for UdpSource {
    fn drop(&mut self) {
        self.queue.stop("closed");
    }
}

#[cfg(test)]
mod tests {
    use std::net::TcpListener;

    use super::*;

    /// Poll until `done(collected bytes, state)` or 10 s (a hang guard, not a timing check).
    fn poll_until(
        source: &mut dyn LiveSource,
        mut done: impl FnMut(&[u8], &SourceState) -> bool,
    ) -> Vec<u8> {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut got = Vec::new();
        loop {
            got.extend(source.poll(0.0));
            if done(&got, &source.state()) || Instant::now() > deadline {
                return got;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    #[test]
    fn urls_are_checked() {
        assert_eq!(
            ws_host_port("ws://127.0.0.1:8080/x"),
            Ok(("127.0.0.1".into(), 8080))
        );
        assert_eq!(
            ws_host_port("ws://phone.local"),
            Ok(("phone.local".into(), 80))
        );
        assert_eq!(ws_host_port("ws://[::1]:9/"), Ok(("::1".into(), 9)));
        assert!(ws_host_port("wss://x").is_err_and(|e| e.contains("ws://")));
        assert!(ws_host_port("http://x").is_err_and(|e| e.contains("ws://")));
        assert!(ws_host_port("ws://x:99999").is_err_and(|e| e.contains("port")));
        assert!(ws_host_port("ws://").is_err());
        assert!(WebSocketSource::open("").is_err());
    }

    #[test]
    fn websocket_streams_text_and_binary_then_reports_the_close() {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind a local port");
        let port = listener.local_addr().expect("local address").port();
        let server = std::thread::spawn(move || {
            let (stream, _) = listener.accept().expect("accept");
            let mut ws = tungstenite::accept(stream).expect("server handshake");
            // A line split over a text and a binary message.
            ws.send(Message::text("Raw:1,2,3,4,5,6,7,8,9\nRaw:10,"))
                .expect("send");
            ws.send(Message::binary(b"11,12,13,14,15,16,17,18\n".to_vec()))
                .expect("send");
            // What the client writes arrives as one binary message.
            let got = loop {
                if let Message::Binary(b) = ws.read().expect("read") {
                    break b.to_vec();
                }
            };
            ws.close(None).expect("close");
            // Finish the close handshake.
            while ws.read().is_ok() {}
            got
        });
        let mut source = WebSocketSource::open(&format!("ws://127.0.0.1:{port}/stream"))
            .expect("open the source");
        let want = b"Raw:1,2,3,4,5,6,7,8,9\nRaw:10,11,12,13,14,15,16,17,18\n";
        let got = poll_until(&mut source, |b, _| b.len() >= want.len());
        assert_eq!(got, want.to_vec());
        assert_eq!(source.state(), SourceState::Streaming);
        let packet: Vec<u8> = (0..68u8).collect();
        source.write(&packet).expect("write");
        poll_until(&mut source, |_, s| {
            matches!(s, SourceState::Disconnected(_))
        });
        assert_eq!(
            source.state(),
            SourceState::Disconnected("the server closed the connection".into())
        );
        assert_eq!(server.join().expect("server thread"), packet);
        assert!(source.write(b"x").is_err());
    }

    #[test]
    fn websocket_refused_says_so() {
        // A port that was free a moment ago: nobody listens there.
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let mut source =
            WebSocketSource::open(&format!("ws://127.0.0.1:{port}")).expect("open starts");
        poll_until(&mut source, |_, s| {
            matches!(s, SourceState::Disconnected(_))
        });
        match source.state() {
            SourceState::Disconnected(reason) => {
                assert!(reason.contains("refused"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn websocket_user_disconnect_stops_it() {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind a local port");
        let port = listener.local_addr().expect("local address").port();
        let server = std::thread::spawn(move || {
            let (stream, _) = listener.accept().expect("accept");
            let mut ws = tungstenite::accept(stream).expect("server handshake");
            ws.send(Message::text("hello\n")).expect("send");
            // Until the client goes away.
            while ws.read().is_ok() {}
        });
        let mut source =
            WebSocketSource::open(&format!("ws://127.0.0.1:{port}")).expect("open the source");
        let got = poll_until(&mut source, |b, _| !b.is_empty());
        assert_eq!(got, b"hello\n");
        source.disconnect("disconnected by the user");
        assert_eq!(
            source.state(),
            SourceState::Disconnected("disconnected by the user".into())
        );
        server.join().expect("the server sees the client leave");
    }

    #[test]
    fn udp_datagrams_are_the_stream() {
        let mut source = UdpSource::open(0).expect("listen");
        let port = source.local_port();
        assert_ne!(port, 0);
        let sender = UdpSocket::bind("127.0.0.1:0").expect("sender");
        let lines = ["Raw:1,2,3,", "4,5,6,7,8,9\n", "Raw:9,8,7,6,5,4,3,2,1\n"];
        for line in lines {
            sender
                .send_to(line.as_bytes(), ("127.0.0.1", port))
                .expect("send");
        }
        let want = lines.concat();
        let got = poll_until(&mut source, |b, _| b.len() >= want.len());
        assert_eq!(String::from_utf8_lossy(&got), want);
        assert_eq!(source.state(), SourceState::Streaming);
        assert!(source.write(b"x").is_err(), "UDP has no way back");
        source.disconnect("bye");
        assert_eq!(source.state(), SourceState::Disconnected("bye".into()));
        // The same port in use by someone else.
        let busy = UdpSocket::bind("0.0.0.0:0").expect("bind");
        let busy_port = busy.local_addr().expect("addr").port();
        assert!(UdpSource::open(busy_port).is_err_and(|e| e.contains("in use")));
    }

    #[test]
    fn queue_is_bounded_and_polls_are_capped() {
        let q = ByteQueue::new(SourceState::Streaming);
        let chunk = vec![b'x'; 1024 * 1024];
        for _ in 0..5 {
            q.push(&chunk);
        }
        assert_eq!(q.dropped_bytes(), 1024 * 1024);
        let mut total = 0;
        loop {
            let got = q.drain();
            assert!(got.len() <= MAX_BYTES_PER_POLL);
            if got.is_empty() {
                break;
            }
            total += got.len();
        }
        assert_eq!(total, QUEUE_MAX_BYTES);
    }
}
