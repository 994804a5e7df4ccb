//! Architecture invariants of the firmware crate, checked on its own sources so that they cannot
//! go stale: `no_std` with no allocator, nothing but units / embedded-hal / num-traits as
//! dependencies, and plain `Copy` state for everything a simulator clones or a target keeps in a
//! static.

use std::path::Path;

use piezogrip_firmware::{
    ControllerConfig, Error, Fault, ForceController, Grasp, GraspConfig, GraspStatus, Output,
    SensorReadings,
};

fn sources() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&path).unwrap();
            out.push((path.display().to_string(), text));
        }
    }
    assert!(
        out.len() >= 8,
        "expected the crate's modules, found {}",
        out.len()
    );
    out
}

#[test]
fn crate_is_no_std_without_alloc() {
    let lib =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    assert!(
        lib.lines().any(|l| l.trim() == "#![no_std]"),
        "lib.rs must be #![no_std] unconditionally"
    );
    assert!(lib.lines().any(|l| l.trim() == "#![forbid(unsafe_code)]"));
    for (path, text) in sources() {
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for banned in ["std::", "extern crate", "alloc::", "Box<", "Vec<", "String"] {
                assert!(
                    !code.contains(banned),
                    "{path}:{}: `{banned}` in a no_std, no-alloc crate: {line}",
                    n + 1
                );
            }
        }
    }
}

#[test]
fn depends_only_on_units_embedded_hal_and_num_traits() {
    let manifest =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).unwrap();
    let mut in_deps = false;
    let mut deps = Vec::new();
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_deps = line == "[dependencies]";
            continue;
        }
        if in_deps && !line.is_empty() && !line.starts_with('#') {
            deps.push(line.split(['=', ' ', '.']).next().unwrap().to_string());
        }
    }
    deps.sort();
    assert_eq!(deps, ["embedded-hal", "num-traits", "piezogrip-units"]);
    assert!(
        manifest.contains("embedded-hal = { workspace = true, optional = true }"),
        "embedded-hal only behind the `hal` feature"
    );
}

#[test]
fn state_is_plain_copy_data() {
    fn copy<T: Copy + Send + Sync + 'static>() {}
    copy::<ForceController>();
    copy::<Grasp>();
    copy::<ControllerConfig>();
    copy::<GraspConfig>();
    copy::<GraspStatus>();
    copy::<SensorReadings>();
    copy::<Output>();
    copy::<Fault>();
    copy::<Error>();
    // Fixed size, and small enough for a static on a microcontroller.
    assert!(std::mem::size_of::<ForceController>() < 512);
    assert!(std::mem::size_of::<Grasp>() < 768);
}

#[test]
fn error_display_names_the_parameter() {
    let e = Error::AboveMaximum {
        name: "supervisor.force_limit",
        value: 30.0,
        max: 25.0,
    };
    assert_eq!(
        e.to_string(),
        "parameter `supervisor.force_limit` = 30 is above its maximum 25"
    );
    assert_eq!(
        Error::Negative("rate_gain").to_string(),
        "parameter `rate_gain` must not be negative"
    );
    assert_eq!(
        Error::NonPositive("sample_period").to_string(),
        "parameter `sample_period` must be positive"
    );
    assert_eq!(Fault::ForceLimit.to_string(), "fault 1: force above limit");
    assert_eq!(
        Error::Faulted(Fault::Watchdog).to_string(),
        "refused while fault latched: fault 9: missed updates (watchdog)"
    );
}

#[test]
fn default_config_is_the_thesis_test1_point() {
    let c = ControllerConfig::default();
    assert_eq!((c.gain, c.rate_gain), (300.0, 25.0));
    let c = ControllerConfig::thesis_test2();
    assert_eq!((c.gain, c.rate_gain), (500.0, 30.0));
    assert_eq!(c.supervisor.force_limit.0, 25.0);
    assert_eq!(c.output.full_scale.0, 15.0);
    assert_eq!(c.gauge.bias.0, 2.5);
    assert_eq!(c.gauge.sensitivity, 0.044);
}
