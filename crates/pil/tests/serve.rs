//! The virtual gripper with the firmware image under QEMU as its device (`piezogrip virtual
//! --pil`), on 127.0.0.1 port 0 only.
//!
//! These tests need QEMU and the image built by `bash .ci/cross.sh`: with PIEZOGRIP_PIL_TESTS=1
//! they run (and fail if anything is missing), elsewhere they are reported as ignored.
//!
//! Independent references: the host-built firmware (`piezogrip_link::Device` compiled for
//! x86-64, in-process) driving the same plant with the same commands at the same samples, bit
//! for bit (the PIL identity tests in `pil.rs` show host and image agree in every bit on
//! force, impact and grasp); the plant's own contact force (the physics, not the link) against
//! the request, read as `piezogrip-virtual`'s accuracy contract reads it (a settle of
//! `accuracy::SETTLE` after the result, within 2 %); the plant's own first touch for the
//! contact-detection latency; the operating system's process table for the emulator's end.

use piezogrip_driver::{Endpoint, Gripper, Options};
use piezogrip_link::{Command, Decoder, GraspPhase, Reply};
use piezogrip_pil::{QemuFirmware, QemuOptions};
use piezogrip_plant::Apparatus;
use piezogrip_virtual::accuracy::SETTLE;
use piezogrip_virtual::{Pace, Rig, Server, ServerOptions};
use std::io::Read;
use std::net::TcpStream;
use std::path::Path;
use std::time::{Duration, Instant};

macro_rules! pil_test {
    ($name:ident, $body:expr) => {
        #[test]
        #[cfg_attr(
            not(pil_tests),
            ignore = "needs qemu-system-arm and the image: run bash .ci/cross.sh"
        )]
        fn $name() {
            $body
        }
    };
}

fn image(timeout: Duration) -> QemuFirmware {
    QemuFirmware::boot(&QemuOptions {
        timeout,
        ..QemuOptions::default()
    })
    .unwrap()
}

fn serve(pace: Pace, fw: QemuFirmware) -> Server {
    Server::start_with(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            pace,
            ..ServerOptions::default()
        },
        Box::new(fw),
    )
    .unwrap()
}

