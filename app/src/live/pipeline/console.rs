//! The serial console: the lines the parser did not use as data, escaped and bounded (the
//! device's `Cal1:`/`Cal2:` echo among them, marked as used: it is what confirms Send Cal),
//! and the parser restarted when it found no format in a stream (a wrong baud rate that is
//! then fixed).

// Bytes from any device reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::collections::VecDeque;

use super::{LivePipeline, new_parser};

/// Longest console line kept, characters (longer lines are cut with `…`).
pub const CONSOLE_LINE_MAX_CHARS: usize = 160;

/// Bytes of one line kept for the console while its end has not arrived (the parser has its
/// own, larger cap).
pub const PARTIAL_LINE_MAX_BYTES: usize = 1024;

/// Lines the parser may see without recognising a format before it is restarted (its own
/// detection gives up at 1000 lines; a live stream must not stay dead after a burst of
/// garbage, e.g. a wrong baud rate that is then fixed). A parser that gave up early (a line it
/// cannot read as any format) is restarted at once.
pub const RESTART_DETECTION_AFTER_LINES: u64 = 900;

/// What the console says of a `Cal1:`/`Cal2:` line: Send Cal reads it as the device's echo.
pub const USED_SEND_CAL_ECHO: &str = "Send Cal echo";

/// A line the parser did not use as data, for the serial console.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConsoleLine {
    /// Line number since connecting, 1-based.
    pub line_no: u64,
    /// The text, non-printable bytes escaped, at most [`CONSOLE_LINE_MAX_CHARS`] characters.
    pub text: String,
    /// What used the line, when something did ([`USED_SEND_CAL_ECHO`]); `None`: not
    /// understood.
    pub used: Option<&'static str>,
}

impl LivePipeline {
    /// Keep `piece` (a line, or the start of one) for the console, at most
    /// [`PARTIAL_LINE_MAX_BYTES`] of a line.
    pub(super) fn keep_partial_line(&mut self, piece: &[u8]) {
        let body = piece.strip_suffix(b"\n").unwrap_or(piece);
        if self.partial.len() + body.len() > PARTIAL_LINE_MAX_BYTES {
            let room = PARTIAL_LINE_MAX_BYTES.saturating_sub(self.partial.len());
            self.partial
                .extend_from_slice(body.get(..room).unwrap_or(body));
            self.partial_overflow = true;
        } else {
            self.partial.extend_from_slice(body);
        }
    }

    pub(super) fn end_line(&mut self, understood: bool) {
        self.line_no += 1;
        self.parser_lines += 1;
        let line = std::mem::take(&mut self.partial);
        let overflow = std::mem::replace(&mut self.partial_overflow, false);
        if !line.trim_ascii().is_empty() && (overflow || !understood) {
            let trimmed = line.trim_ascii();
            let used = (!overflow
                && (trimmed.starts_with(b"Cal1:") || trimmed.starts_with(b"Cal2:")))
            .then_some(USED_SEND_CAL_ECHO);
            if used.is_none() {
                self.unknown_lines += 1;
            }
            let mut text = escape_line(&line);
            if overflow && !text.ends_with('…') {
                text.push('…');
            }
            self.push_console(ConsoleLine {
                line_no: self.line_no,
                text,
                used,
            });
        }
        self.partial = line;
        self.partial.clear();
        if self.parser.format().is_none()
            && (self.parser_lines >= RESTART_DETECTION_AFTER_LINES
                || self.parser.detection_failed())
        {
            self.parser = new_parser(self.options.assumed_rate_hz);
            self.parser_lines = 0;
        }
    }

    /// Add a line to the console, dropping the oldest beyond its length.
    pub(super) fn push_console(&mut self, line: ConsoleLine) {
        self.console.push_back(line);
        while self.console.len() > self.options.console_lines.max(1) {
            self.console.pop_front();
        }
    }

    /// The console (lines the parser did not use as data, see [`ConsoleLine::used`]), oldest
    /// first.
    pub fn console(&self) -> &VecDeque<ConsoleLine> {
        &self.console
    }

    /// All lines not understood since connecting (the console keeps the latest).
    pub fn unknown_lines(&self) -> u64 {
        self.unknown_lines
    }

    /// Empty the console (the count stays).
    pub fn clear_console(&mut self) {
        self.console.clear();
    }
}

/// The line as console text: lossy UTF-8, control characters escaped, `\r` dropped, at most
/// [`CONSOLE_LINE_MAX_CHARS`] characters.
pub(super) fn escape_line(line: &[u8]) -> String {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let text = String::from_utf8_lossy(line);
    let mut out = String::new();
    for (chars, c) in text.chars().enumerate() {
        if chars >= CONSOLE_LINE_MAX_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}
