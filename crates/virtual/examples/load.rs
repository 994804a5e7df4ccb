//! The load test at full size: `cargo run --release -p piezogrip-virtual --example load
//! [CLIENTS] [GRASPS]` (default 50 × 100) against one fast-paced virtual gripper on 127.0.0.1
//! port 0. Each client grasps (retrying while another client's goal is active), waits for its
//! result, releases and waits; the run checks that every client got exactly GRASPS results,
//! each reaching its goal, and prints the server's counters.

use piezogrip_driver::{Endpoint, Gripper, Options, is_busy};
use piezogrip_virtual::{Pace, Server, ServerOptions};
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let clients: usize = args.next().map_or(Ok(50), |s| s.parse())?;
    let grasps: usize = args.next().map_or(Ok(100), |s| s.parse())?;
    let s = Server::start(
        "127.0.0.1:0".parse()?,
        ServerOptions {
            pace: Pace::Fast,
            client_timeout: Duration::from_secs(5),
            ..ServerOptions::default()
        },
    )?;
    let addr = s.local_addr().to_string();
    let start = Instant::now();
    let counts: Vec<Result<usize, String>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..clients)
            .map(|_| {
                let addr = addr.clone();
                sc.spawn(move || -> Result<usize, String> {
                    let o = Options {
                        timeout: Duration::from_secs(30),
                        ..Options::default()
                    };
                    let g = Gripper::connect(&Endpoint::Tcp(addr), o).map_err(|e| e.to_string())?;
                    let mut got = 0;
                    while got < grasps {
                        match g.grasp(0.0, 2.0, 0.5) {
                            Ok(mut h) => {
                                let r = h
                                    .wait(Duration::from_secs(600))
                                    .map_err(|e| e.to_string())?;
                                if !r.reached_goal {
                                    return Err(format!("a grasp did not reach its goal: {r:?}"));
                                }
                                got += 1;
                                loop {
                                    match g.release() {
                                        Ok(mut h) => {
                                            h.wait(Duration::from_secs(600))
                                                .map_err(|e| e.to_string())?;
                                            break;
                                        }
                                        Err(e) if is_busy(&e) => {
                                            std::thread::sleep(Duration::from_millis(5))
                                        }
                                        Err(e) => return Err(e.to_string()),
                                    }
                                }
                            }
                            Err(e) if is_busy(&e) => std::thread::sleep(Duration::from_millis(5)),
                            Err(e) => return Err(e.to_string()),
                        }
                    }
                    Ok(got)
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err("client panicked".into())))
            .collect()
    });
    let wall = start.elapsed();
    let ok = counts
        .iter()
        .filter(|c| c.as_ref().is_ok_and(|&n| n == grasps))
        .count();
    let st = s.stats();
    println!(
        "{clients} clients x {grasps} grasps: {ok} clients got exactly {grasps} results; wall {:.1} s; server: {st:?}",
        wall.as_secs_f64()
    );
    for (i, c) in counts.iter().enumerate() {
        if let Err(e) = c {
            println!("client {i}: {e}");
        }
    }
    if ok == clients {
        Ok(())
    } else {
        Err("lost or failed results".into())
    }
}
