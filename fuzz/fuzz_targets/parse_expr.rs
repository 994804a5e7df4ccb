//! The transfer-function expression parser: any UTF-8 text returns (no panic, no stack
//! overflow), and what parses is within the degree cap and poles can be asked for.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(tf) = piezogrip_lti::parse(text)
    {
        assert!(tf.num().degree() <= piezogrip_lti::MAX_DEGREE);
        assert!(tf.den().degree() <= piezogrip_lti::MAX_DEGREE);
        let _ = tf.poles();
        let _ = piezogrip_lti::StateSpace::from_tf(&tf);
    }
});
