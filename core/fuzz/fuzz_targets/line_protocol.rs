//! cargo-fuzz target `line_protocol`: runs [`imulab_fuzz_checks::stream::line_protocol`], which says what it checks
//! (the stable test `core/fuzz_checks/tests/replay.rs` runs the same check on the corpus).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| imulab_fuzz_checks::stream::line_protocol(data));
