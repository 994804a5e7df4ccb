//! The commands that learned to read `--gripper FILE` last (issue 11 item 2): `dashboard`
//! (served over a real socket), `apparatus` (the file's [apparatus]), `identify rate-sensor
//! --write` (R(s) into [model], the plant kept) and `simulate` (the sample rate from
//! [controller], a flag still overriding).

mod common;
use common::{edit, fails, init, json, run, stdout};
use std::io::{BufRead, Read, Write};
use std::path::Path;

/// A GET to 127.0.0.1:`port` over HTTP/1.0 (the server closes after the answer).
fn http_get(port: u16, path: &str) -> String {
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(std::time::Duration::from_secs(60)))
        .unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut body = String::new();
    s.read_to_string(&mut body).unwrap();
    body
}

/// Kills the served dashboard when the test ends, pass or fail.
struct Server(std::process::Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn dashboard_serves_the_gripper_file() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let plant = "1200*(s+4)/(s*(s+80)*(s+40)*(s+12))";
    edit(
        &p,
        "plant = \"830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))\"",
        &format!("plant = \"{plant}\""),
    );
    edit(&p, "gain = 300.0", "gain = 150.0");
    edit(
        &p,
        "source = \"thesis eq. (3) and eq. (4)\"",
        "source = \"measured on bench B-2\"",
    );
    edit(
        &p,
        "name = \"Rhino XR-1 gripper with TP 4010 gauge and PVDF film (thesis, Ch. II-III)\"",
        "name = \"Bench gripper B-2\"",
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_piezogrip"))
        .args(["--gripper", p.to_str().unwrap(), "dashboard", "--port", "0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = child.stdout.take().unwrap();
    let server = Server(child);
    let mut line = String::new();
    std::io::BufReader::new(out).read_line(&mut line).unwrap();
    assert!(line.contains("Bench gripper B-2"), "{line}");
    let port: u16 = line
        .rsplit("127.0.0.1:")
        .next()
        .and_then(|r| r.split('/').next())
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("no port in {line:?}"));
    let g = http_get(port, "/api/gripper");
    let body = &g[g.find("\r\n\r\n").unwrap() + 4..];
    let v: serde_json::Value = serde_json::from_str(body).unwrap();
    assert_eq!(v["name"], "Bench gripper B-2");
    assert_eq!(v["file"], p.to_str().unwrap());
    assert_eq!(v["gain"], 150.0);
    // The file's plant: poles at its factors 0, −12, −40, −80.
    let mut re: Vec<f64> = v["plant_poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_f64().unwrap())
        .collect();
    re.sort_by(f64::total_cmp);
    for (got, want) in re.iter().zip([-80.0, -40.0, -12.0, 0.0]) {
        assert!(
            (got - want).abs() < 1e-6 * f64::max(1.0, want.abs()),
            "{re:?}"
        );
    }
    let page = http_get(port, "/");
    let header = &page[page.find("<header>").unwrap()..page.find("</header>").unwrap()];
    assert!(header.contains("Bench gripper B-2"), "{header}");
    assert!(header.contains("gripper.toml"), "{header}");
    assert!(header.contains("measured on bench B-2"), "{header}");
    assert!(!header.contains("eq. (3)"), "{header}");
    drop(server);
    // A gripper the dashboard cannot serve (K above its slider's 100000) is refused before
    // binding, naming the field.
    edit(&p, "gain = 150.0", "gain = 200000.0");
    let (code, err) = fails(&["--gripper", p.to_str().unwrap(), "dashboard", "--port", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("gain") && err.contains("200000"), "{err}");
}

#[test]
fn apparatus_shows_and_checks_the_gripper_files_apparatus() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    edit(&p, "backlash = 0.2", "backlash = 0.4");
    let shown = stdout(&["--gripper", g, "apparatus"]);
    let default = stdout(&["apparatus"]);
    let table: toml::Table = toml::from_str(&shown).unwrap();
    let backlash = table["gearbox"]["backlash"].as_float().unwrap();
    assert_eq!(backlash, 0.4, "{shown}");
    let table: toml::Table = toml::from_str(&default).unwrap();
    assert_eq!(table["gearbox"]["backlash"].as_float().unwrap(), 0.2);
    // What it shows is an apparatus file the other commands read.
    let a = d.path().join("a.toml");
    std::fs::write(&a, &shown).unwrap();
    assert!(stdout(&["apparatus", "--check", a.to_str().unwrap()]).contains("valid"));
    // --check without a value checks the --gripper file; without --gripper it says what to give.
    assert!(stdout(&["--gripper", g, "apparatus", "--check"]).contains("valid"));
    let (code, err) = fails(&["apparatus", "--check"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--gripper"), "{err}");
}

/// A pencil-break record of R(s) = g s / (s² + 2ζω s + ω²) for a unit force-signal drop at t₀:
/// y = −(g/ω_d) e^{−ζω τ} sin(ω_d τ), τ = t − t₀, plus a small deterministic dither.
fn pencil_break(path: &Path, (w, z, g): (f64, f64, f64)) {
    let (t0, dt, n) = (1e-4, 1e-6, 4000);
    let wd = w * (1.0 - z * z).sqrt();
    let mut s = String::from("time_s,rate_V\n");
    let mut state: u64 = 12345;
    for i in 0..n {
        let t = i as f64 * dt;
        let tau = t - t0;
        let y = if tau > 0.0 {
            -(g / wd) * (-z * w * tau).exp() * (wd * tau).sin()
        } else {
            0.0
        };
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        s.push_str(&format!("{t:.7e},{:.9e}\n", y + 1e-3 * u));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn identify_rate_sensor_writes_r_into_the_model_keeping_the_plant() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    let record = d.path().join("break.csv");
    // Not eq. (4): ω = 30 krad/s, ζ = 0.2, g = 5·10⁵.
    let (w, z, gain) = (3.0e4, 0.2, 5.0e5);
    pencil_break(&record, (w, z, gain));
    let before = std::fs::read_to_string(&p).unwrap();
    let o = run(&[
        "--gripper",
        g,
        "identify",
        "rate-sensor",
        "--data",
        record.to_str().unwrap(),
        "--write",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after = std::fs::read_to_string(&p).unwrap();
    let line = |t: &str, key: &str| -> String {
        t.lines()
            .find(|l| l.starts_with(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("no {key}"))
            .to_string()
    };
    // The plant line is kept byte for byte; everything before [model] too.
    assert_eq!(line(&before, "plant"), line(&after, "plant"));
    let head = before.find("\n[model]").unwrap();
    assert_eq!(before[..head], after[..head]);
    // R(s) is the fitted one: its denominator s² + 2ζω s + ω² and gain within 1 %.
    let table: toml::Table = toml::from_str(&after).unwrap();
    let model = table["model"].as_table().unwrap();
    let r = piezogrip_lti::parse(model["rate_sensor"].as_str().unwrap()).unwrap();
    let den = r.den().descending();
    let num = r.num().descending();
    let (a2, a1, a0) = (den[0], den[1] / den[0], den[2] / den[0]);
    assert!((a0 - w * w).abs() < 0.01 * w * w, "{r}");
    assert!((a1 - 2.0 * z * w).abs() < 0.01 * 2.0 * z * w, "{r}");
    let lead = num.iter().find(|c| **c != 0.0).unwrap() / a2;
    assert!((lead - gain).abs() < 0.01 * gain, "{r}");
    let source = model["source"].as_str().unwrap();
    assert!(source.starts_with("thesis eq. (3) and eq. (4)"), "{source}");
    assert!(
        source.contains("R(s) identified from") && source.contains("break.csv"),
        "{source}"
    );
    let se = model["standard_errors"].as_table().unwrap();
    for k in [
        "rate_sensor_natural_frequency",
        "rate_sensor_damping_ratio",
        "rate_sensor_gain",
    ] {
        let v = se[k].as_float().unwrap();
        assert!(v.is_finite() && v > 0.0 && v < 0.01 * gain, "{k} = {v}");
    }
    // Every command now uses the fitted R(s): the margins match the same run given as flags.
    let flags = common::json(&[
        "margins",
        "--rate-sensor",
        model["rate_sensor"].as_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(
        common::json(&["--gripper", g, "margins", "--format", "json"]),
        flags
    );
}

/// The controller's output (`control`, V; the trace is written every 0.1 ms) changes only at
/// controller samples: the shortest time between changes is the controller's period.
fn shortest_drive_interval(csv: &str) -> f64 {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} column in {header:?}"))
    };
    let (t, u) = (col("time"), col("control"));
    let mut last: Option<(f64, f64)> = None;
    let mut shortest = f64::INFINITY;
    let mut changed_at: Option<f64> = None;
    for l in lines {
        let f: Vec<f64> = l
            .split(',')
            .map(|x| x.parse().unwrap_or(f64::NAN))
            .collect();
        let (ti, ui) = (f[t], f[u]);
        if let Some((_, up)) = last
            && ui != up
        {
            if let Some(c) = changed_at {
                shortest = shortest.min(ti - c);
            }
            changed_at = Some(ti);
        }
        last = Some((ti, ui));
    }
    shortest
}

#[test]
fn simulate_grasp_runs_at_the_grippers_sample_rate_unless_told() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    edit(&p, "sample_rate = 1000.0", "sample_rate = 2000.0");
    // Contact at about 0.68 s; the loop then runs to the hold.
    let base = ["simulate", "--scenario", "grasp", "--t-end", "1.0"];
    let text = stdout(&[&["--gripper", g][..], &base].concat());
    assert!(text.contains("firmware at 2000 Hz"), "{text}");
    let csv = stdout(&[&["--gripper", g][..], &base, &["--format", "csv"]].concat());
    let period = shortest_drive_interval(&csv);
    assert!((period - 0.5e-3).abs() < 1e-6, "{period}");
    // The flag still wins.
    let csv = stdout(
        &[
            &["--gripper", g][..],
            &base,
            &["--sample-rate", "1000", "--format", "csv"],
        ]
        .concat(),
    );
    let period = shortest_drive_interval(&csv);
    assert!((period - 1e-3).abs() < 1e-6, "{period}");
}

/// `simulate --scenario grasp --gripper F` runs the sequencer with the file's
/// `tolerance_fraction` (issue 11: the five grasp fields reach every GraspConfig built from the
/// file). With every-sample tolerance and hold band 3 N (wider than the 2.7 N target's whole
/// error) and settle_time 0, the firmware's rule (`GraspConfig::tolerance_fraction`: Hold when
/// the window's mean error is within the fraction of the target) makes a fraction of 0.99 hold
/// at the first ForceControl sample — the error at contact, under 2.7 N, is below 0.99 × 2.7 N —
/// while 0.01 must wait for the force to come within 27 mN of the target.
#[test]
fn simulate_grasp_takes_the_files_tolerance_fraction() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    edit(&p, "tolerance = 0.1", "tolerance = 3.0");
    edit(&p, "hold_band = 0.3", "hold_band = 3.0");
    edit(&p, "settle_time = 0.05", "settle_time = 0.0");
    let hold_after_force_control = |fraction: &str, hold: &str| {
        let text = std::fs::read_to_string(&p).unwrap();
        let text = set_line(&text, "tolerance_fraction", fraction);
        let text = set_line(&text, "hold_fraction", hold);
        std::fs::write(&p, text).unwrap();
        let j = json(&[
            "--gripper",
            g,
            "simulate",
            "--scenario",
            "grasp",
            "--t-end",
            "2.0",
            "--format",
            "json",
        ]);
        let tr = j["transitions"].as_array().unwrap();
        let at = |state: &str| {
            tr.iter()
                .find(|t| t["state"] == state)
                .and_then(|t| t["time"].as_f64())
                .unwrap_or_else(|| panic!("no {state} in {j}"))
        };
        at("Hold") - at("ForceControl")
    };
    let wide = hold_after_force_control("0.99", "0.995");
    assert!(
        wide <= 2.5e-3,
        "Hold {wide} s after ForceControl at fraction 0.99"
    );
    let tight = hold_after_force_control("0.01", "0.015");
    assert!(
        tight > 10e-3,
        "Hold {tight} s after ForceControl at fraction 0.01"
    );
}

/// `key = value` set on the line that starts with `key =` (the template's layout).
fn set_line(text: &str, key: &str, value: &str) -> String {
    text.lines()
        .map(|l| {
            if l.starts_with(&format!("{key} =")) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}
