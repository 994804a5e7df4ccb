//! Issue 11's walkthrough on a gripper unlike the thesis's: another plant in [model], a stiffer
//! object, more backlash and another motor in [apparatus], other gains and rate in
//! [controller]. init → edit → simulate → linearize --write → identify plant from a simulated
//! noisy record --write → tune --write → firmware-config → the emitted config compiled against
//! the firmware crate. Every output is checked for content against something independent of
//! the step that produced it (the file's own values, a second command, the constraint).

mod common;
use common::{edit, json, stdout as ok};
use std::path::Path;

fn model_of(p: &Path) -> toml::Table {
    let t: toml::Table = toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    t["model"].as_table().unwrap().clone()
}

#[test]
fn a_users_gripper_end_to_end() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("gripper.toml");
    let g = p.to_str().unwrap();
    ok(&["init", "--out", g]);

    // Edit: another gripper.
    edit(
        &p,
        "name = \"Rhino XR-1",
        "name = \"Bench gripper B2 (stiff pad), not the",
    );
    edit(&p, "stiffness = 935.34", "stiffness = 2806.0");
    edit(
        &p,
        "relaxing_stiffness = 1786.75",
        "relaxing_stiffness = 5360.0",
    );
    edit(&p, "backlash = 0.2", "backlash = 0.4");
    edit(&p, "torque_constant = 0.025", "torque_constant = 0.03");
    edit(&p, "armature_resistance = 5.0", "armature_resistance = 4.0");
    let plant = "1200*(s+4)/(s*(s+80)*(s+40)*(s+12))";
    edit(
        &p,
        "plant = \"830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))\"",
        &format!("plant = \"{plant}\""),
    );
    edit(
        &p,
        "source = \"thesis eq. (3) and eq. (4)\"",
        "source = \"datasheet guess\"",
    );
    edit(&p, "gain = 300.0", "gain = 150.0");
    edit(&p, "rate_gain = 25.0", "rate_gain = 10.0");
    edit(&p, "sample_rate = 1000.0", "sample_rate = 2000.0");

    // simulate: the file's apparatus and gains (the same run with them as flags and the edited
    // apparatus written out as an apparatus file gives the same summary).
    let s = json(&[
        "simulate",
        "--gripper",
        g,
        "--scenario",
        "force-step",
        "--format",
        "json",
    ]);
    let f = json(&[
        "simulate",
        "--gain",
        "150",
        "--rate-gain",
        "10",
        "--scenario",
        "force-step",
        "--format",
        "json",
    ]);
    assert_ne!(
        s["summary"], f["summary"],
        "the edited apparatus must change the run"
    );
    let sum = &s["summary"];
    assert!(
        (sum["setpoint"].as_f64().unwrap() - 2.727).abs() < 0.01,
        "{sum}"
    );

    // linearize --write: refused first — [model] was edited by hand above (nothing written) —
    // then forced; [model] then holds what it printed, with provenance and errors.
    let edited = std::fs::read_to_string(&p).unwrap();
    let (code, err) = common::fails(&["linearize", "--gripper", g, "--write"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("[model] was edited by hand"), "{err}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), edited);
    let l = json(&[
        "linearize",
        "--gripper",
        g,
        "--write",
        "--force",
        "--format",
        "json",
    ]);
    let m = model_of(&p);
    assert_eq!(m["plant"].as_str().unwrap(), l["plant"].as_str().unwrap());
    assert!(
        m["source"]
            .as_str()
            .unwrap()
            .starts_with("linearised from the full apparatus at 2.7 N")
    );
    assert!(l["valid_from"].as_f64().unwrap() < l["valid_to"].as_f64().unwrap());
    let se = m["standard_errors"].as_table().unwrap();
    assert!(se["plant_gain"].as_float().unwrap().is_finite());
    // A stiffer object makes the force rise faster per volt than the thesis's eq. (3) (the
    // integrator's gain, k·Πz/Πp, scales with the contact stiffness).
    let ramp = |v: &serde_json::Value| {
        let k = v["plant_gain"][0].as_f64().unwrap();
        let z: f64 = v["plant_zeros"]
            .as_array()
            .unwrap()
            .iter()
            .map(|z| z[0].as_f64().unwrap())
            .product();
        let p: f64 = v["plant_poles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p[0].as_f64().unwrap())
            .product();
        k * z / p
    };
    let eq3 = 830.0 * 5.2 / (15.0 * 50.0 * 100.0);
    assert!(ramp(&l) > eq3, "{} vs {eq3}", ramp(&l));

    // identify plant from a simulated noisy record (gauge noise 0.3 mV RMS) --write.
    let rec = d.path().join("step.csv");
    ok(&[
        "simulate",
        "--gripper",
        g,
        "--scenario",
        "open-loop-step",
        "--volts",
        "5",
        "--t-end",
        "0.4",
        "--format",
        "csv",
        "--out",
        rec.to_str().unwrap(),
    ]);
    let fit = json(&[
        "identify",
        "plant",
        "--gripper",
        g,
        "--data",
        rec.to_str().unwrap(),
        "--time-col",
        "time",
        "--output-col",
        "force_signal",
        "--input-col",
        "control",
        "--until-saturation",
        "--write",
        "--format",
        "json",
    ]);
    let m = model_of(&p);
    assert!(
        m["source"]
            .as_str()
            .unwrap()
            .starts_with("identified from "),
        "{m:?}"
    );
    assert!(m["source"].as_str().unwrap().contains("step.csv"));
    let fitted = closed_loop_at_unit_gain(m["plant"].as_str().unwrap());
    assert_eq!(
        fitted,
        closed_loop_at_unit_gain(fit["expression"].as_str().unwrap())
    );
    assert!(
        fit["fit"]["nrmse"].as_f64().unwrap() < 0.1,
        "{}",
        fit["fit"]
    );

    // tune --write (forced: the gains were edited by hand above): the gains it found are in
    // [controller], and `step` on the file meets the constraint it was tuned for (no overshoot)
    // — checked by the step command, not the tuner.
    let t = json(&[
        "tune",
        "--gripper",
        g,
        "--write",
        "--force",
        "--format",
        "json",
    ]);
    let (k, l) = (
        t["gain"].as_f64().unwrap(),
        t["rate_gain"].as_f64().unwrap(),
    );
    let st = json(&["step", "--gripper", g, "--format", "json"]);
    assert!(
        st["step_info"]["overshoot"].as_f64().unwrap() < 1e-3,
        "{st}"
    );
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(
        text.contains(&format!("gain = {k:?}")) && text.contains(&format!("rate_gain = {l:?}"))
    );
    // The rest of the edit survived every write.
    assert!(text.contains("backlash = 0.4") && text.contains("sample_rate = 2000.0"));
    assert!(text.contains("# Feedforward gain K, V/V"));

    // firmware-config: the file's controller as a const, compiled against the firmware crate.
    let cfg = d.path().join("config.rs");
    ok(&[
        "firmware-config",
        "--gripper",
        g,
        "--format",
        "rust",
        "--out",
        cfg.to_str().unwrap(),
    ]);
    let rust = std::fs::read_to_string(&cfg).unwrap();
    assert!(rust.contains(&format!("gain: {:?},", k as f32)), "{rust}");
    assert!(rust.contains("sample_period: Seconds(0.0005),"), "{rust}");
    assert!(rust.contains("Bench gripper B2"));
    build_against_firmware(d.path(), &cfg, k as f32);
}

fn closed_loop_at_unit_gain(e: &str) -> String {
    // Two expressions of one G(s) compared through what `step` reads of them: the closed loop
    // at K = 1, ℓ = 0, as it prints it.
    let v = json(&[
        "step",
        "--plant",
        e,
        "--gain",
        "1",
        "--rate-gain",
        "0",
        "--format",
        "json",
    ]);
    v["closed_loop"].as_str().unwrap().to_string()
}

/// A scratch crate that `include!`s the emitted config, builds it with `try_new`, and prints
/// the gain; built and run offline in its own target directory.
fn build_against_firmware(dir: &Path, cfg: &Path, gain: f32) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let krate = dir.join("fw");
    std::fs::create_dir_all(krate.join("src")).unwrap();
    std::fs::write(
        krate.join("Cargo.toml"),
        format!(
            "[package]\nname = \"fw-config-check\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n\
             [dependencies]\npiezogrip-firmware = {{ path = \"{}\", default-features = false }}\n\n[workspace]\n",
            root.join("crates/firmware").display()
        ),
    )
    .unwrap();
    std::fs::copy(root.join("Cargo.lock"), krate.join("Cargo.lock")).unwrap();
    std::fs::write(
        krate.join("src/main.rs"),
        format!(
            "mod config {{ include!(\"{}\"); }}\nfn main() {{\n    \
             piezogrip_firmware::ForceController::try_new(config::CONTROLLER).unwrap();\n    \
             piezogrip_firmware::Grasp::try_new(config::GRASP).unwrap();\n    \
             println!(\"{{}}\", config::CONTROLLER.gain);\n}}\n",
            cfg.display()
        ),
    )
    .unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = std::process::Command::new(cargo)
        .args(["run", "--offline", "--quiet", "--manifest-path"])
        .arg(krate.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed: f32 = String::from_utf8(o.stdout).unwrap().trim().parse().unwrap();
    assert_eq!(printed, gain);
}
