//! `step`, `margins`, `rlocus` and `reproduce` from the outside: formats, exit codes, errors.
//!
//! Reference values are independent of this code: the proportional loop's critical gain
//! 1192.352973515 was found with scipy's `brentq` on the largest real part of `numpy.roots` of
//! `s(s+100)(s+50)(s+15) + 830 K (s+5.2)`; the step metrics at K = 300 are python-control
//! 0.10.2's `step_info` on a 300,001-point grid over 0–3 s (rise 0.0370, overshoot 12.1655 %).

mod common;
use common::{fails, json, run};

#[test]
fn step_json_has_the_documented_fields() {
    let v = json(&[
        "step",
        "--gain",
        "300",
        "--rate-gain",
        "0",
        "--format",
        "json",
    ]);
    assert_eq!(v["stable"], true);
    let info = &v["step_info"];
    for key in [
        "rise_time",
        "settling_time",
        "settling_min",
        "settling_max",
        "overshoot",
        "undershoot",
        "peak",
        "peak_time",
        "steady_state_value",
    ] {
        assert!(info[key].is_number(), "missing {key}");
    }
    assert!((info["rise_time"].as_f64().unwrap() - 0.0370).abs() < 1e-4);
    assert!((info["overshoot"].as_f64().unwrap() - 12.1655).abs() < 1e-3);
    assert_eq!(v["poles"].as_array().unwrap().len(), 4);
    assert!(v["dominant"]["damping_ratio"].as_f64().unwrap() > 0.3);
}

