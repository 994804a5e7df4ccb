//! The dashboard's query parsing (`params::Params`): any query string returns, and every
//! typed accessor returns an answer or a 4xx error.
#![no_main]
use libfuzzer_sys::fuzz_target;
use piezogrip_dashboard::params::{GAIN, Params, RATE_GAIN};

const ALLOWED: &[&str] = &["gain", "rate_gain", "loop", "plant", "rate_sensor", "t_end", "points"];

fuzz_target!(|data: &[u8]| {
    if let Ok(q) = std::str::from_utf8(data)
        && let Ok(p) = Params::parse(Some(q), ALLOWED)
    {
        let _ = p.gain("gain", Some(300.0));
        let _ = p.number("rate_gain", Some(25.0), &RATE_GAIN);
        let _ = p.number("t_end", None, &GAIN);
        let _ = p.loop_kind();
        let _ = p.models();
        let _ = p.force_loop();
    }
});
