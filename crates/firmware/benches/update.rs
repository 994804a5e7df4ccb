//! One controller update — conditioning + law + supervisor + dispatch — on the host.
//!
//! The readings change every iteration (a slow triangle on the gauge, a small film signal), so
//! the filters and branches see realistic data, and go through `black_box` so nothing folds.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{ControllerConfig, ForceController, RateSource, SensorReadings};

fn readings(k: u64) -> SensorReadings {
    // Force between 0.45 N and 2.7 N, film ±1 mV.
    let phase = (k % 2000) as f32 / 1000.0;
    let tri = if phase < 1.0 { phase } else { 2.0 - phase };
    let force = 0.45 + 2.25 * tri;
    SensorReadings::new(
        Volts(2.5 + 0.044 * force),
        Some(Volts(if phase < 1.0 { 1e-3 } else { -1e-3 })),
        k * 1000,
    )
}

fn bench(c: &mut Criterion) {
    let inputs: Vec<SensorReadings> = (0..4096).map(readings).collect();
    for (name, source) in [
        ("update/pvdf", RateSource::Pvdf),
        ("update/numeric_derivative", RateSource::NumericDerivative),
    ] {
        let mut ctl = ForceController::try_new(ControllerConfig {
            rate_source: source,
            ..ControllerConfig::default()
        })
        .unwrap();
        ctl.set_setpoint(Newtons(2.7));
        let mut i = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                let r = inputs[i & 4095];
                i = i.wrapping_add(1);
                // Keep time monotonic across criterion's repeated runs: no watchdog trips.
                let r = SensorReadings {
                    now_us: i as u64 * 1000,
                    ..r
                };
                black_box(ctl.update(black_box(r)))
            })
        });
        assert_eq!(
            ctl.fault(),
            None,
            "{name}: the benchmark must run the unfaulted path"
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
