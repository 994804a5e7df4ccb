//! `virtual --gripper FILE` serves the file's firmware configuration, not the defaults.
//!
//! Independent check: the approach timeout's documented meaning. The jaws start 50 mm from the
//! object, which an approach at duty 0.3 covers in seconds (8 mm take about 0.68 s): with the
//! file's `approach_timeout = 0.1` the grasp must end Stopped without reaching its goal, where
//! the firmware's default 5 s would reach it.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const ME: &str = env!("CARGO_BIN_EXE_piezogrip");

#[test]
fn the_files_approach_timeout_reaches_the_virtual_grippers_device() {
    let dir = tempfile::tempdir().unwrap();
    let file = common::init(dir.path());
    common::edit(&file, "approach_timeout = 5.0", "approach_timeout = 0.1");
    let mut server = Command::new(ME)
        .args(["--gripper", file.to_str().unwrap(), "virtual"])
        .args(["--listen", "127.0.0.1:0", "--pace", "fast", "--gap", "0.05"])
        .args(["--duration", "30"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = BufReader::new(server.stderr.take().unwrap());
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in err.lines().map_while(Result::ok) {
            if let Some((_, rest)) = line.split_once("listening on ") {
                let _ = tx.send(rest.split_whitespace().next().unwrap_or("").to_string());
            }
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("no address");
    let out = Command::new(ME)
        .args(["device", "--connect", &format!("tcp:{addr}"), "grasp"])
        .args(["--force", "2"])
        .output()
        .unwrap();
    let _ = server.kill();
    let _ = server.wait();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("reached_goal: false"), "{text}");
    assert!(text.contains("phase: Stopped"), "{text}");
}

/// `device accuracy --gripper FILE` runs the file's firmware configuration in its in-process
/// devices; a grasp that did not reach its goal has no error or overshoot (not a number).
#[test]
fn device_accuracy_runs_the_files_firmware_and_gives_no_error_for_a_goal_not_reached() {
    let dir = tempfile::tempdir().unwrap();
    let file = common::init(dir.path());
    let csv = dir.path().join("acc.csv");
    let args = |f: &str| {
        vec![
            "--gripper".to_string(),
            f.to_string(),
            "device".into(),
            "accuracy".into(),
            "--forces".into(),
            "2".into(),
            "--stiffness".into(),
            "1".into(),
            "--csv".into(),
            csv.to_str().unwrap().into(),
            "--force".into(),
        ]
    };
    let row = |a: &[String]| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        common::stdout(&a);
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let cells: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        move |name: &str| cells[header.iter().position(|h| h == name).unwrap()].clone()
    };
    // The 8 mm approach at duty 0.3 takes about 0.68 s: reached with the file as written …
    let written = row(&args(file.to_str().unwrap()));
    assert_eq!(written("reached_goal"), "true");
    let err: f64 = written("error_percent").parse().unwrap();
    assert!(err.abs() <= 2.0, "{err}");
    // … and given up after the file's 0.1 s approach timeout.
    common::edit(&file, "approach_timeout = 5.0", "approach_timeout = 0.1");
    let timed_out = row(&args(file.to_str().unwrap()));
    assert_eq!(timed_out("reached_goal"), "false");
    assert_eq!(timed_out("error_percent"), "");
    assert_eq!(timed_out("overshoot_percent"), "");
    assert_eq!(timed_out("time_to_contact_s"), "");
}

/// `device accuracy --gripper FILE` honours the file's `[controller.output]` limit: 3 V over the
/// 15 V full scale caps the approach's 0.3·15 = 4.5 V at 3 V (duty 0.2 instead of 0.3), so the
/// jaws close about 1.5 times slower and the 8 mm approach takes about 1.5 times as long (a
/// motor's speed is proportional to its voltage past its 10 ms time constant). Before the
/// device link carried the output stage, the limit was the thesis's 15 V whatever the file said.
#[test]
fn device_accuracy_honours_the_files_output_limit() {
    let dir = tempfile::tempdir().unwrap();
    let file = common::init(dir.path());
    let csv = dir.path().join("acc.csv");
    let contact = || {
        common::stdout(&[
            "--gripper",
            file.to_str().unwrap(),
            "device",
            "accuracy",
            "--forces",
            "2",
            "--stiffness",
            "1",
            "--csv",
            csv.to_str().unwrap(),
            "--force",
        ]);
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let cells: Vec<&str> = lines.next().unwrap().split(',').collect();
        let at = header
            .iter()
            .position(|h| *h == "time_to_contact_s")
            .unwrap();
        cells[at].parse::<f64>().unwrap()
    };
    let full = contact();
    common::edit(&file, "\nlimit = 15.0", "\nlimit = 3.0");
    let limited = contact();
    let ratio = limited / full;
    assert!(
        (1.3..=1.7).contains(&ratio),
        "time to contact {limited} s at 3 V against {full} s at 15 V: ratio {ratio}"
    );
}
