//! The gripper file on the command line (issue 11): `init`, `--gripper` as every command's
//! defaults (checked against the same run given as flags), bad files (exit 2, line and column,
//! nothing written), `firmware-config` (the committed example config is what it emits), and
//! write-back (`tune --write`: only the gains change; a hand edit is refused without --force).

mod common;
use common::{edit, fails, init, json, run};
use std::path::Path;

#[test]
fn init_writes_the_commented_template_and_refuses_to_overwrite() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let text = std::fs::read_to_string(&p).unwrap();
    // The template itself, plus a written_hash per written section.
    let template = piezogrip_gripper_template();
    assert!(text.starts_with(&template[..template.find("\n[model]").unwrap()]));
    assert_eq!(text.matches("written_hash = \"fnv1a64:").count(), 2);
    let (code, err) = fails(&["init", "--out", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), text);
}

/// The template's text, read from the gripper crate's source (the CLI does not link it in tests).
fn piezogrip_gripper_template() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../gripper/src/rhino_xr1.toml"),
    )
    .unwrap()
}

/// K and ℓ come from [controller], the model from [model], the same for every command; flags
/// override. Each run with the file is compared with the same run given as flags.
#[test]
fn gripper_file_sets_every_commands_defaults() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    // No file: step and margins default to the Rhino XR-1's K = 300, ℓ = 25 (as simulate does).
    assert_eq!(
        json(&["step", "--format", "json"]),
        json(&[
            "step",
            "--gain",
            "300",
            "--rate-gain",
            "25",
            "--format",
            "json"
        ])
    );
    edit(&p, "gain = 300.0", "gain = 420.0");
    edit(&p, "rate_gain = 25.0", "rate_gain = 12.5");
    let plant = "1200*(s+4)/(s*(s+80)*(s+40)*(s+12))";
    edit(
        &p,
        "plant = \"830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))\"",
        &format!("plant = \"{plant}\""),
    );
    let flags = ["--gain", "420", "--rate-gain", "12.5", "--plant", plant];
    for cmd in ["step", "margins"] {
        let with_file = json(&["--gripper", g, cmd, "--format", "json"]);
        let mut a = vec![cmd, "--format", "json"];
        a.extend(flags);
        assert_eq!(with_file, json(&a), "{cmd}");
    }
    // rlocus: ℓ and the plant from the file.
    let with_file = json(&[
        "rlocus",
        "--gripper",
        g,
        "--gains",
        "0:800:9",
        "--format",
        "json",
    ]);
    let by_flags = json(&[
        "rlocus",
        "--rate-gain",
        "12.5",
        "--plant",
        plant,
        "--gains",
        "0:800:9",
        "--format",
        "json",
    ]);
    assert_eq!(with_file, by_flags);
    // Flags still override the file.
    assert_eq!(
        json(&[
            "step",
            "--gripper",
            g,
            "--gain",
            "200",
            "--plant",
            "830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))",
            "--format",
            "json"
        ]),
        json(&[
            "step",
            "--gain",
            "200",
            "--rate-gain",
            "12.5",
            "--format",
            "json"
        ])
    );
    // simulate takes K and ℓ from the file too (its summary names them).
    let s = json(&[
        "simulate",
        "--gripper",
        g,
        "--scenario",
        "force-step",
        "--t-end",
        "0.3",
        "--format",
        "json",
    ]);
    let f = json(&[
        "simulate",
        "--gain",
        "420",
        "--rate-gain",
        "12.5",
        "--scenario",
        "force-step",
        "--t-end",
        "0.3",
        "--format",
        "json",
    ]);
    assert_eq!(s["summary"], f["summary"]);
}

/// The law is [controller]'s too; a `device` command that talks to a connected gripper refuses
/// the file (every other command reads it: tests/gripper_commands.rs).
#[test]
fn law_comes_from_the_file_and_unused_files_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    edit(&p, "law = \"fig1\"", "law = \"fig23\"");
    assert_eq!(
        json(&["step", "--gripper", g, "--format", "json"]),
        json(&["step", "--loop", "fig23", "--format", "json"])
    );
    assert_ne!(
        json(&["step", "--gripper", g, "--format", "json"]),
        json(&["step", "--format", "json"])
    );
    assert_eq!(
        json(&["step", "--gripper", g, "--loop", "fig1", "--format", "json"]),
        json(&["step", "--format", "json"])
    );
    // A connected gripper carries its own configuration: the file is refused, not ignored
    // (refused before any connection is tried).
    let (code, err) = fails(&[
        "device",
        "--gripper",
        g,
        "--connect",
        "tcp:127.0.0.1:1",
        "status",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("device accuracy") && err.contains("virtual"),
        "{err}"
    );
}

