//! The reference-profile CSV (`piezogrip_plant::reference::Reference::from_csv`): any text
//! returns, and a profile that reads can be evaluated anywhere.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(r) = piezogrip_plant::reference::Reference::from_csv(text)
    {
        for t in [-1.0, 0.0, 0.5, 1e9] {
            let _ = r.value(t);
        }
    }
});
