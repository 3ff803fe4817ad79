//! The byte-level incremental parser: gzip detection and decoding, UTF-16 (told by its
//! byte-order mark) transcoded to UTF-8, line splitting with a line-length cap, and hand-over
//! of whole lines to the line parser.

use std::io::Write;

use flate2::write::MultiGzDecoder;

use super::analysis;
use super::parser::LineParser;
use super::warnings::Kind;
use super::{ImuSample, ParseError, ParseOptions, Recording};

/// Decoded UTF-8 kept before it is split into lines, at most (bytes); then handed on.
const DECODED_CHUNK_BYTES: usize = 64 * 1024;

/// The text encoding of the (decompressed) input, told by its first two bytes.
#[derive(Debug)]
enum Decoding {
    /// Fewer than two bytes seen yet (they are kept here).
    Sniffing(Vec<u8>),
    /// ASCII, UTF-8 or anything else: the bytes go to the line splitter as they are.
    Bytes,
    /// UTF-16 with a byte-order mark (FF FE little-endian, FE FF big-endian; the mark is
    /// dropped), transcoded to UTF-8 as it arrives.
    Utf16(Box<Utf16Decoder>),
}

/// An incremental UTF-16 → UTF-8 transcoder: a code unit or a surrogate pair split between
/// two chunks waits for its other half, so any chunking gives the same text.
#[derive(Debug)]
struct Utf16Decoder {
    big_endian: bool,
    /// The first byte of a code unit whose second byte has not arrived.
    odd: Option<u8>,
    /// A high surrogate waiting for its low half.
    high: Option<u16>,
    /// The line being decoded: 1 + the line feeds decoded so far.
    line: u64,
    /// Decoded UTF-8 not yet handed to the line splitter.
    out: Vec<u8>,
}

/// Splits bytes into lines and feeds them to the [`LineParser`]; the gzip decoder writes into
/// it, plain input is written into it directly. UTF-16 input (with a byte-order mark) is
/// transcoded to UTF-8 first.
#[derive(Debug)]
struct LineSink {
    decoding: Decoding,
    parser: LineParser,
    /// The start of a line whose end has not arrived yet.
    partial: Vec<u8>,
    /// Length of the current line when it has gone past the cap (its bytes are dropped).
    overlong: Option<u64>,
    max_line_bytes: usize,
    bytes_out: u64,
}

impl LineSink {
    fn new(options: ParseOptions) -> Self {
        let max_line_bytes = options.max_line_bytes.max(64);
        Self {
            decoding: Decoding::Sniffing(Vec::with_capacity(2)),
            parser: LineParser::new(options),
            partial: Vec::new(),
            overlong: None,
            max_line_bytes,
            bytes_out: 0,
        }
    }

    /// The next (decompressed) bytes of the input.
    fn push_bytes(&mut self, data: &[u8]) {
        self.bytes_out += data.len() as u64;
        self.decode(data);
    }

    fn decode(&mut self, mut data: &[u8]) {
        if data.is_empty() {
            return;
        }
        if let Decoding::Sniffing(head) = &mut self.decoding {
            while head.len() < 2
                && let Some((&b, rest)) = data.split_first()
            {
                head.push(b);
                data = rest;
            }
            match head.as_slice() {
                [_] => return,
                [0xFF, 0xFE] | [0xFE, 0xFF] => {
                    let big_endian = head.first() == Some(&0xFE);
                    self.decoding = Decoding::Utf16(Box::new(Utf16Decoder {
                        big_endian,
                        odd: None,
                        high: None,
                        line: 1,
                        out: Vec::new(),
                    }));
                }
                _ => {
                    let head = std::mem::take(head);
                    self.decoding = Decoding::Bytes;
                    self.push_text(&head);
                }
            }
        }
        match std::mem::replace(&mut self.decoding, Decoding::Bytes) {
            Decoding::Utf16(mut dec) => {
                self.decode_utf16(&mut dec, data);
                self.decoding = Decoding::Utf16(dec);
            }
            other => {
                self.decoding = other;
                self.push_text(data);
            }
        }
    }

    fn decode_utf16(&mut self, dec: &mut Utf16Decoder, mut data: &[u8]) {
        if let Some(first) = dec.odd.take() {
            let Some((&second, rest)) = data.split_first() else {
                dec.odd = Some(first);
                return;
            };
            self.utf16_unit(dec, [first, second]);
            data = rest;
        }
        let (units, rest) = data.as_chunks::<2>();
        for unit in units {
            self.utf16_unit(dec, *unit);
        }
        dec.odd = rest.first().copied();
        self.hand_on(dec);
    }