/// Each bad file: exit 2, the file, field, line and column in the message, and no output file.
#[test]
fn bad_gripper_files_are_usage_errors_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let good = std::fs::read_to_string(&p).unwrap();
    let out = d.path().join("out.json");
    let cases: [(&str, &str, &[&str]); 5] = [
        ("gain = 300.0", "gain = \"high\"", &["controller", "line"]),
        (
            "backlash = 0.2",
            "backlash = 3.0",
            &["apparatus.gearbox.backlash", "line", "column", "3.0"],
        ),
        (
            "[apparatus.motor]\n",
            "[apparatus.motor]\nrotor_mass = 1.0\n",
            &["rotor_mass", "armature_resistance"],
        ),
        (
            "rate_sensor = \"1e6*s/(s^2+1.4e4*s+1.8e9)\"",
            "rate_sensor = \"1e6*s/(s^2-1.4e4*s+1.8e9)\"",
            &["model.rate_sensor", "stable", "line"],
        ),
        (
            "plant = \"830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))\"",
            "plant = \"s^5/(s+1)\"",
            &["model.plant", "improper", "line"],
        ),
    ];
    for (from, to, needles) in cases {
        std::fs::write(&p, good.replacen(from, to, 1)).unwrap();
        let (code, err) = fails(&[
            "margins",
            "--gripper",
            p.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{to}: {err}");
        assert!(err.contains("gripper.toml"), "{err}");
        for n in needles {
            assert!(err.contains(n), "{to}: missing {n} in {err}");
        }
        assert!(!out.exists(), "{to}: wrote {}", out.display());
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

/// The committed example config is exactly what `firmware-config` emits for the default
/// gripper (regenerate it with the command in `examples/from_gripper.rs` when this fails);
/// JSON and TOML carry the same gains.
#[test]
fn firmware_config_matches_the_committed_example() {
    let o = run(&["firmware-config", "--format", "rust"]);
    assert!(o.status.success());
    let emitted = String::from_utf8(o.stdout).unwrap();
    let committed = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../firmware/examples/gripper_config/rhino_xr1.rs"),
    )
    .unwrap();
    assert_eq!(emitted, committed);
    assert!(emitted.contains("gain: 300.0,") && emitted.contains("rate_gain: 25.0,"));
    assert!(emitted.contains("sample_period: Seconds(0.001),"));
    let j = json(&["firmware-config", "--format", "json"]);
    assert_eq!(j["gain"], 300.0);
    assert_eq!(j["sample_rate"], 1000.0);
    let o = run(&["firmware-config", "--format", "toml"]);
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(
        t.contains("[controller]") && t.contains("rate_gain = 25.0"),
        "{t}"
    );
}

/// `tune --write` changes the two gains and the hash and nothing else; a hand edit of a gain
/// since then is refused (exit 2, file unchanged) unless --force.
#[test]
fn tune_writes_gains_back_and_guards_hand_edits() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    let before = std::fs::read_to_string(&p).unwrap();
    let v = json(&["tune", "--gripper", g, "--write", "--format", "json"]);
    let after = std::fs::read_to_string(&p).unwrap();
    let (k, l) = (
        v["gain"].as_f64().unwrap(),
        v["rate_gain"].as_f64().unwrap(),
    );
    let changed: Vec<(&str, &str)> = before
        .lines()
        .zip(after.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(before.lines().count(), after.lines().count());
    assert_eq!(changed.len(), 3, "{changed:?}");
    assert_eq!(changed[0].1, format!("gain = {k:?}"));
    assert_eq!(changed[1].1, format!("rate_gain = {l:?}"));
    // The written gains are now every command's default.
    assert_eq!(
        json(&["step", "--gripper", g, "--format", "json"]),
        json(&[
            "step",
            "--gain",
            &k.to_string(),
            "--rate-gain",
            &l.to_string(),
            "--format",
            "json"
        ])
    );
    // A hand edit is refused, and the file is left as it was.
    edit(&p, &format!("gain = {k:?}"), "gain = 333.0");
    let edited = std::fs::read_to_string(&p).unwrap();
    let (code, err) = fails(&["tune", "--gripper", g, "--write"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("edited by hand") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&p).unwrap(), edited);
    let o = run(&["tune", "--gripper", g, "--write", "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !std::fs::read_to_string(&p)
            .unwrap()
            .contains("gain = 333.0")
    );
}

/// The sequencer's tolerances and integral action (`[controller.grasp]`'s tolerance_fraction,
/// integral_gain, integral_zone, integral_limit, hold_fraction) reach the firmware's
/// `GraspConfig`: values edited in the file come out of `firmware-config` in every format; a
/// value outside the firmware's range is exit 2 naming the field at its line and column (found
/// here by searching the edited text, not from the tool).
#[test]
fn grasp_tolerances_and_integral_reach_the_firmware_config() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    let edits = [
        ("tolerance_fraction = 0.01", "tolerance_fraction = 0.02"),
        ("integral_gain = 100.0", "integral_gain = 250.0"),
        ("integral_zone = 0.3", "integral_zone = 0.4"),
        ("integral_limit = 3.0", "integral_limit = 2.5"),
        ("hold_fraction = 0.015", "hold_fraction = 0.03"),
    ];
    for (from, to) in edits {
        edit(&p, from, to);
    }
    let j = json(&["--gripper", g, "firmware-config", "--format", "json"]);
    let grasp = &j["grasp"];
    assert_eq!(grasp["tolerance_fraction"], 0.02);
    assert_eq!(grasp["integral_gain"], 250.0);
    assert_eq!(grasp["integral_zone"], 0.4);
    assert_eq!(grasp["integral_limit"], 2.5);
    assert_eq!(grasp["hold_fraction"], 0.03);
    let o = run(&["--gripper", g, "firmware-config", "--format", "rust"]);
    assert!(o.status.success());
    let rust = String::from_utf8(o.stdout).unwrap();
    for line in [
        "tolerance_fraction: 0.02,",
        "integral_gain: 250.0,",
        "integral_zone: Newtons(0.4),",
        "integral_limit: Volts(2.5),",
        "hold_fraction: 0.03,",
    ] {
        assert!(rust.contains(line), "missing {line} in\n{rust}");
    }
    let o = run(&["--gripper", g, "firmware-config", "--format", "toml"]);
    let toml = String::from_utf8(o.stdout).unwrap();
    assert!(
        toml.contains("integral_gain = 250.0") && toml.contains("hold_fraction = 0.03"),
        "{toml}"
    );

    // Out of the firmware's ranges (grasp.rs's GraspConfig::validate): each names its field,
    // line and column.
    let good = std::fs::read_to_string(&p).unwrap();
    let bad = [
        ("tolerance_fraction = 0.02", "tolerance_fraction = 1.5"),
        ("integral_gain = 250.0", "integral_gain = -1.0"),
        ("integral_zone = 0.4", "integral_zone = 0.0"),
        // Above output.limit = 15 V.
        ("integral_limit = 2.5", "integral_limit = 16.0"),
        // Below tolerance_fraction = 0.02.
        ("hold_fraction = 0.03", "hold_fraction = 0.01"),
    ];
    for (from, to) in bad {
        let text = good.replacen(from, to, 1);
        std::fs::write(&p, &text).unwrap();
        let at = text.find(to).unwrap();
        let line = text[..at].lines().count() + 1;
        let key = to.split(' ').next().unwrap();
        let column = to.find('=').unwrap() + 3;
        let (code, err) = fails(&["--gripper", g, "firmware-config", "--format", "json"]);
        assert_eq!(code, 2, "{to}: {err}");
        for n in [
            format!("controller.grasp.{key}"),
            format!("line {line}, column {column}"),
        ] {
            assert!(err.contains(&n), "{to}: missing {n} in {err}");
        }
    }
}

/// `tune --gripper F` without --gain/--rate-gain searches the gripper's box (K = 150, ℓ = 10:
/// K 25..600, ℓ 0..40, worked by hand from the rule in `GainBox::default_for`: the thesis's
/// 50..1200, 0..80 is its K = 300, ℓ = 25 scaled by 1/6..4 and 0..3.2, ℓ at least K/12), and says
/// when the optimum lies on the box's edge; an infeasible tune names the binding constraint in
/// its message and, with --format json, in a JSON account on stdout (docs/json.md).
#[test]
fn tune_searches_the_grippers_box_and_says_where_the_answer_lies() {
    let d = tempfile::tempdir().unwrap();
    let p = init(d.path());
    let g = p.to_str().unwrap();
    edit(&p, "gain = 300.0", "gain = 150.0");
    edit(&p, "rate_gain = 25.0", "rate_gain = 10.0");
    let text = common::stdout(&["--gripper", g, "tune"]);
    assert!(text.contains("K ∈ [25, 600], ℓ ∈ [0, 40]"), "{text}");
    let j = json(&["--gripper", g, "tune", "--format", "json"]);
    let k = j["gain"].as_f64().unwrap();
    assert!((25.0..=600.0).contains(&k), "{j}");
    // The edge list says K = max exactly when the optimum's K is the box's largest.
    let edges: Vec<&str> = j["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    assert_eq!(edges.contains(&"gain_max"), k == 600.0, "{j}");
    if k == 600.0 {
        assert!(
            text.contains("on the edge K = max of the search box"),
            "{text}"
        );
    }

    // A phase margin of 175° is out of reach: exit 1, the binding constraint named.
    let o = run(&["tune", "--min-phase-margin", "175", "--format", "json"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("phase_margin ≥ 175° binds"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["binding"][0]["name"], "phase_margin", "{v}");
    assert_eq!(v["binding"][0]["met_alone"], false, "{v}");
    assert!(v["binding"][0]["nearest"]["value"].as_f64().unwrap() < 175.0);
    assert!(v["closest"]["edges"].is_array(), "{v}");
}
