//! The wrong-baud diagnosis: the latest raw bytes kept, core's diagnosis over those since the
//! last line the parser understood.

// Bytes from any device reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use imulab_core::formats::{BaudDiagnosis, diagnose_baud};

use super::LivePipeline;

/// Raw bytes kept for the baud-rate diagnosis.
pub const BAUD_WINDOW_BYTES: usize = 2048;

/// Bytes with no understood line among them before [`LivePipeline::baud_diagnosis`] says
/// anything.
pub const BAUD_MIN_BYTES_WITHOUT_DATA: u64 = 256;

impl LivePipeline {
    pub(super) fn note_raw_bytes(&mut self, bytes: &[u8]) {
        let tail = bytes
            .len()
            .checked_sub(BAUD_WINDOW_BYTES)
            .and_then(|start| bytes.get(start..))
            .unwrap_or(bytes);
        while self.recent_bytes.len() + tail.len() > BAUD_WINDOW_BYTES {
            self.recent_bytes.pop_front();
        }
        self.recent_bytes.extend(tail.iter().copied());
    }

    /// Whether the latest bytes look like a wrong baud rate, read at `current_baud` (when
    /// known): core's [`diagnose_baud`] over the bytes received since the last line the parser
    /// understood (at most [`BAUD_WINDOW_BYTES`]), once there are
    /// [`BAUD_MIN_BYTES_WITHOUT_DATA`] of them; `None` when the stream reads fine.
    pub fn baud_diagnosis(&self, current_baud: Option<u32>) -> Option<BaudDiagnosis> {
        if self.bytes_since_understood < BAUD_MIN_BYTES_WITHOUT_DATA {
            return None;
        }
        let n = usize::try_from(self.bytes_since_understood)
            .unwrap_or(usize::MAX)
            .min(self.recent_bytes.len());
        let window: Vec<u8> = self
            .recent_bytes
            .iter()
            .skip(self.recent_bytes.len() - n)
            .copied()
            .collect();
        Some(diagnose_baud(&window, current_baud)).filter(BaudDiagnosis::is_mismatch)
    }
}