    /// One UTF-16 code unit (its two bytes in the file's order).
    fn utf16_unit(&mut self, dec: &mut Utf16Decoder, bytes: [u8; 2]) {
        let unit = if dec.big_endian {
            u16::from_be_bytes(bytes)
        } else {
            u16::from_le_bytes(bytes)
        };
        if let Some(high) = dec.high.take() {
            if (0xDC00..=0xDFFF).contains(&unit) {
                let c = 0x1_0000 + ((u32::from(high) - 0xD800) << 10) + (u32::from(unit) - 0xDC00);
                push_char(&mut dec.out, char::from_u32(c));
                return;
            }
            self.unpaired_surrogate(dec, high);
        }
        match unit {
            0xD800..=0xDBFF => dec.high = Some(unit),
            0xDC00..=0xDFFF => self.unpaired_surrogate(dec, unit),
            _ => {
                push_char(&mut dec.out, char::from_u32(u32::from(unit)));
                if unit == u16::from(b'\n') {
                    dec.line += 1;
                }
            }
        }
        if dec.out.len() >= DECODED_CHUNK_BYTES {
            self.hand_on(dec);
        }
    }

    /// A surrogate without its other half: U+FFFD in the text and a warning naming the line.
    fn unpaired_surrogate(&mut self, dec: &mut Utf16Decoder, unit: u16) {
        // The lines before this one first, so the warnings come in the same order in any
        // chunking.
        self.hand_on(dec);
        let line = dec.line;
        self.parser.warnings.push_with(Kind::Encoding, || {
            format!("line {line}: an unpaired UTF-16 surrogate ({unit:04X}), read as U+FFFD")
        });
        push_char(&mut dec.out, Some(char::REPLACEMENT_CHARACTER));
    }

    /// Hand the decoded text on to the line splitter.
    fn hand_on(&mut self, dec: &mut Utf16Decoder) {
        if !dec.out.is_empty() {
            let out = std::mem::take(&mut dec.out);
            self.push_text(&out);
            dec.out = out;
            dec.out.clear();
        }
    }

    /// End of input: what the decoder still holds.
    fn finish_decoding(&mut self) {
        match std::mem::replace(&mut self.decoding, Decoding::Bytes) {
            Decoding::Sniffing(head) => self.push_text(&head),
            Decoding::Bytes => {}
            Decoding::Utf16(mut dec) => {
                if let Some(high) = dec.high.take() {
                    self.unpaired_surrogate(&mut dec, high);
                }
                if dec.odd.take().is_some() {
                    self.hand_on(&mut dec);
                    let line = dec.line;
                    self.parser.warnings.push_with(Kind::Encoding, || {
                        format!(
                            "line {line}: the UTF-16 text ends with half a character (an odd \
                             number of bytes); read as U+FFFD"
                        )
                    });
                    push_char(&mut dec.out, Some(char::REPLACEMENT_CHARACTER));
                }
                self.hand_on(&mut dec);
            }
        }
    }

    /// Text (UTF-8, or bytes as they came) to split into lines.
    fn push_text(&mut self, mut data: &[u8]) {
        while !data.is_empty() {
            if let Some((piece, rest)) =
                memchr::memchr(b'\n', data).and_then(|nl| data.split_at_checked(nl))
            {
                // `rest` starts with the newline.
                data = rest.get(1..).unwrap_or_default();
                self.end_line(piece);
            } else {
                self.extend_partial(data);
                break;
            }
        }
    }

    /// Append to the current (unfinished) line, respecting the cap.
    fn extend_partial(&mut self, data: &[u8]) {
        if let Some(n) = &mut self.overlong {
            *n += data.len() as u64;
            return;
        }
        if self.partial.len() + data.len() > self.max_line_bytes {
            self.overlong = Some((self.partial.len() + data.len()) as u64);
            let room = self.max_line_bytes.saturating_sub(self.partial.len());
            self.partial
                .extend_from_slice(data.get(..room).unwrap_or_default());
            self.parser
                .overlong_started(&self.partial, self.max_line_bytes);
            self.partial = Vec::new();
        } else {
            self.partial.extend_from_slice(data);
        }
    }

