//! The virtual gripper end to end through the host driver, on 127.0.0.1 port 0 only.
//!
//! Independent checks: the force the driver reports is compared with the request (within the
//! firmware's settle tolerance, 0.1 N, `GraspConfig::tolerance`) and with the simulated plant's
//! own contact force (the physics, not the link); a cancelled or abandoned grasp is checked on
//! the plant's applied duty (0 = motor stopped); garbage is counted against the number of frames
//! sent; telemetry against the sample clock (consecutive timestamps one period apart).

use piezogrip_driver::{Endpoint, Error, Gripper, Options, is_busy};
use piezogrip_link::{Command, GraspPhase, MAX_ENCODED, encode};
use piezogrip_virtual::{Pace, Server, ServerOptions};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

fn server(pace: Pace) -> Server {
    Server::start(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            pace,
            ..ServerOptions::default()
        },
    )
    .unwrap()
}

fn client(s: &Server) -> Gripper {
    Gripper::connect(
        &Endpoint::Tcp(s.local_addr().to_string()),
        Options {
            timeout: Duration::from_secs(5),
            ..Options::default()
        },
    )
    .unwrap()
}

/// Waits (bounded) until `f` holds.
/// Waits (bounded) until `f` holds. The bound is a liveness guard, generous because the test
/// thread shares two cores with the rest of the suite; latencies are asserted on the plant's
/// clock ([`piezogrip_virtual::PlantView::motor_stopped_at`]), not on this loop's polling.
fn until(what: &str, limit: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < limit, "{what}: not within {limit:?}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_grasp_reaches_the_requested_force_as_the_plant_measures_it() {
    let s = server(Pace::Fast);
    let g = client(&s);
    let target = 2.7;
    let mut h = g.grasp(0.0, target, 0.3).unwrap();
    let r = h.wait(Duration::from_secs(60)).unwrap();
    assert!(r.reached_goal && !r.stalled, "{r:?}");
    assert_eq!(r.phase, Some(GraspPhase::Hold));
    assert!((r.force - target).abs() <= 0.1, "measured {} N", r.force);
    // The plant's own force, read just after the result: within 5 % of the request (the hold
    // turns the motor off and the object relaxes; `accuracy` measures how far).
    let plant = s.plant().force;
    assert!(
        (plant - target).abs() <= 0.05 * target,
        "plant {plant} N against {target} N"
    );
    assert!(
        (r.force - plant).abs() <= 0.02 * target,
        "link {} N, plant {plant} N",
        r.force
    );
    let (tc, tf) = (r.time_to_contact.unwrap(), r.time_to_force.unwrap());
    assert!(tc > 0.0 && tf > tc, "{tc} {tf}");
    // The plant's gap is an indentation while holding.
    assert!(r.gap.unwrap() < 0.0);
    // Release opens: the gap grows positive again.
    let mut h = g.release().unwrap();
    let r = h.wait(Duration::from_secs(60)).unwrap();
    assert_eq!(r.phase, Some(GraspPhase::Open));
    assert!(s.plant().gap > 0.0, "{:?}", s.plant());
    assert!(s.failure().is_none());
}

#[test]
fn cancel_stops_the_motor_where_it_is() {
    let s = server(Pace::Realtime);
    let g = client(&s);
    let h = g.grasp(0.0, 2.0, 0.3).unwrap();
    until("approach", Duration::from_secs(5), || {
        s.plant().command_duty > 0.0
    });
    let at_cancel = s.plant().gap;
    let r = h.cancel(&g).unwrap();
    assert!(r.canceled && !r.reached_goal);
    until("motor off", Duration::from_secs(10), || {
        s.plant().command_duty == 0.0
    });
    let stopped = s.plant().motor_stopped_at.expect("the motor stopped");
    // On the plant's clock: the rotor coasts down (a few mechanical time constants, tens of
    // ms), then the self-locking gear holds the jaws: they neither open nor creep.
    let at = |t: f64| {
        until("plant time", Duration::from_secs(10), || {
            s.plant().time >= t
        });
        s.plant()
    };
    let settled = at(stopped + 0.3);
    assert_eq!(settled.command_duty, 0.0);
    let later = at(settled.time + 0.1);
    assert_eq!(later.command_duty, 0.0);
    assert!(
        (later.gap - settled.gap).abs() < 1e-5,
        "{settled:?} → {later:?}"
    );
    // Stopped where it was, not opened: the coast closed the gap by less than 1 mm.
    let coast = at_cancel - later.gap;
    assert!((0.0..1e-3).contains(&coast), "coasted {coast} m");
    let st = g.status().unwrap();
    assert_eq!(st.phase, Some(GraspPhase::Stopped));
    assert_eq!(st.fault, None);
}

