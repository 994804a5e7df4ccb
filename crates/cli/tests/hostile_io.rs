//! Output and input files under hostile conditions (issue 16, classes 1, 3 and 4): targets that
//! are not regular files, symbolic links, planted temporary names, long names, parents that are
//! files, closed or full streams, and inputs that never end.

mod common;
use common::{fails, run};
use std::path::Path;

fn no_temporaries(dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n.starts_with(".piezogrip-"))
        .collect();
    assert!(left.is_empty(), "temporary files left behind: {left:?}");
}

#[test]
fn a_device_is_never_replaced() {
    // /dev/null must stay a character device even with --force (as root it used to become a
    // regular file).
    let (code, err) = fails(&["margins", "--gain", "300", "--out", "/dev/null", "--force"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    use std::os::unix::fs::FileTypeExt;
    let m = std::fs::metadata("/dev/null").unwrap();
    assert!(m.file_type().is_char_device());
}

#[test]
fn a_symlink_target_is_refused_and_its_target_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, b"precious").unwrap();
    let link = dir.path().join("out.txt");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    for force in [false, true] {
        let mut args = vec!["margins", "--gain", "300", "--out", link.to_str().unwrap()];
        if force {
            args.push("--force");
        }
        let (code, err) = fails(&args);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("symbolic link"), "{err}");
    }
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    // --plot through a link is refused the same way, and before anything is computed.
    let plot_link = dir.path().join("p.svg");
    std::os::unix::fs::symlink(&victim, &plot_link).unwrap();
    let (code, err) = fails(&[
        "step",
        "--gain",
        "300",
        "--plot",
        plot_link.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
}

#[test]
fn planted_symlinks_at_the_old_temporary_names_are_not_followed() {
    // The old writer used `.NAME.<pid>.tmp`; plant links at many such names: a writer with a
    // random O_EXCL name follows none of them.
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, b"precious").unwrap();
    for pid in 1..4000u32 {
        let planted = dir.path().join(format!(".x.txt.{pid}.tmp"));
        std::os::unix::fs::symlink(&victim, planted).unwrap();
    }
    let out = dir.path().join("x.txt");
    let o = run(&["margins", "--gain", "300", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert!(std::fs::read_to_string(&out).unwrap().contains("critical"));
}

#[test]
fn a_name_at_the_file_system_limit_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let name = "a".repeat(254);
    let out = dir.path().join(&name);
    let o = run(&["margins", "--gain", "300", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.is_file());
    no_temporaries(dir.path());
}

#[test]
fn a_parent_that_is_a_file_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("f");
    std::fs::write(&f, b"").unwrap();
    let target = f.join("x.txt");
    let (code, err) = fails(&[
        "margins",
        "--gain",
        "300",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("is not a folder"), "{err}");
    let missing = dir.path().join("nope").join("x.txt");
    let (code, err) = fails(&[
        "margins",
        "--gain",
        "300",
        "--out",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("does not exist"), "{err}");
}

#[test]
fn nothing_is_written_when_a_later_check_fails() {
    // A good --out with a bad --plot: neither file appears.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("trace.csv");
    let plot = dir.path().join("plot.bmp");
    let (code, err) = fails(&[
        "step",
        "--gain",
        "300",
        "--format",
        "csv",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!out.exists() && !plot.exists());
    // The same file for --out and --plot is refused.
    let same = dir.path().join("a.svg");
    let s = same.to_str().unwrap();
    let (code, err) = fails(&["step", "--gain", "300", "--out", s, "--plot", s]);
    assert_eq!(code, 2, "{err}");
    assert!(!same.exists());
    // figures into a folder whose parent is missing creates nothing.
    let deep = dir.path().join("a").join("b");
    let (code, _) = fails(&["figures", "--out", deep.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(!dir.path().join("a").exists());
    no_temporaries(dir.path());
}

#[test]
fn replaced_files_keep_their_permissions_and_new_ones_are_0644() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.txt");
    let s = out.to_str().unwrap();
    assert!(
        run(&["margins", "--gain", "300", "--out", s])
            .status
            .success()
    );
    let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o644);
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
    assert!(
        run(&["margins", "--gain", "300", "--out", s, "--force"])
            .status
            .success()
    );
    let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
}

#[test]
fn inputs_that_never_end_are_refused_at_once() {
    for args in [
        vec!["step", "--gain", "300", "--plant", "@/dev/zero"],
        vec!["step", "--gain", "300", "--plant", "@/dev/urandom"],
        vec!["apparatus", "--check", "/dev/zero"],
        vec![
            "identify",
            "plant",
            "--data",
            "/dev/zero",
            "--amplitude",
            "1",
        ],
        vec![
            "simulate",
            "--scenario",
            "force-step",
            "--apparatus",
            "/tmp",
        ],
    ] {
        let (code, err) = fails(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("regular file"), "{args:?}: {err}");
    }
}

#[test]
fn an_oversized_model_file_is_refused_with_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(2 << 20).unwrap();
    let arg = format!("@{}", big.display());
    let (code, err) = fails(&["step", "--gain", "300", "--plant", &arg]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("limit"), "{err}");
}

#[test]
fn closed_and_full_streams_are_failures_or_quiet_never_panics() {
    use std::process::{Command, Stdio};
    let bin = env!("CARGO_BIN_EXE_piezogrip");
    // Standard output closed before the command writes (`| true`): quiet, never 101.
    let mut child = Command::new(bin)
        .args(["reproduce"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let code = out.status.code().unwrap_or(-1);
    assert!(code == 0 || code == 1, "exit {code}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    // A full device: exit 1 with a message.
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    if let Ok(full) = full {
        let out = Command::new(bin)
            .args(["margins", "--gain", "300"])
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("standard output"), "{err}");
    }
}

#[test]
fn an_interrupted_write_leaves_no_temporary_file() {
    // SIGTERM at several moments of a long CSV export: whenever it lands (computing or
    // writing), no temporary file survives.
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("trace.csv");
    for delay_ms in [50u64, 150, 300, 600] {
        let _ = std::fs::remove_file(&out);
        let mut child = Command::new(env!("CARGO_BIN_EXE_piezogrip"))
            .args([
                "step",
                "--gain",
                "300",
                "--t-end",
                "20",
                "--dt",
                "0.00002",
                "--format",
                "csv",
                "--out",
                out.to_str().unwrap(),
            ])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let _ = child.wait();
        no_temporaries(dir.path());
    }
}

#[test]
fn long_expressions_are_shortened_in_errors() {
    let expr = format!("{}+", "s".repeat(100_000));
    let (code, err) = fails(&["step", "--gain", "300", "--plant", &expr]);
    assert_eq!(code, 2);
    assert!(err.len() < 400, "error of {} bytes", err.len());
}

#[test]
fn extreme_numbers_are_shown_short_and_negative_infinity_is_a_number() {
    let (code, err) = fails(&["margins", "--gain", "-inf"]);
    assert_eq!(code, 2);
    assert!(err.contains("--gain -inf"), "{err}");
    assert!(err.contains("finite"), "{err}");
}

#[test]
fn messages_name_what_the_user_typed() {
    // Each: the arguments, and what the one-line message must contain.
    let cases: &[(&[&str], &str)] = &[
        (&["step", "--gain", "300", "--t-end", "-1"], "--t-end -1"),
        (&["step", "--gain", "300", "--dt", "0"], "--dt 0"),
        (
            &["tune", "--robust", "10", "--spread", "100"],
            "--spread 100: expected a spread in [0, 90] %",
        ),
        (
            &["tune", "--robust", "10", "--confidence", "0"],
            "--confidence 0",
        ),
        (
            &["simulate", "--scenario", "grasp", "--volts", "3"],
            "--volts applies to --scenario open-loop-step only",
        ),
        (
            &["simulate", "--scenario", "grasp", "--ramp", "3"],
            "--ramp applies to --scenario force-step only",
        ),
        (
            &["simulate", "--scenario", "grasp", "--setpoint", "1"],
            "--setpoint applies",
        ),
        (
            &["simulate", "--scenario", "impact", "--target", "1"],
            "--target applies to --scenario grasp or lift or pull only",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "force-step",
                "--controller",
                "digital",
                "--sample-rate",
                "3000",
            ],
            "--sample-rate 3000",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "force-step",
                "--controller",
                "digital",
                "--sample-rate",
                "1e-320",
            ],
            "--sample-rate 1e-320",
        ),
        (
            &["margins", "--gain", "1e300", "--rate-gain", "nan"],
            "--rate-gain NaN",
        ),
    ];
    for (args, want) in cases {
        let (code, err) = fails(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err:?} lacks {want:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.len() < 300, "{args:?}: {err}");
    }
}

#[test]
fn a_low_sample_rate_runs_with_the_derivative_filter_lowered() {
    // 100 Hz used to fail with "derivative_lowpass = 100 is above its maximum 50".
    let o = run(&[
        "simulate",
        "--scenario",
        "grasp",
        "--sample-rate",
        "100",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn heavy_runs_are_refused_with_their_cost_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let cases: Vec<Vec<&str>> = vec![
        vec!["simulate", "--scenario", "force-step", "--t-end", "10000"],
        vec!["simulate", "--scenario", "dc-response", "--t-end", "1000"],
        vec![
            "sweep",
            "--gain",
            "1:1000:10000",
            "--rate-gain",
            "0:80:10000",
            "--out",
            out.to_str().unwrap(),
        ],
    ];
    for args in &cases {
        let t0 = std::time::Instant::now();
        let (code, err) = fails(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("--allow-large") && err.contains("GiB"),
            "{err}"
        );
        // Refused from the estimate, not after trying: well under the run's own time.
        assert!(
            t0.elapsed().as_secs() < 20,
            "{args:?} took {:?}",
            t0.elapsed()
        );
    }
    assert!(!out.exists());
}

#[test]
fn figures_for_a_plant_without_them_names_what_is_missing_and_writes_the_rest() {
    // 1/(s−1) has one pole: Fig. 19's two-pole reading does not exist for it (it used to panic).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    let o = run(&[
        "figures",
        "--plant",
        "1/(s-1)",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("fig19") && err.contains("not available"),
        "{err}"
    );
    assert!(!out.join("fig19.svg").exists());
    assert!(out.join("fig20.svg").exists());
}