    /// A newline arrived; `tail` is the part of the line in this chunk.
    fn end_line(&mut self, tail: &[u8]) {
        if let Some(n) = self.overlong.take() {
            self.parser
                .overlong_line(n + tail.len() as u64, self.max_line_bytes);
            return;
        }
        if self.partial.is_empty() {
            if tail.len() > self.max_line_bytes {
                self.parser.overlong_started(
                    tail.get(..self.max_line_bytes).unwrap_or_default(),
                    self.max_line_bytes,
                );
                self.parser
                    .overlong_line(tail.len() as u64, self.max_line_bytes);
            } else {
                self.parser.line(tail, false);
            }
            return;
        }
        if self.partial.len() + tail.len() > self.max_line_bytes {
            let n = (self.partial.len() + tail.len()) as u64;
            // The line's first `max_line_bytes` bytes, however the input was chunked (the
            // detection judges them).
            let room = self.max_line_bytes.saturating_sub(self.partial.len());
            self.partial
                .extend_from_slice(tail.get(..room).unwrap_or_default());
            self.parser
                .overlong_started(&self.partial, self.max_line_bytes);
            self.partial.clear();
            self.parser.overlong_line(n, self.max_line_bytes);
            return;
        }
        self.partial.extend_from_slice(tail);
        let line = std::mem::take(&mut self.partial);
        self.parser.line(&line, false);
        // Keep the allocation for the next partial line.
        self.partial = line;
        self.partial.clear();
    }

    /// End of input: the last line may lack its newline.
    fn flush_last(&mut self) {
        self.finish_decoding();
        if let Some(n) = self.overlong.take() {
            self.parser.overlong_line(n, self.max_line_bytes);
        } else if !self.partial.is_empty() {
            let line = std::mem::take(&mut self.partial);
            self.parser.line(&line, true);
        }
    }
}

/// Append `c` (always `Some`: the callers give scalar values) as UTF-8.
fn push_char(out: &mut Vec<u8>, c: Option<char>) {
    let c = c.unwrap_or(char::REPLACEMENT_CHARACTER);
    let mut buf = [0_u8; 4];
    out.extend_from_slice(c.encode_utf8(&mut buf).as_bytes());
}