#[test]
fn step_csv_is_a_time_series() {
    let out = run(&[
        "step",
        "--gain",
        "300",
        "--rate-gain",
        "25",
        "--t-end",
        "1",
        "--dt",
        "0.001",
        "--format",
        "csv",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,output"));
    assert_eq!(lines.count(), 1001);
}

#[test]
fn margins_critical_gain_matches_independent_root_scan() {
    let v = json(&[
        "margins",
        "--gain",
        "300",
        "--rate-gain",
        "0",
        "--format",
        "json",
    ]);
    let kc = v["critical_gain"].as_f64().unwrap();
    assert!((kc - 1192.352973515).abs() < 1e-6, "{kc}");
    // The loop gain scales with K, so K·GM is the same critical gain.
    let gm = v["gain_margin"].as_f64().unwrap();
    assert!((300.0 * gm - kc).abs() < 1e-6 * kc);
    assert!(v["routh"]["sign_changes"].as_u64() == Some(0));
    assert!(v["critical_frequency"].as_f64().unwrap() > 80.0);
}

#[test]
fn rlocus_csv_has_a_row_per_gain_and_branch() {
    let out = run(&[
        "rlocus",
        "--rate-gain",
        "0",
        "--gains",
        "0:1000:11",
        "--format",
        "csv",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // ℓ = 0: the proportional loop has four poles.
    assert_eq!(text.lines().count(), 1 + 11 * 4);
}

#[test]
fn reproduce_lists_every_claim_with_a_verdict() {
    let v = json(&["reproduce", "--format", "json"]);
    let claims = v["claims"].as_array().unwrap();
    assert!(claims.len() >= 30);
    for id in [
        "critical_gain",
        "test1.p.overshoot",
        "test2.pd.rise",
        "zeta.sensitivity_ratio",
        "abstract.rise_improvement",
    ] {
        assert!(claims.iter().any(|c| c["id"] == id), "missing {id}");
    }
    let kc = claims.iter().find(|c| c["id"] == "critical_gain").unwrap();
    assert_eq!(kc["verdict"], "not_reproduced");
    let cal = json(&["reproduce", "--calibrate", "--format", "json"]);
    let kc = cal["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "critical_gain")
        .unwrap();
    assert!((kc["model"]["value"].as_f64().unwrap() - 500.0).abs() < 1e-6);
}

#[test]
fn bad_input_is_a_usage_error() {
    for args in [
        vec![
            "step",
            "--gain",
            "300",
            "--rate-gain",
            "0",
            "--plant",
            "830*(s+5.2",
        ],
        vec![
            "step",
            "--gain",
            "300",
            "--rate-gain",
            "0",
            "--plant",
            "s^2/(s+1)",
        ],
        vec![
            "step",
            "--gain",
            "300",
            "--rate-gain",
            "0",
            "--plant",
            "1/(s-s)",
        ],
        vec!["step", "--gain", "nan", "--rate-gain", "0"],
        vec!["step", "--gain", "300", "--rate-gain", "0", "--dt", "-1"],
        vec!["step", "--gain", "300", "--rate-gain", "0", "--t-end", "0"],
        vec!["rlocus", "--gains", "0:10"],
        vec!["step", "--gain"],
        vec!["frobnicate"],
    ] {
        let (code, err) = fails(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.lines().filter(|l| !l.trim().is_empty()).count() >= 1);
    }
}

#[test]
fn an_unstable_loop_is_a_failure() {
    let (code, err) = fails(&["step", "--gain", "2000", "--rate-gain", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("unstable"), "{err}");
}

#[test]
fn out_is_atomic_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.json");
    let p = path.to_str().unwrap();
    assert!(
        run(&[
            "step",
            "--gain",
            "300",
            "--rate-gain",
            "0",
            "--format",
            "json",
            "--out",
            p
        ])
        .status
        .success()
    );
    let first = std::fs::read(&path).unwrap();
    let (code, err) = fails(&[
        "step",
        "--gain",
        "500",
        "--rate-gain",
        "0",
        "--format",
        "json",
        "--out",
        p,
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        std::fs::read(&path).unwrap(),
        first,
        "the existing file is untouched"
    );
    assert!(
        run(&[
            "step",
            "--gain",
            "500",
            "--rate-gain",
            "0",
            "--format",
            "json",
            "--out",
            p,
            "--force"
        ])
        .status
        .success()
    );
    assert_ne!(std::fs::read(&path).unwrap(), first);
    // No temporary files are left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let (code, _) = fails(&[
        "step",
        "--gain",
        "300",
        "--rate-gain",
        "0",
        "--out",
        "/nonexistent-dir/x.json",
    ]);
    assert_eq!(code, 2);
}

#[test]
fn fitted_model_file_is_accepted_as_plant() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fit.json");
    std::fs::write(
        &path,
        r#"{"num": [830, 4316], "den": [1, 165, 7250, 75000, 0]}"#,
    )
    .unwrap();
    let arg = format!("@{}", path.display());
    let a = json(&[
        "step",
        "--gain",
        "300",
        "--rate-gain",
        "0",
        "--plant",
        &arg,
        "--format",
        "json",
    ]);
    let b = json(&[
        "step",
        "--gain",
        "300",
        "--rate-gain",
        "0",
        "--format",
        "json",
    ]);
    assert_eq!(a["step_info"], b["step_info"]);
}

#[test]
fn rlocus_reports_only_features_inside_the_gain_range() {
    // With ℓ = 25 the locus has a breakaway at K ≈ 1.2e20 far outside any sensible range; only
    // the points the asked gains reach are listed.
    let v = common::json(&[
        "rlocus",
        "--rate-gain",
        "25",
        "--gains",
        "0:2000:401",
        "--format",
        "json",
    ]);
    let f = &v["features"];
    for b in f["breakaway"].as_array().unwrap() {
        let k = b["gain"].as_f64().unwrap();
        assert!((0.0..=2000.0).contains(&k), "breakaway at K = {k}");
    }
    for c in f["axis_crossings"].as_array().unwrap() {
        let k = c["gain"].as_f64().unwrap();
        assert!((0.0..=2000.0).contains(&k), "crossing at K = {k}");
    }
    // The ℓ = 0 locus of eq. (3) crosses the jω axis at the critical gain 1192.4 (Routh), inside
    // 0..2000 and so listed; outside 0..1000 and so not.
    let v = common::json(&[
        "rlocus",
        "--rate-gain",
        "0",
        "--gains",
        "0:2000:401",
        "--format",
        "json",
    ]);
    assert!(
        v["features"]["axis_crossings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| { (c["gain"].as_f64().unwrap() - 1192.35).abs() < 0.5 })
    );
    let v = common::json(&[
        "rlocus",
        "--rate-gain",
        "0",
        "--gains",
        "0:1000:201",
        "--format",
        "json",
    ]);
    assert!(
        v["features"]["axis_crossings"]
            .as_array()
            .unwrap()
            .is_empty()
    );
}

#[test]
fn rlocus_window_flags_need_a_plot_and_a_range() {
    let (code, err) = common::fails(&["rlocus", "--xlim", "-200:20"]);
    assert_eq!(code, 2, "{err}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("l.svg");
    let (code, err) =
        common::fails(&["rlocus", "--xlim", "20:-200", "--plot", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    let o = common::run(&[
        "rlocus",
        "--rate-gain",
        "25",
        "--xlim",
        "-200:20",
        "--ylim",
        "-150:150",
        "--plot",
        p.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&p).unwrap().contains("<svg"));
}
