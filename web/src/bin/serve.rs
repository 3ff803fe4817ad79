//! `imulab-serve`: a tiny static file server for the web build (std only, so serving needs no
//! python or node on a fresh machine).
//!
//! ```text
//! imulab-serve [--dir web/dist] [--port 8080] [--mount /prefix=DIR]... [--quiet]
//! ```
//!
//! - binds 127.0.0.1 only; `--port 0` picks a free port;
//! - prints `imulab-serve: http://127.0.0.1:PORT/ serving DIR` on stdout once listening;
//! - GET and HEAD only, one request per connection, a thread per connection;
//! - `--mount /prefix=DIR` serves DIR under /prefix (the browser tests use it for recordings);
//! - rejects `..`, backslashes, NUL and anything that resolves outside the served directory
//!   (symlinks included), with 403.

#![forbid(unsafe_code)]

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write};
use std::net::{Ipv4Addr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

const USAGE: &str =
    "usage: imulab-serve [--dir DIR] [--port PORT] [--mount /prefix=DIR]... [--quiet]
Serves DIR (default web/dist) on http://127.0.0.1:PORT/ (default 8080; 0 picks a free port).";

/// The longest request head (request line + headers) accepted.
const MAX_HEAD_BYTES: usize = 16 * 1024;

#[derive(Debug)]
struct Config {
    /// `(url prefix, directory)`, longest prefix first; the root dir has prefix "".
    mounts: Vec<(String, PathBuf)>,
    port: u16,
    quiet: bool,
}

fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Config, String> {
    let mut dir = PathBuf::from("web/dist");
    let mut port = 8080;
    let mut quiet = false;
    let mut mounts = Vec::new();
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--dir" => dir = PathBuf::from(value("--dir")?),
            "--port" => {
                let v = value("--port")?;
                port = v.parse().map_err(|_| format!("bad port {v:?}"))?;
            }
            "--mount" => {
                let v = value("--mount")?;
                let (prefix, path) = v
                    .split_once('=')
                    .ok_or(format!("--mount wants /prefix=DIR, got {v:?}"))?;
                let prefix = prefix.trim_end_matches('/');
                if !prefix.starts_with('/') || prefix.len() < 2 {
                    return Err(format!("--mount prefix must start with / (got {prefix:?})"));
                }
                mounts.push((prefix.to_owned(), PathBuf::from(path)));
            }
            "--quiet" | "-q" => quiet = true,
            "--help" | "-h" => return Err(String::new()),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    mounts.push((String::new(), dir));
    let mut canonical = Vec::new();
    for (prefix, dir) in mounts {
        let c = dir
            .canonicalize()
            .map_err(|e| format!("cannot serve {}: {e}", dir.display()))?;
        if !c.is_dir() {
            return Err(format!("{} is not a directory", dir.display()));
        }
        canonical.push((prefix, c));
    }
    canonical.sort_by_key(|(prefix, _)| std::cmp::Reverse(prefix.len()));
    Ok(Config {
        mounts: canonical,
        port,
        quiet,
    })
}

/// The Content-Type for a file name.
fn mime_type(path: &Path) -> &'static str {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "html" | "htm" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "wasm" => "application/wasm",
        "css" => "text/css; charset=utf-8",
        "json" | "map" => "application/json",
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "gif" => "image/gif",
        "svg" => "image/svg+xml",
        "ico" => "image/x-icon",
        "webp" => "image/webp",
        "woff2" => "font/woff2",
        "txt" | "log" | "obj" | "mtl" => "text/plain; charset=utf-8",
        "csv" => "text/csv; charset=utf-8",
        "tsv" => "text/tab-separated-values; charset=utf-8",
        "gz" => "application/gzip",
        _ => "application/octet-stream",
    }
}

/// Decode `%XX` escapes; `None` for malformed escapes or non-UTF-8 results.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[derive(Debug, PartialEq)]
enum Resolved {
    File(PathBuf),
    NotFound,
    Forbidden,
    BadRequest,
}