#[test]
fn ten_thousand_corrupted_frames_change_only_the_error_counter() {
    let s = server(Pace::Realtime);
    let g = client(&s);
    let before = g.status().unwrap();
    // A status request can be answered by a status already on its way, so the server may not
    // have read all of `g`'s frames yet: wait until it has (frames are conserved: every frame
    // the driver wrote is read once).
    until("the client's frames read", Duration::from_secs(10), || {
        s.stats().frames == g.sent_frames()
    });
    let stats0 = s.stats();
    let mut raw = TcpStream::connect(s.local_addr()).unwrap();
    let mut sink = raw.try_clone().unwrap();
    // Drain the server's answers (one Error per frame) so its queue never fills.
    let drain = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        let mut n = 0usize;
        let _ = sink.set_read_timeout(Some(Duration::from_secs(3)));
        while let Ok(k) = sink.read(&mut buf) {
            if k == 0 {
                break;
            }
            n += buf[..k].iter().filter(|&&b| b == 0).count();
            if n >= 10_000 {
                break;
            }
        }
        n
    });
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut bytes = Vec::new();
    for i in 0..10_000 {
        if i % 2 == 0 {
            // Random non-zero bytes, one frame.
            let len = rng.random_range(1..60);
            bytes.extend((0..len).map(|_| rng.random_range(1..=255u8)));
        } else {
            // A valid Grasp frame with a burst of ≤ 32 flipped bits, no zero byte created.
            let mut f = [0u8; MAX_ENCODED];
            let n = encode(
                &Command::Grasp {
                    force: 3.0,
                    approach_duty: 0.5,
                },
                &mut f,
            )
            .unwrap();
            let at = rng.random_range(0..n - 1);
            for b in f[at..(at + 4).min(n - 1)].iter_mut() {
                // A non-zero mask that does not turn the byte into a delimiter.
                let m = loop {
                    let m: u8 = rng.random_range(1..=255);
                    if *b ^ m != 0 {
                        break m;
                    }
                };
                *b ^= m;
            }
            bytes.extend_from_slice(&f[..n - 1]);
        }
        bytes.push(0);
    }
    raw.write_all(&bytes).unwrap();
    let answered = drain.join().unwrap();
    assert_eq!(answered, 10_000);
    let stats = s.stats();
    assert_eq!(stats.bad_frames - stats0.bad_frames, 10_000);
    assert_eq!(stats.frames, stats0.frames);
    assert_eq!(stats.frames, g.sent_frames());
    assert_eq!(stats.refused, stats0.refused);
    let after = g.status().unwrap();
    assert_eq!(after.phase, before.phase);
    assert_eq!(after.fault, None);
    assert_eq!(after.transitions, before.transitions);
    assert_eq!(s.plant().command_duty, 0.0);
    // And the gripper still works.
    let mut h = g.grasp(0.0, 1.5, 0.3).unwrap();
    assert!(h.wait(Duration::from_secs(30)).unwrap().reached_goal);
}

#[test]
fn a_client_dropped_mid_grasp_leaves_the_motor_stopped_and_the_server_serving() {
    // A silence timeout far beyond the bound: only the closed connection can stop the motor in
    // time (the silence path has its own test below).
    let s = Server::start(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            pace: Pace::Realtime,
            client_timeout: Duration::from_secs(10),
            ..ServerOptions::default()
        },
    )
    .unwrap();
    let g = client(&s);
    let _h = g.grasp(0.0, 2.0, 0.3).unwrap();
    until("approach", Duration::from_secs(5), || {
        s.plant().command_duty > 0.0
    });
    // Dropping the client joins its threads and closes the socket; the link is lost from then.
    let dropped_at = s.plant().time;
    drop(g);
    until("motor off", Duration::from_secs(10), || {
        s.plant().command_duty == 0.0
    });
    let stopped_at = s
        .plant()
        .motor_stopped_at
        .expect("the motor was running and stopped");
    // Within the default watchdog period (the server's client timeout, 250 ms), on the device's
    // clock, though the grasp's handle is still alive.
    let stopped_after = stopped_at - dropped_at;
    let watchdog = ServerOptions::default().client_timeout.as_secs_f64();
    assert!(
        (0.0..watchdog).contains(&stopped_after),
        "stopped {stopped_after} s after the drop, watchdog {watchdog} s"
    );
    assert_eq!(s.stats().link_losses, 1, "{:?}", s.stats());
    // A new client sees the fault, clears it and grasps.
    let g = client(&s);
    let st = g.status().unwrap();
    assert!(st.link_lost && st.fault.is_some(), "{st:?}");
    assert!(matches!(
        g.grasp(0.0, 2.0, 0.3),
        Err(Error::Fault {
            link_lost: true,
            ..
        })
    ));
    g.reset_fault().unwrap();
    let mut h = g.grasp(0.0, 2.0, 0.3).unwrap();
    assert!(h.wait(Duration::from_secs(30)).unwrap().reached_goal);
}

