//! Speed targets of issues 2 and 5 on the linear model:
//! - a 100 × 100 grid of (K, ℓ) closed loops with StepInfo each, K in 50..1200, ℓ in 0..80, on
//!   2 cores: ≤ 0.5 s (python-control: about 20 minutes); issue 14 asks ≥ 5,000× python-control
//!   for the Python sweep, which takes [`sweep_linear`] (also timed on one thread: CPU per point);
//! - a linear tune over the same box with zero overshoot: ≤ 50 ms;
//! - a 1,000-sample robust linear tune (±10 %, 95 %): ≤ 5 s;
//! - a 20 × 20 apparatus sweep of 1 s impact tests: ≤ 10 s on 2 cores.

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_tune::*;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let p = Problem::thesis();
    let ks = Range {
        from: 50.0,
        to: 1200.0,
        n: 100,
    }
    .values("gain")
    .unwrap();
    let ls = Range {
        from: 0.0,
        to: 80.0,
        n: 100,
    }
    .values("rate_gain")
    .unwrap();
    let mut g = c.benchmark_group("linear");
    g.sample_size(10);
    g.bench_function("sweep_100x100", |b| {
        b.iter(|| black_box(sweep(&Linear(&p), &ks, &ls, None)))
    });
    // The same grid on the fast path (issue 14: the Python sweep; same metrics to rounding).
    g.bench_function("sweep_linear_100x100", |b| {
        b.iter(|| black_box(sweep_linear(&p, &ks, &ls, None)))
    });
    // One core, for the CPU time per point.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    g.bench_function("sweep_100x100_1thread", |b| {
        b.iter(|| one.install(|| black_box(sweep(&Linear(&p), &ks, &ls, None))))
    });
    g.bench_function("sweep_linear_100x100_1thread", |b| {
        b.iter(|| one.install(|| black_box(sweep_linear(&p, &ks, &ls, None))))
    });
    g.bench_function("tune_zero_overshoot", |b| {
        b.iter(|| black_box(tune_linear(&p).unwrap()))
    });
    g.bench_function("tune_zero_overshoot_p_only", |b| {
        let q = p.proportional_only();
        b.iter(|| black_box(tune_linear(&q).unwrap()))
    });
    g.bench_function("tune_robust_1000", |b| {
        let rp = RobustProblem {
            nominal: p.clone(),
            uncertainty: Uncertainty {
                spread: 0.1,
                samples: 1000,
                seed: 1,
            },
            confidence: 0.95,
        };
        b.iter(|| black_box(tune_robust(&rp).unwrap()))
    });
    g.bench_function("apparatus_sweep_20x20_impact_1s", |b| {
        let e = ApparatusEval::try_new(
            &p,
            piezogrip_plant::Apparatus::rhino_xr1(),
            Test::Impact,
            1.0,
            0,
        )
        .unwrap();
        let ks = Range {
            from: 100.0,
            to: 1200.0,
            n: 20,
        }
        .values("gain")
        .unwrap();
        let ls = Range {
            from: 0.0,
            to: 60.0,
            n: 20,
        }
        .values("rate_gain")
        .unwrap();
        b.iter(|| black_box(sweep(&e, &ks, &ls, None)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
