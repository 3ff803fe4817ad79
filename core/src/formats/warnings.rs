//! A bounded collector of warnings: the first few of each kind are kept in full, the rest are
//! only counted, so a file with a million bad lines cannot exhaust memory.

/// Kinds of warning, each capped separately (so a flood of bad numbers cannot hide a units
/// note).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Format and header notes (ignored columns, skipped text before the data).
    Format,
    /// How units were determined when it was not stated (inferences, unscaled data).
    Units,
    /// A field that is not a number.
    BadNumber,
    /// NaN or infinity in a field.
    NonFinite,
    /// A row with the wrong number of fields.
    ColumnCount,
    /// Time going backwards or repeating.
    Time,
    /// Text lines inside the data.
    TextLine,
    /// Lines longer than the line cap.
    LongLine,
    /// Timing: gaps and missing timestamps.
    Timing,
    /// The input ended early (truncated last line or gzip stream).
    Truncated,
    /// Text that does not decode (an unpaired UTF-16 surrogate, an odd UTF-16 byte count).
    Encoding,
}

const KINDS: usize = 11;

impl Kind {
    fn index(self) -> usize {
        self as usize
    }
    fn name(self) -> &'static str {
        match self {
            Self::Format => "format",
            Self::Units => "units",
            Self::BadNumber => "non-numeric field",
            Self::NonFinite => "NaN/inf field",
            Self::ColumnCount => "column count",
            Self::Time => "time order",
            Self::TextLine => "text line",
            Self::LongLine => "overlong line",
            Self::Timing => "timing",
            Self::Truncated => "truncated input",
            Self::Encoding => "text encoding",
        }
    }
}

/// The collector.
#[derive(Clone, Debug)]
pub(crate) struct Warnings {
    kept: Vec<String>,
    counts: [u64; KINDS],
    cap_per_kind: usize,
}

impl Warnings {
    pub(crate) fn new(cap_per_kind: usize) -> Self {
        Self {
            kept: Vec::new(),
            counts: [0; KINDS],
            cap_per_kind,
        }
    }

    /// Record a warning; the message is only built when it will be kept.
    pub(crate) fn push_with(&mut self, kind: Kind, message: impl FnOnce() -> String) {
        // Every kind has a counter (`KINDS` of them); `get_mut` rather than indexing.
        let Some(count) = self.counts.get_mut(kind.index()) else {
            return;
        };
        *count += 1;
        if *count <= self.cap_per_kind as u64 {
            self.kept.push(message());
        }
    }

    /// Record a warning with a ready message.
    pub(crate) fn push(&mut self, kind: Kind, message: String) {
        self.push_with(kind, || message);
    }

    /// Total number of warnings seen (kept or not).
    pub(crate) fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The kept messages plus one line per kind that overflowed its cap.
    pub(crate) fn into_messages(self) -> Vec<String> {
        let mut out = self.kept;
        for kind in [
            Kind::Format,
            Kind::Units,
            Kind::BadNumber,
            Kind::NonFinite,
            Kind::ColumnCount,
            Kind::Time,
            Kind::TextLine,
            Kind::LongLine,
            Kind::Timing,
            Kind::Truncated,
            Kind::Encoding,
        ] {
            let n = self.counts.get(kind.index()).copied().unwrap_or(0);
            if n > self.cap_per_kind as u64 {
                out.push(format!(
                    "... and {} more {} warnings ({} in all; only the first {} are listed)",
                    n - self.cap_per_kind as u64,
                    kind.name(),
                    n,
                    self.cap_per_kind
                ));
            }
        }
        out
    }
}

/// Show at most `max` characters of a (possibly binary) field, escaped.
pub(crate) fn snippet(bytes: &[u8], max: usize) -> String {
    let text = String::from_utf8_lossy(bytes.get(..max.saturating_mul(4)).unwrap_or(bytes));
    let mut s: String = text
        .chars()
        .take(max)
        .flat_map(char::escape_default)
        .collect();
    if text.chars().count() > max || bytes.len() > max.saturating_mul(4) {
        s.push('…');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_snippet_longer_than_its_cap_is_cut_with_an_ellipsis() {
        assert_eq!(snippet(b"abc", 3), "abc");
        assert_eq!(snippet(b"ab", 3), "ab");
        assert_eq!(snippet(b"abcdef", 3), "abc\u{2026}");
        assert_eq!(
            snippet("µµµµ".as_bytes(), 3),
            "\\u{b5}\\u{b5}\\u{b5}\u{2026}"
        );
        assert_eq!(snippet(b"a\x01", 3), "a\\u{1}");
    }
}
