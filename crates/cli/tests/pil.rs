//! `piezogrip pil`'s bad input: a wrong scenario is a usage error naming the flag; a missing
//! image or emulator names what to install. (The runs themselves are `piezogrip-pil`'s tests.)

use std::process::Command;

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_piezogrip"))
        .arg("pil")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_bad_scenario_or_rate_is_a_usage_error() {
    let (code, err) = run(&["--scenario", "dc-response"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--scenario dc-response") && err.contains("force-step"),
        "{err}"
    );
    let (code, err) = run(&[
        "--scenario",
        "impact",
        "--sample-rate",
        "3000",
        "--image",
        env!("CARGO_BIN_EXE_piezogrip"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sample_rate") && err.contains("3000"), "{err}");
}

#[test]
fn a_missing_image_or_qemu_names_what_to_install() {
    let (code, err) = run(&["--scenario", "force-step", "--image", "/nonexistent.elf"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("/nonexistent.elf") && err.contains("bash .ci/cross.sh"),
        "{err}"
    );
    let (code, err) = run(&[
        "--scenario",
        "force-step",
        "--image",
        env!("CARGO_BIN_EXE_piezogrip"),
        "--qemu",
        "/nonexistent/qemu-system-arm",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("apt-get install qemu-system-arm"), "{err}");
}