/// Waits (bounded) until `f` holds; a liveness guard only.
fn until(what: &str, limit: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < limit, "{what}: not within {limit:?}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Whether a process with this id exists (and is not a zombie), from /proc.
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command's closing parenthesis.
        Ok(s) => s
            .rsplit_once(')')
            .is_some_and(|(_, rest)| !rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// One record per sample of a scripted grasp on a rig: the plant's force, gap and commanded
/// duty (bits), the device's status and telemetry.
type Record = (u64, u64, u64, piezogrip_link::DeviceStatus, Option<Reply>);

fn script(mut rig: Rig) -> (Vec<Record>, f64) {
    let mut out = Vec::new();
    let mut step = |rig: &mut Rig| {
        let t = rig.sample().unwrap();
        let v = rig.view();
        out.push((
            v.force.to_bits(),
            v.gap.to_bits(),
            v.command_duty.to_bits(),
            rig.status(),
            t,
        ));
    };
    step(&mut rig);
    assert!(matches!(
        rig.command(Command::Grasp {
            force: 2.7,
            approach_duty: 0.3,
        })
        .unwrap(),
        Reply::Ack(_)
    ));
    let mut n = 0;
    while rig.status().phase.is_some_and(GraspPhase::is_active) {
        step(&mut rig);
        n += 1;
        assert!(n < 20_000, "no result in 20 s of plant time");
    }
    assert!(rig.status().reached_goal, "{:?}", rig.status());
    // The accuracy contract's settle, then the plant's force.
    for _ in 0..(SETTLE * 1000.0) as usize {
        step(&mut rig);
    }
    let settled = rig.view().force;
    // A lost link while holding (what the server does when a goal owner vanishes): the motor
    // stops, `link_lost` and `External` latched, on both alike.
    rig.command(Command::Status).unwrap();
    for _ in 0..5 {
        step(&mut rig);
    }
    rig.lose_link().unwrap();
    for _ in 0..20 {
        step(&mut rig);
    }
    assert!(rig.status().link_lost, "{:?}", rig.status());
    assert!(matches!(
        rig.command(Command::ResetFault).unwrap(),
        Reply::Ack(_)
    ));
    assert!(matches!(
        rig.command(Command::Release).unwrap(),
        Reply::Ack(_)
    ));
    for _ in 0..1500 {
        step(&mut rig);
    }
    (out, settled)
}

pil_test!(a_grasp_on_the_image_is_bit_identical_to_the_host_device, {
    let app = Apparatus::rhino_xr1();
    let host = Rig::new(&app, 1000.0, 0.008, 0).unwrap();
    let pil = Rig::with_firmware(
        &app,
        1000.0,
        0.008,
        0,
        Box::new(image(Duration::from_secs(5))),
    )
    .unwrap();
    assert!(pil.firmware().contains("QEMU"), "{}", pil.firmware());
    let (h, h_force) = script(host);
    let (p, p_force) = script(pil);
    assert_eq!(h.len(), p.len(), "samples");
    assert!(h.len() > 3000);
    for (k, (a, b)) in h.iter().zip(&p).enumerate() {
        assert_eq!(a, b, "sample {k}: host and image differ");
    }
    assert_eq!(h_force.to_bits(), p_force.to_bits());
    // The contract on the image: the plant's force within 2 % of the 2.7 N asked.
    assert!((p_force - 2.7).abs() <= 0.02 * 2.7, "plant {p_force} N");
    // Every sample had its telemetry (rate 1), from the image.
    assert!(p.iter().all(|r| matches!(r.4, Some(Reply::Telemetry(_)))));
});

pil_test!(
    a_driver_grasp_against_the_image_reaches_the_goal_within_2_percent,
    {
        let s = serve(Pace::Fast, image(Duration::from_secs(5)));
        let g = Gripper::connect(
            &Endpoint::Tcp(s.local_addr().to_string()),
            Options {
                timeout: Duration::from_secs(5),
                ..Options::default()
            },
        )
        .unwrap();
        let target = 2.7;
        let r = g
            .grasp(0.0, target, 0.3)
            .unwrap()
            .wait(Duration::from_secs(60))
            .unwrap();
        assert!(r.reached_goal && !r.stalled, "{r:?}");
        assert_eq!(r.phase, Some(GraspPhase::Hold));
        assert!((r.force - target).abs() <= 0.1, "measured {} N", r.force);
        // The settle of the accuracy contract on the plant's clock, then the plant's own force.
        let t = s.plant().time;
        until("the settle", Duration::from_secs(30), || {
            s.plant().time >= t + SETTLE
        });
        let plant = s.plant();
        assert!(
            (plant.force - target).abs() <= 0.02 * target,
            "plant {} N against {target} N: {plant:?} {:?} {r:?}",
            plant.force,
            s.stats()
        );
        // Contact detection latency, as piezogrip-virtual's device test measures it: the device's
        // contact time stamp (as the client reads it) against the plant's first touch.
        let st = g.status().unwrap();
        let lat = st.contact_time_us.unwrap() as f64 * 1e-6 - plant.contact_time.unwrap();
        eprintln!(
            "--pil: contact detected {:.3} ms after the plant's first touch; plant force {:.4} N for {target} N ({:+.3} %)",
            lat * 1e3,
            plant.force,
            100.0 * (plant.force - target) / target
        );
        assert!((0.0..=0.005).contains(&lat), "{lat} s");
        assert!(s.failure().is_none(), "{:?}", s.failure());
        assert!(s.stats().samples > 2000);
    }
);

pil_test!(the_emulator_is_killed_when_the_server_stops, {
    let fw = image(Duration::from_secs(5));
    let pid = fw.pid();
    assert!(alive(pid));
    let s = serve(Pace::Realtime, fw);
    until("samples", Duration::from_secs(10), || {
        s.stats().samples > 50
    });
    assert!(alive(pid));
    s.shutdown();
    until("QEMU gone", Duration::from_secs(5), || !alive(pid));
});

/// Reads from a fresh connection until a `Halted` frame or the end (bounded).
fn told_halted(s: &Server) -> bool {
    let mut c = TcpStream::connect(s.local_addr()).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut d = Decoder::new();
    let mut buf = [0u8; 256];
    while let Ok(n) = c.read(&mut buf) {
        if n == 0 {
            return false;
        }
        for &b in &buf[..n] {
            if let Some(Ok(Reply::Halted)) = d.push::<Reply>(b) {
                return true;
            }
        }
    }
    false
}

fn signal(sig: &str, pid: u32) {
    let ok = std::process::Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

pil_test!(a_killed_emulator_is_reported_and_clients_are_told, {
    let fw = image(Duration::from_secs(1));
    let pid = fw.pid();
    let s = serve(Pace::Realtime, fw);
    until("samples", Duration::from_secs(10), || {
        s.stats().samples > 50
    });
    let start = Instant::now();
    signal("-KILL", pid);
    until("the failure", Duration::from_secs(3), || {
        s.failure().is_some()
    });
    let f = s.failure().unwrap();
    eprintln!("killed emulator reported after {:?}: {f}", start.elapsed());
    assert!(f.contains("QEMU exited"), "{f}");
    // Still serving: a client connecting is told the firmware halted.
    assert!(told_halted(&s));
    assert!(told_halted(&s));
});

pil_test!(a_hung_emulator_is_reported_within_the_timeout, {
    let fw = image(Duration::from_secs(1));
    let pid = fw.pid();
    let s = serve(Pace::Realtime, fw);
    until("samples", Duration::from_secs(10), || {
        s.stats().samples > 50
    });
    let start = Instant::now();
    signal("-STOP", pid);
    until("the failure", Duration::from_secs(4), || {
        s.failure().is_some()
    });
    let t = start.elapsed();
    let f = s.failure().unwrap();
    eprintln!("hung emulator reported after {t:?}: {f}");
    assert!(f.contains("within 1000 ms"), "{f}");
    assert!(t >= Duration::from_millis(900), "{t:?}");
    assert!(told_halted(&s));
    signal("-CONT", pid);
    s.shutdown();
    until("QEMU gone", Duration::from_secs(5), || !alive(pid));
});

#[test]
fn a_missing_image_is_named_with_what_to_build() {
    let e = QemuFirmware::boot(&QemuOptions {
        image: "/nonexistent/image.elf".into(),
        ..QemuOptions::default()
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bash .ci/cross.sh") && e.contains("/nonexistent/image.elf"),
        "{e}"
    );
    assert!(!Path::new("/nonexistent/image.elf").exists());
}
