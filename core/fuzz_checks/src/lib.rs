//! The checks behind imulab's cargo-fuzz targets (`core/fuzz/fuzz_targets/*.rs`), in a plain
//! crate so that the stable toolchain runs them too: `tests/replay.rs` feeds every committed
//! corpus input (`core/fuzz/corpus/<target>/`) and regression input
//! (`core/fuzz/regressions/<target>/`) through the same function the fuzzer calls.
//!
//! Each check takes the fuzzer's bytes, decodes them into a structured input with [`Input`]
//! (so the same bytes mean the same case everywhere), runs core on it and panics when core
//! breaks one of its promises: a panic inside core, or a wrong result (chunked parse differs
//! from the whole-file parse, a non-finite calibration, a non-unit quaternion, …). The message
//! says which promise.
//!
//! | target | function |
//! |---|---|
//! | `stream_chunks` | [`stream::stream_chunks`] |
//! | `line_protocol` | [`stream::line_protocol`] |
//! | `packet` | [`packet::packet`] |
//! | `convert_input` | [`convert::convert_input`] |
//! | `calib_fits` | [`calib::calib_fits`] |
//! | `filters` | [`filters::filters`] |

pub mod calib;
pub mod convert;
pub mod filters;
pub mod input;
pub mod packet;
pub mod stream;

pub use input::Input;

/// A check by target name, for the replay test and the fuzz targets.
pub type Check = fn(&[u8]);

/// Every target: its name (the directory under `core/fuzz/corpus/`) and its check.
pub const TARGETS: &[(&str, Check)] = &[
    ("stream_chunks", stream::stream_chunks),
    ("line_protocol", stream::line_protocol),
    ("packet", packet::packet),
    ("convert_input", convert::convert_input),
    ("calib_fits", calib::calib_fits),
    ("filters", filters::filters),
];

/// Inputs longer than this are cut (libFuzzer's default `-max_len` is 4096 too): keeps every
/// replayed case fast.
pub const MAX_INPUT_BYTES: usize = 4096;
