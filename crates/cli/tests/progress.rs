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