impl Write for LineSink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.push_bytes(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[derive(Debug)]
enum Input {
    /// Fewer than two bytes seen: gzip or not is still open.
    Sniffing(Vec<u8>, Box<LineSink>),
    Plain(Box<LineSink>),
    Gzip(Box<MultiGzDecoder<LineSink>>),
    /// The gzip stream failed; decoded data so far is kept.
    GzipFailed(Box<LineSink>, String),
    /// Transitional state while moving between variants.
    Poisoned,
}

/// Incremental parser: feed it chunks of any size (a file read piece by piece, a serial port,
/// a network stream) and get the same samples as [`super::parse_bytes`] on the whole input,
/// whatever the chunk boundaries.
///
/// Memory stays bounded by the samples themselves: input bytes are not kept beyond the current
/// line (capped at [`ParseOptions::max_line_bytes`]), warnings are capped per kind, and at most
/// 4096 rows wait in source units while units are inferred.
#[derive(Debug)]
pub struct StreamParser {
    input: Input,
    compressed: bool,
    bytes_in: u64,
}

impl StreamParser {
    /// A parser that detects the format (and gzip) from the content.
    pub fn new(options: ParseOptions) -> Self {
        Self {
            input: Input::Sniffing(Vec::with_capacity(2), Box::new(LineSink::new(options))),
            compressed: false,
            bytes_in: 0,
        }
    }

    /// Feed the next chunk of bytes. Never fails: problems are collected and reported by
    /// [`StreamParser::into_recording`] (or visible early through [`StreamParser::format`]).
    pub fn feed(&mut self, chunk: &[u8]) {
        self.bytes_in += chunk.len() as u64;
        let mut chunk = chunk;
        if let Input::Sniffing(head, _) = &mut self.input {
            while head.len() < 2
                && let Some((&b, rest)) = chunk.split_first()
            {
                head.push(b);
                chunk = rest;
            }
            if head.len() < 2 {
                return;
            }
            let Input::Sniffing(head, sink) = std::mem::replace(&mut self.input, Input::Poisoned)
            else {
                return;
            };
            if *head == [0x1f, 0x8b] {
                self.compressed = true;
                self.input = Input::Gzip(Box::new(MultiGzDecoder::new(*sink)));
            } else {
                self.input = Input::Plain(sink);
            }
            self.write_inner(&head);
        }
        self.write_inner(chunk);
    }

    fn write_inner(&mut self, data: &[u8]) {
        if data.is_empty() {
            return;
        }
        match &mut self.input {
            Input::Plain(sink) => sink.push_bytes(data),
            Input::Gzip(dec) => {
                if let Err(e) = dec.write_all(data) {
                    let msg = e.to_string();
                    let Input::Gzip(mut dec) = std::mem::replace(&mut self.input, Input::Poisoned)
                    else {
                        return;
                    };
                    // What the decoder inflated before the corrupt block may still sit in its
                    // output buffer: a flush hands it to the sink first (then fails again,
                    // which is known). Without it the text before the damage would depend on
                    // how the bytes were chunked: fed whole, a short file lost all of it.
                    let _ = dec.flush();
                    let sink =
                        std::mem::replace(dec.get_mut(), LineSink::new(ParseOptions::default()));
                    self.input = Input::GzipFailed(Box::new(sink), msg);
                }
            }
            Input::Sniffing(..) | Input::GzipFailed(..) | Input::Poisoned => {}
        }
    }

    fn sink_mut(&mut self) -> Option<&mut LineSink> {
        match &mut self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => Some(s),
            Input::Gzip(d) => Some(d.get_mut()),
            Input::Poisoned => None,
        }
    }

    /// Samples completed since the last call (in SI), for live streams. They are moved out:
    /// the final [`Recording`] holds only the samples not taken.
    pub fn take_samples(&mut self) -> Vec<ImuSample> {
        self.sink_mut().map(|s| s.parser.take()).unwrap_or_default()
    }

    /// Device orientations completed since the last call (see [`super::orientation`]), for
    /// live streams; moved out like [`StreamParser::take_samples`].
    pub fn take_orientations(&mut self) -> Vec<super::DeviceOrientation> {
        self.sink_mut()
            .map(|s| s.parser.take_orientations())
            .unwrap_or_default()
    }

    /// Lines used so far as data (a sample, an orientation, a status message of the protocol)
    /// or as a header. A live caller that feeds one line at a time sees this count not move
    /// for a line that is text to show: log output, notifications, garbage, bad rows.
    pub fn lines_understood(&self) -> u64 {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => {
                s.parser.understood
            }
            Input::Gzip(d) => d.get_ref().parser.understood,
            Input::Poisoned => 0,
        }
    }

    /// Whether format detection has given up ([`StreamParser::into_recording`] will say why);
    /// a live caller may start a new parser.
    pub fn detection_failed(&self) -> bool {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => s.parser.failed(),
            Input::Gzip(d) => d.get_ref().parser.failed(),
            Input::Poisoned => false,
        }
    }

    /// Why format detection gave up, once it has: the error [`StreamParser::into_recording`]
    /// will return. A file reader may stop reading at [`ParseError::Binary`],
    /// [`ParseError::Utf16`] or [`ParseError::LineTooLong`] (nothing after it is read).
    pub fn detection_error(&self) -> Option<&ParseError> {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => s.parser.failure(),
            Input::Gzip(d) => d.get_ref().parser.failure(),
            Input::Poisoned => None,
        }
    }

    /// The format, once the content has shown it.
    pub fn format(&self) -> Option<super::FormatKind> {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => s.parser.format(),
            Input::Gzip(d) => d.get_ref().parser.format(),
            Input::Poisoned => None,
        }
    }

    /// Whether the samples carry the stream's own times: `Some(true)` with a time column or
    /// x-IMU3 timestamps, `Some(false)` when their times are synthesised at the assumed rate
    /// (`Raw:` lines, a CSV without a time column, `x,y,z` dumps); `None` before the format is
    /// known. A live caller may then time the samples by their arrival instead.
    pub fn has_timestamps(&self) -> Option<bool> {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => {
                s.parser.has_timestamps()
            }
            Input::Gzip(d) => d.get_ref().parser.has_timestamps(),
            Input::Poisoned => None,
        }
    }

    /// Whether the stream's `Raw:` lines were found to be calibrated values with decimals
    /// (m/s², °/s, µT, as `Adafruit_AHRS`'s `calibrated_orientation` prints them) and are read as
    /// such, not as `MotionCal`'s counts (the recording's warnings say so too).
    pub fn raw_lines_are_si(&self) -> bool {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => {
                s.parser.raw_lines_are_si()
            }
            Input::Gzip(d) => d.get_ref().parser.raw_lines_are_si(),
            Input::Poisoned => false,
        }
    }

    /// Lines seen so far (of the decompressed text).
    pub fn lines_seen(&self) -> u64 {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => s.parser.line_no,
            Input::Gzip(d) => d.get_ref().parser.line_no,
            Input::Poisoned => 0,
        }
    }

    /// Compressed or plain bytes fed so far.
    pub fn bytes_fed(&self) -> u64 {
        self.bytes_in
    }

    /// Make the samples moved out by [`StreamParser::take_samples`] from now on still count in
    /// the recording's timing, sample-and-hold analysis and sensors, and in
    /// [`StreamParser::into_summary`], in bounded memory: a file can be streamed sample by
    /// sample and end with the same [`Recording`] metadata and [`super::Summary`] as
    /// [`super::parse_bytes`] gives. Without it (live streams, which run for hours) the final
    /// recording describes only the samples not taken.
    pub fn analyse_taken_samples(&mut self) {
        if let Some(sink) = self.sink_mut() {
            sink.parser.analyse_taken = true;
        }
    }

    /// Do not gather the per-sensor statistics of the summary (minimum, maximum and mean of
    /// each axis): [`StreamParser::into_summary`] then reports none, everything else (the
    /// recording, its timing, sample-and-hold analysis and warnings) is unchanged. For a caller
    /// that streams a file for its samples and never shows the summary (`imulab fuse`): the
    /// statistics are about a third of the analysis of a taken sample.
    pub fn skip_statistics(&mut self) {
        if let Some(sink) = self.sink_mut() {
            sink.parser.skip_statistics();
        }
    }

    /// With [`StreamParser::analyse_taken_samples`]: the sensors the recording will report
    /// ([`Recording::sensors`]) once no later sample can change them (every sensor of the
    /// format's header or protocol showed in a sample taken so far); `None` until then. A
    /// sensor column that stays empty keeps it `None` to the end.
    pub fn settled_sensors(&self) -> Option<super::Sensors> {
        match &self.input {
            Input::Sniffing(_, s) | Input::Plain(s) | Input::GzipFailed(s, _) => {
                s.parser.settled_sensors()
            }
            Input::Gzip(d) => d.get_ref().parser.settled_sensors(),
            Input::Poisoned => None,
        }
    }

    /// Flush the last line, decide what is still open, and assemble the recording.
    pub fn into_recording(self) -> Result<Recording, ParseError> {
        self.finish().map(|(recording, _)| recording)
    }

    /// [`StreamParser::into_recording`] and the summary `imulab info` prints, over every
    /// sample: with [`StreamParser::analyse_taken_samples`], those taken too (the recording
    /// holds only the others).
    pub fn into_summary(self) -> Result<(Recording, super::Summary), ParseError> {
        let (recording, totals) = self.finish()?;
        let summary = analysis::summary_streamed(&recording, &totals);
        Ok((recording, summary))
    }

    fn finish(self) -> Result<(Recording, analysis::Totals), ParseError> {
        let compressed = self.compressed;
        let (mut sink, gzip_problem) = match self.input {
            Input::Sniffing(head, mut sink) => {
                // Fewer than two bytes in all.
                sink.push_bytes(&head);
                (sink, None)
            }
            Input::Plain(sink) => (sink, None),
            Input::Gzip(mut dec) => {
                let problem = dec.try_finish().err().map(|e| e.to_string());
                let sink = std::mem::replace(dec.get_mut(), LineSink::new(ParseOptions::default()));
                (Box::new(sink), problem)
            }
            Input::GzipFailed(sink, msg) => (sink, Some(msg)),
            Input::Poisoned => return Err(ParseError::Empty),
        };
        if let Some(msg) = gzip_problem {
            let bytes = sink.bytes_out;
            if bytes == 0 {
                return Err(ParseError::Gzip { message: msg });
            }
            let line = sink.parser.line_no + 1;
            sink.parser.warnings.push(
                Kind::Truncated,
                format!(
                    "gzip stream is truncated or corrupt ({msg}) after {bytes} decompressed \
                     bytes (line {line}); the data before it is kept"
                ),
            );
        }
        sink.flush_last();
        let parsed = sink.parser.finish()?;
        Ok(analysis::assemble(parsed, compressed))
    }
}
