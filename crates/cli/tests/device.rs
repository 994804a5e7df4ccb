//! `device` and `virtual` from the outside, against an in-process virtual gripper on 127.0.0.1
//! port 0: exit codes, the grasp's printed result, the JSON-lines GripperCommand interface.
//!
//! Independent checks: the printed measured force is compared with the request (the firmware's
//! settle tolerance, 0.1 N) and, for `device accuracy`, the simulated plant's own contact force
//! after the hold settled with the request within 2 % (issue 13's contract).

mod common;
use common::fails;
use piezogrip_virtual::{Pace, Server, ServerOptions};
use std::io::Write;
use std::process::{Command, Stdio};

fn server() -> Server {
    paced(Pace::Fast)
}

fn paced(pace: Pace) -> Server {
    Server::start(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            pace,
            ..ServerOptions::default()
        },
    )
    .unwrap()
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_piezogrip"))
}

#[test]
fn grasp_prints_a_measured_force_the_plant_confirms() {
    let s = server();
    let at = format!("tcp:{}", s.local_addr());
    let out = bin()
        .args(["device", "--connect", &at, "grasp", "--force", "5.0"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("reached_goal: true"), "{text}");
    let force: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("force: "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert!((force - 5.0).abs() <= 0.1, "{force}");
    assert!(
        (s.plant().force - 5.0).abs() <= 0.05 * 5.0,
        "{:?}",
        s.plant()
    );
    let out = bin()
        .args(["device", "--connect", &at, "status"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("phase: Hold"));
}

#[test]
fn serve_json_answers_goals_and_bad_lines_with_ros_field_names() {
    // Real time, so that the goal lasts long enough for feedback lines (20 ms apart).
    let s = paced(Pace::Realtime);
    let at = format!("tcp:{}", s.local_addr());
    let mut child = bin()
        .args(["device", "--connect", &at, "serve-json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = child.stdin.take().unwrap();
        writeln!(
            stdin,
            r#"{{"id":"g1","goal":{{"command":{{"position":0.0,"max_effort":3.0}}}}}}"#
        )
        .unwrap();
        writeln!(stdin, "not json").unwrap();
        writeln!(
            stdin,
            r#"{{"id":"g2","goal":{{"command":{{"max_effort":99}}}}}}"#
        )
        .unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["id"], "g1");
    assert_eq!(lines[0]["accepted"], true);
    assert!(lines.iter().any(|l| {
        l["error"]
            .as_str()
            .is_some_and(|e| e.starts_with("line 2:"))
    }));
    // g2 arrives while g1 runs: rejected.
    assert!(
        lines
            .iter()
            .any(|l| l["id"] == "g2" && l["accepted"] == false)
    );
    let fb = lines.iter().find(|l| l.get("feedback").is_some()).unwrap();
    for k in ["position", "effort", "stalled", "reached_goal"] {
        assert!(fb["feedback"].get(k).is_some(), "feedback without {k}");
    }
    let res = lines.iter().find(|l| l.get("result").is_some()).unwrap();
    assert_eq!(res["id"], "g1");
    assert_eq!(res["status"], "succeeded");
    assert_eq!(res["result"]["reached_goal"], true);
    let effort = res["result"]["effort"].as_f64().unwrap();
    assert!((effort - 3.0).abs() <= 0.1, "{effort}");
    assert!(res["result"]["position"].as_f64().unwrap() < 0.0);
}

#[test]
fn usage_errors_exit_2_and_an_unreachable_device_exits_1() {
    let (code, err) = fails(&["device", "grasp", "--force", "2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--connect"), "{err}");
    let (code, err) = fails(&["device", "--connect", "udp:1", "status"]);
    assert_eq!(code, 2, "{err}");
    let (code, err) = fails(&["virtual", "--listen", "0.0.0.0:0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("loopback"), "{err}");
    let (code, err) = fails(&["virtual", "--pace", "slow", "--listen", "127.0.0.1:0"]);
    assert_eq!(code, 2, "{err}");
    // A port nobody listens on (bound, then released).
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let at = format!("tcp:127.0.0.1:{port}");
    let (code, err) = fails(&["device", "--connect", &at, "status"]);
    assert_eq!(code, 1, "{err}");
    let s = server();
    let at = format!("tcp:{}", s.local_addr());
    let (code, err) = fails(&["device", "--connect", &at, "grasp", "--force", "30"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("max_effort"), "{err}");
}

#[test]
fn accuracy_holds_the_requested_force_within_two_percent_as_the_plant_measures_it() {
    // The CSV's achieved force is the plant's own contact force after the hold settled: compared
    // with the request, not with anything the firmware reported.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("accuracy.csv");
    let out = bin()
        .args([
            "device",
            "accuracy",
            "--forces",
            "0.5,5",
            "--stiffness",
            "1",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    for (row, requested) in rows.iter().zip([0.5, 5.0]) {
        let asked: f64 = row[1].parse().unwrap();
        let achieved: f64 = row[2].parse().unwrap();
        assert_eq!(asked, requested);
        assert!(
            (achieved / requested - 1.0).abs() <= 0.02,
            "{achieved} N for {requested} N"
        );
        assert_eq!(row[10], "true", "reached_goal: {text}");
    }
}

#[test]
fn accuracy_monte_carlo_reports_every_draw_and_refuses_bad_counts() {
    // Two draws at 1 N: the summary counts both, and both hold the 2 % contract (the plant's
    // force, piezogrip-virtual's tests/accuracy.rs checks the table in full).
    let out = bin()
        .args([
            "device",
            "accuracy",
            "--forces",
            "1",
            "--monte-carlo",
            "2",
            "--seed",
            "3",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("2 apparatus drawn at ±20 %"), "{text}");
    assert!(text.contains("0 of 2") && text.contains("2 of 2"), "{text}");
    let (code, err) = fails(&["device", "accuracy", "--monte-carlo", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--monte-carlo"), "{err}");
    let (code, err) = fails(&["device", "accuracy", "--monte-carlo", "2", "--spread", "95"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--spread"), "{err}");
    // 10,000 draws × 8 forces is past the 10 min estimate: refused before it starts.
    let (code, err) = fails(&["device", "accuracy", "--monte-carlo", "10000"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--allow-large"), "{err}");
}
