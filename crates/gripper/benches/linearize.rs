//! `linearize` on the default gripper (issue 11's target: ≤ 1 s): three simulated step tests
//! and the least-squares fit.

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_gripper::linearize::{Options, Parts, linearize};
use piezogrip_plant::Apparatus;

fn bench(c: &mut Criterion) {
    let a = Apparatus::rhino_xr1();
    c.bench_function("linearize_rhino_xr1_full_2.7N", |b| {
        b.iter(|| linearize(&a, &Options::default()).unwrap())
    });
    let o = Options {
        parts: Parts::Linear,
        ..Options::default()
    };
    c.bench_function("linearize_rhino_xr1_linear_parts", |b| {
        b.iter(|| linearize(&a, &o).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
