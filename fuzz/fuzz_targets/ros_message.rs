//! libFuzzer driver for [`ferrobot_fuzz_targets::ros_message`]: any bytes decode to a ROS 2
//! message or an error, never a panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| ferrobot_fuzz_targets::ros_message(data));
