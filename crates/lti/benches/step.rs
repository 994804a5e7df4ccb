//! The thesis's closed loop (Figure 1, K = 300, ℓ = 25: order 6) step response over 0–2 s at
//! 20,001 points plus its StepInfo — issue 2's speed target is ≤ 150 µs median (python-control:
//! about 145 ms for the same work).

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_lti::*;
use std::hint::black_box;

fn thesis_loop(k: f64, l: f64) -> TransferFunction {
    let dg = Poly::from_descending(&[1.0, 165.0, 7250.0, 75000.0, 0.0]);
    let ng = Poly::from_descending(&[830.0, 830.0 * 5.2]);
    let dr = Poly::from_descending(&[1.0, 1.4e4, 1.8e9]);
    let nr = Poly::from_descending(&[1e6, 0.0]);
    let num = (&ng * &dr).scale(k);
    let den = &(&dg * &dr) + &(&ng * &(&dr + &nr.scale(l))).scale(k);
    TransferFunction::new(num, den).unwrap()
}

fn bench(c: &mut Criterion) {
    let tf = thesis_loop(300.0, 25.0);
    let grid = TimeGrid::try_new(2.0, 1e-4).unwrap();
    assert_eq!(grid.len(), 20_001);
    let opts = StepInfoOptions::default();
    c.bench_function("step_response+step_info/order6/20001pts", |b| {
        b.iter(|| {
            let model = StepModel::new(black_box(&tf)).unwrap();
            let y = model.sample(grid.dt(), grid.len());
            let info = Sampled::on_grid(&grid, &y, &model)
                .unwrap()
                .step_info(model.dc_gain(), &opts)
                .unwrap();
            black_box((y, info))
        })
    });
    c.bench_function("step_response/order6/20001pts", |b| {
        let model = StepModel::new(&tf).unwrap();
        b.iter(|| black_box(model.sample(grid.dt(), grid.len())))
    });
    c.bench_function("poles/order6", |b| {
        b.iter(|| black_box(tf.poles().unwrap()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
