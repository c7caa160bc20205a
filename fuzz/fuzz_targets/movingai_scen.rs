//! Any bytes fed to the scenario parser give scenarios or an error, never a panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = ferrobot_core::movingai::parse_scenarios(text, std::path::Path::new("fuzz.scen"));
    }
});
