//! cargo-fuzz target `convert_input`: runs [`imulab_fuzz_checks::convert::convert_input`], which says what it checks
//! (the stable test `core/fuzz_checks/tests/replay.rs` runs the same check on the corpus).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| imulab_fuzz_checks::convert::convert_input(data));
