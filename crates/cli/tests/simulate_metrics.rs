//! Issues 10 and 16: `simulate` says when its step metrics mean nothing — in the text and in the
//! JSON — and refuses a dwell too short for the DC response with the flag and its minimum.

mod common;
use common::{fails, json, run};

fn apparatus_with(edits: &[(&str, &str)], name: &str) -> std::path::PathBuf {
    let out = run(&["apparatus"]);
    assert!(out.status.success());
    let mut text = String::from_utf8(out.stdout).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let path = std::env::temp_dir().join(format!("piezogrip-{}-{name}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_limit_cycle_says_not_settled() {
    // [object] stiffness = 3000 (its first `stiffness =` after [object]) and [gearbox]
    // backlash = 0.4, as the user wrote them.
    let p = apparatus_with(
        &[
            ("stiffness = 935.34", "stiffness = 3000.0"),
            ("backlash = 0.2", "backlash = 0.4"),
        ],
        "limit-cycle",
    );
    let args = [
        "simulate",
        "--scenario",
        "impact",
        "--rate-gain",
        "0",
        "--apparatus",
        p.to_str().unwrap(),
    ];
    let out = run(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("not settled (limit cycle"), "{text}");
    assert!(text.contains("p-p at"), "{text}");
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let v = json(&a);
    let s = &v["summary"];
    assert_eq!(s["settled"], false, "{s}");
    assert_eq!(s["status"], "not_settled", "{s}");
    assert!(s["settling_time"].is_null(), "{s}");
    assert!(
        s["oscillation"]["peak_to_peak"].as_f64().unwrap() > 5.0,
        "{s}"
    );
    std::fs::remove_file(p).ok();
}

#[test]
fn an_object_never_touched_says_no_contact() {
    let p = apparatus_with(
        &[("stiffness = 935.34", "stiffness = 8000.0")],
        "no-contact",
    );
    let out = run(&[
        "simulate",
        "--scenario",
        "impact",
        "--apparatus",
        p.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("no contact"), "{text}");
    assert!(!text.contains("settling time     0.0000 ms"), "{text}");
    std::fs::remove_file(p).ok();
}

#[test]
fn a_short_dwell_is_a_usage_error() {
    let (code, err) = fails(&["simulate", "--scenario", "dc-response", "--t-end", "1e-5"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--t-end") && err.contains("at least 0.0005"),
        "{err}"
    );
}
