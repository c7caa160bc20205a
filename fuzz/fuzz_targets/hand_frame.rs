//! libFuzzer driver for [`ferrobot_fuzz_targets::hand_frame`]: any bytes are a hand frame or
//! an error, never a panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| ferrobot_fuzz_targets::hand_frame(data));
