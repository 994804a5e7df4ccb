//! The speed requirement of issue 15: the `lift` scenario (grasp, lift, hold, put down, release:
//! 2.1 s simulated) with the friction contact, the shear channel, PWM pickup, noise, the
//! firmware's sequencer at 1 kHz and its slip detector at 10 kHz. ≥ 250× real time means the
//! 2.1 s run in ≤ 8.4 ms.

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{SlipOptions, run_slip};
use std::hint::black_box;

fn lift(c: &mut Criterion) {
    let app = Apparatus::rhino_xr1();
    let o = SlipOptions::lift(0.3, 0.6, 1.75, true, 1);
    c.bench_function("slip_lift_2.1s_shear_on", |b| {
        b.iter(|| black_box(run_slip(black_box(&app), &o, false).unwrap().summary))
    });
}

criterion_group!(benches, lift);
criterion_main!(benches);
