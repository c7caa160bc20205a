//! Any bytes fed to the MovingAI map and ASCII parsers give a map or an error, never a panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = ferrobot_core::movingai::parse_map(text, std::path::Path::new("fuzz.map"));
        let _ = ferrobot_core::GridMap::from_ascii(text);
    }
});