/// Map a request target (`/a/b.js?x=1`) to a file inside one of the mounts.
fn resolve(mounts: &[(String, PathBuf)], target: &str) -> Resolved {
    let path = target.split(['?', '#']).next().unwrap_or_default();
    if !path.starts_with('/') {
        return Resolved::BadRequest;
    }
    let Some(decoded) = percent_decode(path) else {
        return Resolved::BadRequest;
    };
    if decoded.contains(['\\', '\0']) || decoded.split('/').any(|seg| seg == "..") {
        return Resolved::Forbidden;
    }
    let Some((prefix, root)) = mounts.iter().find(|(prefix, _)| {
        prefix.is_empty()
            || decoded == *prefix
            || decoded
                .strip_prefix(prefix.as_str())
                .is_some_and(|rest| rest.starts_with('/'))
    }) else {
        return Resolved::NotFound;
    };
    let rest = &decoded[prefix.len()..];
    let mut file = root.clone();
    for seg in rest.split('/').filter(|s| !s.is_empty() && *s != ".") {
        file.push(seg);
    }
    // Resolve symlinks and make sure the result is still inside the root.
    let Ok(mut real) = file.canonicalize() else {
        return Resolved::NotFound;
    };
    if !real.starts_with(root) {
        return Resolved::Forbidden;
    }
    if real.is_dir() {
        real.push("index.html");
        if !real.is_file() {
            return Resolved::NotFound;
        }
    }
    Resolved::File(real)
}

