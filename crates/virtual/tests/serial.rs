//! The driver's serial path (`Endpoint::Serial`, the `serialport` crate) end to end, on a
//! pseudo-terminal pair: the virtual gripper serves the device link on the master end
//! ([`Server::serve_stream`]), the driver opens the slave end by its path
//! (`serial:/dev/pts/N`) exactly as it opens a USB CDC port, and drives a grasp and a release.
//!
//! Independent checks: the force achieved is the simulated plant's own contact force, within
//! 2 % of the request (issue 13's contract); the driver's reported force agrees with it; closing
//! the driver ends the stream client on the server (its disconnection counter), and the server
//! keeps serving. Every wait is bounded.
#![cfg(unix)]

use piezogrip_driver::{Endpoint, Gripper, Options};
use piezogrip_link::GraspPhase;
use piezogrip_virtual::{Pace, Server, ServerOptions};
use serialport::{SerialPort, TTYPort};
use std::time::{Duration, Instant};

#[test]
fn a_grasp_and_a_release_over_a_pseudo_terminal_serial_port() {
    let (mut master, slave) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = slave.name().expect("the slave end has a path");
    master.set_timeout(Duration::from_millis(20)).unwrap();
    let writer = master.try_clone_native().unwrap();
    let mut s = Server::start(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            pace: Pace::Fast,
            ..ServerOptions::default()
        },
    )
    .unwrap();
    s.serve_stream(Box::new(master), Box::new(writer)).unwrap();
    let g = Gripper::connect(
        &Endpoint::Serial {
            path: path.clone(),
            baud: 921_600,
        },
        Options {
            timeout: Duration::from_secs(5),
            ..Options::default()
        },
    )
    .unwrap();
    // The driver holds the slave end now; ours would keep the master from seeing its close.
    drop(slave);

    let target = 2.0;
    let r = g
        .grasp(0.0, target, 0.3)
        .unwrap()
        .wait(Duration::from_secs(60))
        .unwrap();
    assert!(r.reached_goal && !r.stalled, "{r:?}");
    assert_eq!(r.phase, Some(GraspPhase::Hold));
    let plant = s.plant().force;
    assert!(
        (plant - target).abs() <= 0.02 * target,
        "plant {plant} N against {target} N"
    );
    assert!(
        (r.force - plant).abs() <= 0.02 * target,
        "link {} N, plant {plant} N",
        r.force
    );
    let r = g.release().unwrap().wait(Duration::from_secs(60)).unwrap();
    assert_eq!(r.phase, Some(GraspPhase::Open));
    assert!(s.plant().gap > 0.0, "{:?}", s.plant());

    let before = s.stats();
    assert_eq!(before.bad_frames, 0);
    assert!(before.frames > 0);
    drop(g);
    let start = Instant::now();
    while s.stats().disconnections == before.disconnections {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the server did not see the serial client close"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(s.failure().is_none());
    s.shutdown();
}
