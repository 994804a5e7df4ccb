//! Progress on standard error for long runs (issue 16, item 4): when standard error is not a
//! terminal, a line `WHAT: DONE/TOTAL after S s` every `PIEZOGRIP_PROGRESS_EVERY` seconds
//! (5 s by default), and the result on standard output unchanged.

mod common;

use std::process::Command;

/// The progress lines `what: n/total after …` of standard error, as (n, total).
fn progress_lines(stderr: &str, what: &str) -> Vec<(u64, u64)> {
    stderr
        .lines()
        .filter_map(|l| l.strip_prefix(&format!("{what}: ")))
        .filter_map(|rest| {
            let (counts, _) = rest.split_once(" after ")?;
            let (n, total) = counts.split_once('/')?;
            Some((n.parse().ok()?, total.parse().ok()?))
        })
        .collect()
}

#[test]
fn robust_tuning_reports_its_progress_and_its_answer() {
    let out = Command::new(env!("CARGO_BIN_EXE_piezogrip"))
        .args(["tune", "--robust", "300", "--format", "json"])
        .env("PIEZOGRIP_PROGRESS_EVERY", "0.05")
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert!(v["gain"].as_f64().is_some_and(|k| k > 0.0), "{v}");
    let lines = progress_lines(&stderr, "robust tuning");
    assert!(!lines.is_empty(), "no progress lines in: {stderr}");
    // Counts grow, every line has the same total: two searches × 270 ensemble draws × 300 members.
    assert!(lines.windows(2).all(|w| w[0].0 <= w[1].0), "{lines:?}");
    assert!(
        lines.iter().all(|&(_, total)| total == 2 * 270 * 300),
        "{lines:?}"
    );
    assert!(lines.last().unwrap().0 > 0, "{lines:?}");
}

#[test]
fn experiments_report_their_progress_and_their_table() {
    let out = Command::new(env!("CARGO_BIN_EXE_piezogrip"))
        .args(["experiments", "--format", "json"])
        .env("PIEZOGRIP_PROGRESS_EVERY", "0.05")
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert!(v.as_array().is_some_and(|a| a.len() > 10), "{v}");
    let lines = progress_lines(&stderr, "experiments");
    assert!(!lines.is_empty(), "no progress lines in: {stderr}");
    // Six groups of experiments, counted as they finish.
    assert!(lines.windows(2).all(|w| w[0].0 <= w[1].0), "{lines:?}");
    assert!(
        lines.iter().all(|&(n, total)| total == 6 && n <= 6),
        "{lines:?}"
    );
}

#[test]
fn a_long_rate_sensor_fit_reports_its_progress() {
    // A 2 kHz mode (ζ = 0.02) sampled at 1 MHz for 50 ms: 50,000 samples.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("break.csv");
    let mut csv = String::from("time (s),output (V)\n");
    let (w, s) = (
        2.0 * std::f64::consts::PI * 2000.0,
        0.02 * 2.0 * std::f64::consts::PI * 2000.0,
    );
    for k in 0..50_000 {
        let t = k as f64 * 1e-6;
        let tau = t - 1e-3;
        let y = if tau > 0.0 {
            0.5 * (-s * tau).exp() * (w * tau).sin()
        } else {
            0.0
        };
        // A deterministic dither in place of noise (±1 mV).
        let d = 1e-3 * ((k * 7919 % 2001) as f64 / 1000.0 - 1.0);
        csv.push_str(&format!("{t:.7},{:.7}\n", y + d));
    }
    std::fs::write(&path, csv).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_piezogrip"))
        .args(["identify", "rate-sensor", "--format", "json", "--data"])
        .arg(&path)
        .env("PIEZOGRIP_PROGRESS_EVERY", "0.05")
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let f = v["natural_frequency"]
        .as_f64()
        .expect("a natural frequency");
    assert!((f / w - 1.0).abs() < 0.01, "{f} rad/s against {w}");
    let lines = progress_lines(&stderr, "fitting the rate sensor");
    assert!(!lines.is_empty(), "no progress lines in: {stderr}");
    let total = lines[0].1;
    assert!(
        lines.iter().all(|&(n, t)| t == total && n <= t),
        "{lines:?}"
    );
}
