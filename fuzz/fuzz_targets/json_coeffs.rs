//! The `@file.json` coefficient reader: any bytes return; what reads is within the degree cap.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(tf) = piezogrip_lti::from_json(data) {
        assert!(tf.den().degree() <= piezogrip_lti::MAX_DEGREE);
        let _ = tf.poles();
    }
});
