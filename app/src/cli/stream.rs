//! Reading a recording a chunk at a time for the commands that stream it (`imulab fuse`,
//! `imulab info`): memory stays bounded whatever the file's length, and the samples, the
//! warnings and the summary are the same as [`crate::platform::read_and_parse`] gives for the
//! whole file (the core's parser analyses the samples as they are taken,
//! [`imulab_core::formats::StreamParser::analyse_taken_samples`]).

use std::io::Read as _;
use std::path::Path;

use imulab_core::formats::{ImuSample, Recording, Sensors, Summary};

use crate::loader::{Parser, READ_CHUNK_BYTES};

/// A recording file being read and parsed chunk by chunk.
pub struct FileStream {
    file: std::fs::File,
    parser: Parser,
    chunk: Vec<u8>,
    at_end: bool,
    path_text: String,
}

impl FileStream {
    /// Open `path`. This and [`FileStream::next_samples`] give errors as the commands print
    /// them (`FILE: cannot open FILE: …`, as for a file read whole); those of
    /// [`FileStream::finish`] are the parser's, without the file name.
    pub fn open(path: &Path) -> Result<Self, String> {
        let file = std::fs::File::open(path)
            .map_err(|e| format!("{0}: cannot open {0}: {e}", path.display()))?;
        Ok(Self {
            file,
            parser: Parser::streaming(),
            chunk: vec![0_u8; READ_CHUNK_BYTES],
            at_end: false,
            path_text: path.display().to_string(),
        })
    }

    /// The same stream without the summary's per-sensor statistics
    /// ([`imulab_core::formats::StreamParser::skip_statistics`]): for a command that never
    /// prints the summary of [`FileStream::finish`].
    #[must_use]
    pub fn without_statistics(mut self) -> Self {
        self.parser.skip_statistics();
        self
    }

    /// Whether the whole file has been read (or the parser gave up on it: nothing after that
    /// point can change the outcome).
    pub fn at_end(&self) -> bool {
        self.at_end
    }

    /// Read and parse the next chunk; the samples it completed, in file order (none at the
    /// end, or while a header or the units are still being worked out).
    pub fn next_samples(&mut self) -> Result<Vec<ImuSample>, String> {
        if self.at_end {
            return Ok(Vec::new());
        }
        let n = self
            .file
            .read(&mut self.chunk)
            .map_err(|e| format!("{0}: cannot read {0}: {e}", self.path_text))?;
        if n == 0 {
            self.at_end = true;
        } else {
            self.parser.feed(self.chunk.get(..n).unwrap_or_default());
            if self.parser.gave_up() {
                self.at_end = true;
            }
        }
        Ok(self.parser.take_samples())
    }

    /// See [`imulab_core::formats::StreamParser::settled_sensors`].
    pub fn settled_sensors(&self) -> Option<Sensors> {
        self.parser.settled_sensors()
    }

    /// Finish the parse: the recording (its samples are those not taken yet: the last line's,
    /// or all of them for an orientation-only file) and the summary of every sample.
    pub fn finish(self) -> Result<(Recording, Summary), String> {
        self.parser.finish_summary()
    }
}
