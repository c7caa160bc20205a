//! libFuzzer driver for [`ferrobot_fuzz_targets::ros_map_yaml`]: any bytes give a value or an error,
//! never a panic or an unbounded allocation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| ferrobot_fuzz_targets::ros_map_yaml(data));