#[test]
fn a_silent_goal_owner_loses_the_link_after_the_client_timeout() {
    let s = server(Pace::Realtime);
    let mut raw = TcpStream::connect(s.local_addr()).unwrap();
    let mut f = [0u8; MAX_ENCODED];
    let n = encode(
        &Command::Grasp {
            force: 2.0,
            approach_duty: 0.3,
        },
        &mut f,
    )
    .unwrap();
    raw.write_all(&f[..n]).unwrap();
    until("approach", Duration::from_secs(5), || {
        s.plant().command_duty > 0.0
    });
    until("motor off", Duration::from_secs(10), || {
        s.plant().command_duty == 0.0
    });
    assert_eq!(s.stats().link_losses, 1);
    drop(raw);
}

#[test]
fn telemetry_at_the_sample_rate_has_no_gaps() {
    let s = server(Pace::Realtime);
    let g = client(&s);
    let rx = g.telemetry(1).unwrap();
    let mut last: Option<u64> = None;
    let mut n = 0;
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(500) {
        let t = rx.recv_timeout(Duration::from_secs(1)).unwrap();
        if let Some(l) = last {
            assert_eq!(t.now_us - l, 1000, "a telemetry frame is missing");
        }
        last = Some(t.now_us);
        n += 1;
    }
    assert!(n > 100, "{n}");
    assert_eq!(s.stats().dropped, 0);
}

#[test]
fn many_clients_each_get_every_result_once() {
    // The 50 × 100 runs as `cargo run --release --example load -p piezogrip-virtual`;
    // this is the same protocol at a size a debug test suite affords.
    let (clients, grasps) = (4, 2);
    let s = server(Pace::Fast);
    let addr = s.local_addr().to_string();
    let results: Vec<usize> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..clients)
            .map(|_| {
                let addr = addr.clone();
                sc.spawn(move || {
                    let g = Gripper::connect(
                        &Endpoint::Tcp(addr),
                        Options {
                            timeout: Duration::from_secs(10),
                            ..Options::default()
                        },
                    )
                    .unwrap();
                    let mut got = 0;
                    let deadline = Instant::now() + Duration::from_secs(120);
                    while got < grasps {
                        assert!(Instant::now() < deadline, "load test too slow");
                        match g.grasp(0.0, 2.0, 0.5) {
                            Ok(mut h) => {
                                let r = h.wait(Duration::from_secs(60)).unwrap();
                                assert!(r.reached_goal, "{r:?}");
                                got += 1;
                                loop {
                                    match g.release() {
                                        Ok(mut h) => {
                                            h.wait(Duration::from_secs(60)).unwrap();
                                            break;
                                        }
                                        Err(e) if is_busy(&e) => {
                                            std::thread::sleep(Duration::from_millis(5))
                                        }
                                        Err(e) => panic!("{e}"),
                                    }
                                }
                            }
                            Err(e) if is_busy(&e) => std::thread::sleep(Duration::from_millis(5)),
                            Err(e) => panic!("{e}"),
                        }
                    }
                    got
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(results, vec![grasps; clients]);
    assert_eq!(s.stats().link_losses, 0);
}

#[test]
fn a_held_object_belongs_to_its_client_until_it_releases_or_leaves() {
    let s = server(Pace::Fast);
    let (a, b) = (client(&s), client(&s));
    let r = a
        .grasp(0.0, 2.0, 0.5)
        .unwrap()
        .wait(Duration::from_secs(60))
        .unwrap();
    assert!(r.reached_goal);
    assert!(is_busy(&b.grasp(0.0, 3.0, 0.5).err().unwrap()));
    assert!(is_busy(&b.release().err().unwrap()));
    // Still held, at A's force, motor off.
    assert_eq!(b.status().unwrap().phase, Some(GraspPhase::Hold));
    drop(a);
    // A left while holding: no link loss (the device keeps holding), and B may take over.
    let mut h = loop {
        match b.release() {
            Ok(h) => break h,
            Err(e) if is_busy(&e) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => panic!("{e}"),
        }
    };
    assert_eq!(
        h.wait(Duration::from_secs(60)).unwrap().phase,
        Some(GraspPhase::Open)
    );
    assert_eq!(s.stats().link_losses, 0);
}

#[test]
fn contact_is_detected_within_5_ms_of_the_plants_first_touch() {
    // The latency contract, against the plant's own contact flag (simulated time).
    let rows =
        piezogrip_virtual::accuracy::run(&piezogrip_plant::Apparatus::rhino_xr1(), &[2.7], &[1.0])
            .unwrap();
    let r = rows[0];
    assert!(r.reached_goal, "{r:?}");
    let lat = r.detection_latency.unwrap();
    assert!((0.0..=0.005).contains(&lat), "{lat} s");
    // The film's spike comes first: contact is declared long before the force is reached.
    assert!(r.time_to_contact.unwrap() < r.time_to_force.unwrap());
}
