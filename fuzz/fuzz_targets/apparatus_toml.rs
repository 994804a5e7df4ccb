//! The apparatus TOML (`piezogrip_plant::Apparatus::from_toml_str`): any text returns.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = piezogrip_plant::Apparatus::from_toml_str(text);
    }
});
