//! Round trips through the driver and the virtual gripper on 127.0.0.1: a status request (the
//! link's latency: frame out, dispatch between two samples, frame back) and a whole grasp with
//! its release on a fast-paced server.

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_driver::{Endpoint, Gripper, Options};
use piezogrip_virtual::{Pace, Server, ServerOptions};
use std::time::Duration;

fn setup(pace: Pace) -> (Server, Gripper) {
    let s = Server::start(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            pace,
            ..ServerOptions::default()
        },
    )
    .unwrap();
    let g = Gripper::connect(
        &Endpoint::Tcp(s.local_addr().to_string()),
        Options {
            timeout: Duration::from_secs(10),
            ..Options::default()
        },
    )
    .unwrap();
    (s, g)
}

fn round_trips(c: &mut Criterion) {
    let (_s, g) = setup(Pace::Realtime);
    c.bench_function("status round trip, realtime 1 kHz server", |b| {
        b.iter(|| g.status().unwrap())
    });
    drop(g);
    let (_s, g) = setup(Pace::Fast);
    let mut group = c.benchmark_group("grasp");
    group.sample_size(10);
    group.bench_function("grasp 2 N + release, fast server", |b| {
        b.iter(|| {
            let r = g
                .grasp(0.0, 2.0, 0.5)
                .unwrap()
                .wait(Duration::from_secs(60))
                .unwrap();
            assert!(r.reached_goal);
            g.release().unwrap().wait(Duration::from_secs(60)).unwrap();
        })
    });
    group.finish();
}

criterion_group!(benches, round_trips);
criterion_main!(benches);
