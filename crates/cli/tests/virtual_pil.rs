//! `piezogrip virtual --pil` from the outside: its usage errors (any machine), and with QEMU
//! and the image (PIEZOGRIP_PIL_TESTS=1 after `bash .ci/cross.sh`; elsewhere ignored) a grasp
//! through `piezogrip device` and the emulator's end when the command ends or is interrupted,
//! checked in the operating system's process table.

mod common;
use common::fails;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const ME: &str = env!("CARGO_BIN_EXE_piezogrip");

#[test]
fn a_missing_or_bad_image_or_emulator_is_a_usage_error_naming_what_to_build_or_install() {
    let listen = ["--listen", "127.0.0.1:0", "--duration", "1"];
    let with = |extra: &[&str]| {
        let mut v = vec!["virtual", "--pil"];
        v.extend_from_slice(extra);
        v.extend_from_slice(&listen);
        fails(&v)
    };
    let (code, err) = with(&["--image", "/nonexistent/image.elf"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("/nonexistent/image.elf") && err.contains("bash .ci/cross.sh"),
        "{err}"
    );
    // A file that is not an image.
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("firmware.elf");
    std::fs::write(&text, "not an image\n").unwrap();
    let (code, err) = with(&["--image", text.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("not an ELF file") && err.contains("firmware.elf"),
        "{err}"
    );
    // A directory is no image either.
    let (code, err) = with(&["--image", dir.path().to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bash .ci/cross.sh"), "{err}");
    // No emulator (any ELF passes the image check before QEMU is started).
    let (code, err) = with(&["--image", ME, "--qemu", "/nonexistent/qemu-system-arm"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("apt-get install qemu-system-arm"), "{err}");
    // --image without --pil, and a bad timeout.
    let (code, err) = fails(&["virtual", "--image", ME, "--listen", "127.0.0.1:0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--pil"), "{err}");
    let (code, err) = with(&["--pil-timeout", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--pil-timeout 0"), "{err}");
}

/// `virtual --pil` started, its address read from its stderr (bounded); the rest of stderr is
/// drained in the background.
fn start(extra: &[&str]) -> (Child, String) {
    let mut child = Command::new(ME)
        .args([
            "virtual",
            "--pil",
            "--listen",
            "127.0.0.1:0",
            "--pace",
            "fast",
        ])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = BufReader::new(child.stderr.take().unwrap());
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in err.lines().map_while(Result::ok) {
            if let Some(rest) = line.split_once("listening on ").map(|(_, r)| r) {
                let _ = tx.send(rest.split_whitespace().next().unwrap_or("").to_string());
            }
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("no address");
    (child, addr)
}

/// The children of `pid` named `name`, from /proc.
fn children(pid: u32, name: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...
        let (Some((head, rest)), Some(open)) = (stat.rsplit_once(')'), stat.find('(')) else {
            continue;
        };
        let comm = &head[open + 1..];
        let mut f = rest.split_whitespace();
        let (state, ppid) = (f.next(), f.next().and_then(|x| x.parse::<u32>().ok()));
        if ppid == Some(pid) && comm == name && state != Some("Z") {
            out.push(p);
        }
    }
    out
}

fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        s.rsplit_once(')')
            .is_some_and(|(_, r)| !r.trim_start().starts_with('Z'))
    })
}

fn wait(child: &mut Child, limit: Duration) -> i32 {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code().unwrap_or(-1);
        }
        assert!(start.elapsed() < limit, "not finished within {limit:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
#[cfg_attr(
    not(pil_tests),
    ignore = "needs qemu-system-arm and the image: run bash .ci/cross.sh"
)]
fn a_grasp_through_device_against_virtual_pil_and_no_emulator_left_after_sigterm() {
    let (mut server, addr) = start(&[]);
    let qemu = children(server.id(), "qemu-system-arm");
    assert_eq!(qemu.len(), 1, "{qemu:?}");
    let out = Command::new(ME)
        .args([
            "device",
            "--connect",
            &format!("tcp:{addr}"),
            "grasp",
            "--force",
            "2.7",
        ])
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
    // The firmware's settle tolerance (GraspConfig::tolerance, 0.1 N).
    assert!((force - 2.7).abs() <= 0.1, "{force}");
    assert!(
        Command::new("kill")
            .args(["-TERM", &server.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    assert_eq!(wait(&mut server, Duration::from_secs(10)), 130);
    assert!(!alive(qemu[0]), "QEMU {} left running", qemu[0]);
}

#[test]
#[cfg_attr(
    not(pil_tests),
    ignore = "needs qemu-system-arm and the image: run bash .ci/cross.sh"
)]
fn no_emulator_left_when_the_duration_ends() {
    let (mut server, _) = start(&["--duration", "1"]);
    let qemu = children(server.id(), "qemu-system-arm");
    assert_eq!(qemu.len(), 1, "{qemu:?}");
    assert_eq!(wait(&mut server, Duration::from_secs(20)), 0);
    assert!(!alive(qemu[0]), "QEMU {} left running", qemu[0]);
}