fn respond(
    stream: &mut TcpStream,
    status: &str,
    content_type: &str,
    body: &[u8],
    head_only: bool,
) -> std::io::Result<()> {
    let mut head = String::new();
    let _ = write!(
        head,
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    if !head_only {
        stream.write_all(body)?;
    }
    stream.flush()
}

fn handle(mut stream: TcpStream, config: &Config) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request_line = String::new();
    reader.read_line(&mut request_line)?;
    // Read (and ignore) the headers, bounded.
    let mut head_bytes = request_line.len();
    loop {
        let mut line = String::new();
        let n = reader.read_line(&mut line)?;
        head_bytes += n;
        if n == 0 || line == "\r\n" || line == "\n" {
            break;
        }
        if head_bytes > MAX_HEAD_BYTES {
            return respond(
                &mut stream,
                "431 Request Header Fields Too Large",
                "text/plain",
                b"",
                false,
            );
        }
    }
    let mut parts = request_line.split_whitespace();
    let (Some(method), Some(target)) = (parts.next(), parts.next()) else {
        return respond(
            &mut stream,
            "400 Bad Request",
            "text/plain",
            b"bad request\n",
            false,
        );
    };
    let head_only = method == "HEAD";
    if method != "GET" && !head_only {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"only GET and HEAD\n",
            false,
        );
    }
    let resolved = resolve(&config.mounts, target);
    // A file that vanished between resolving and reading is not found, like a missing one.
    let file = match &resolved {
        Resolved::File(path) => std::fs::read(path).ok().map(|body| (path, body)),
        _ => None,
    };
    let (status, line, mime, body): (&str, &str, &str, &[u8]) = match (&resolved, &file) {
        (_, Some((path, body))) => ("200", "200 OK", mime_type(path), body),
        (Resolved::File(_) | Resolved::NotFound, None) => {
            ("404", "404 Not Found", "text/plain", b"not found\n")
        }
        (Resolved::Forbidden, None) => ("403", "403 Forbidden", "text/plain", b"forbidden\n"),
        (Resolved::BadRequest, None) => ("400", "400 Bad Request", "text/plain", b"bad request\n"),
    };
    respond(&mut stream, line, mime, body, head_only)?;
    if !config.quiet {
        eprintln!("imulab-serve: {status} {method} {target}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let config = match parse_args(std::env::args().skip(1)) {
        Ok(c) => c,
        Err(e) if e.is_empty() => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("imulab-serve: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let listener = match TcpListener::bind((Ipv4Addr::LOCALHOST, config.port)) {
        Ok(l) => l,
        Err(e) => {
            eprintln!(
                "imulab-serve: cannot listen on 127.0.0.1:{}: {e}",
                config.port
            );
            return ExitCode::FAILURE;
        }
    };
    let port = listener.local_addr().map_or(config.port, |a| a.port());
    let root = config
        .mounts
        .iter()
        .find(|(p, _)| p.is_empty())
        .map(|(_, d)| d.display().to_string())
        .unwrap_or_default();
    println!("imulab-serve: http://127.0.0.1:{port}/ serving {root}");
    let _ = std::io::stdout().flush();
    let config = Arc::new(config);
    for stream in listener.incoming() {
        match stream {
            Ok(stream) => {
                let config = Arc::clone(&config);
                std::thread::spawn(move || {
                    if let Err(e) = handle(stream, &config)
                        && !config.quiet
                    {
                        eprintln!("imulab-serve: connection error: {e}");
                    }
                });
            }
            Err(e) => eprintln!("imulab-serve: accept failed: {e}"),
        }
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> (PathBuf, Vec<(String, PathBuf)>) {
        let base = std::env::temp_dir().join(format!("imulab-serve-test-{}", std::process::id()));
        let root = base.join("dist");
        let data = base.join("data");
        std::fs::create_dir_all(root.join("sub")).expect("test fixture: create dirs");
        std::fs::create_dir_all(&data).expect("test fixture: create dirs");
        std::fs::write(root.join("index.html"), "<p>hi</p>").expect("test fixture: write");
        std::fs::write(root.join("app.wasm"), [0, 97, 115, 109]).expect("test fixture: write");
        std::fs::write(root.join("sub/a b.js"), "x").expect("test fixture: write");
        std::fs::write(base.join("secret.txt"), "secret").expect("test fixture: write");
        std::fs::write(data.join("rec.csv"), "t\n").expect("test fixture: write");
        let mounts = vec![
            (
                "/testdata".to_owned(),
                data.canonicalize().expect("fixture dir exists"),
            ),
            (
                String::new(),
                root.canonicalize().expect("fixture dir exists"),
            ),
        ];
        (base, mounts)
    }

    #[test]
    fn resolves_files_and_rejects_traversal() {
        let (base, mounts) = fixture();
        let root = &mounts[1].1;
        assert_eq!(
            resolve(&mounts, "/"),
            Resolved::File(root.join("index.html"))
        );
        assert_eq!(
            resolve(&mounts, "/app.wasm?v=1"),
            Resolved::File(root.join("app.wasm"))
        );
        assert_eq!(
            resolve(&mounts, "/sub/a%20b.js"),
            Resolved::File(root.join("sub/a b.js"))
        );
        assert_eq!(
            resolve(&mounts, "/testdata/rec.csv"),
            Resolved::File(mounts[0].1.join("rec.csv"))
        );
        assert_eq!(resolve(&mounts, "/missing.js"), Resolved::NotFound);
        assert_eq!(resolve(&mounts, "/testdatax/rec.csv"), Resolved::NotFound);
        for evil in [
            "/../secret.txt",
            "/sub/../../secret.txt",
            "/%2e%2e/secret.txt",
            "/sub/%2E%2E/%2e%2e/secret.txt",
            "/..%2fsecret.txt",
            "/..%5csecret.txt",
            "/testdata/../../secret.txt",
            "/a%00b",
        ] {
            assert_eq!(resolve(&mounts, evil), Resolved::Forbidden, "{evil}");
        }
        assert_eq!(resolve(&mounts, "/%zz"), Resolved::BadRequest);
        assert_eq!(resolve(&mounts, "http://evil/"), Resolved::BadRequest);
        #[cfg(unix)]
        {
            let link = root.join("escape");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(base.join("secret.txt"), &link)
                .expect("test fixture: symlink");
            assert_eq!(resolve(&mounts, "/escape"), Resolved::Forbidden);
        }
        let _ = std::fs::remove_dir_all(base);
    }

    #[test]
    fn mime_types() {
        assert_eq!(mime_type(Path::new("x.wasm")), "application/wasm");
        assert_eq!(
            mime_type(Path::new("x.JS")),
            "text/javascript; charset=utf-8"
        );
        assert_eq!(
            mime_type(Path::new("index.html")),
            "text/html; charset=utf-8"
        );
        assert_eq!(mime_type(Path::new("r.csv.gz")), "application/gzip");
        assert_eq!(mime_type(Path::new("noext")), "application/octet-stream");
    }

    #[test]
    fn args() {
        let err = parse_args(["--port".to_owned(), "x".to_owned()]).expect_err("bad port");
        assert!(err.contains("bad port"));
        let err = parse_args(["--bogus".to_owned()]).expect_err("unknown arg");
        assert!(err.contains("unknown"));
        let dir = std::env::temp_dir();
        let c = parse_args([
            "--dir".to_owned(),
            dir.display().to_string(),
            "--port".to_owned(),
            "0".to_owned(),
        ])
        .expect("valid args");
        assert_eq!(c.port, 0);
        assert_eq!(c.mounts.len(), 1);
    }
}
