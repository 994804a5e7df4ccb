//! The slip detector and the force controller per sample, on the host.
//!
//! The detector runs at 10 kHz and the controller at 1 kHz, so one detector sample costs
//! `detector + controller / 10`; `slip/detector_plus_controller` runs both for each detector
//! sample (the worst sample, when both fall due) — the figure held to the ≤ 40 ns budget.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{
    ControllerConfig, ForceController, SensorReadings, SlipDetector, SlipDetectorConfig,
};

fn bench(c: &mut Criterion) {
    // A film signal: noise-like LCG values plus a 2 kHz tone, 4096 samples.
    let mut s = 1u32;
    let film: Vec<f32> = (0..4096)
        .map(|k| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let n = (s >> 8) as f32 / 16_777_216.0 - 0.5;
            1e-4 * n + 1e-4 * (k as f32 * 1.2566).sin()
        })
        .collect();
    let mut det = SlipDetector::try_new(SlipDetectorConfig::default()).unwrap();
    let mut i = 0usize;
    c.bench_function("slip/detector", |b| {
        b.iter(|| {
            let x = film[i & 4095];
            i = i.wrapping_add(1);
            black_box(det.update(black_box(x), (i & 63) == 0, 2.0, true))
        })
    });
    let mut ctl = ForceController::try_new(ControllerConfig::default()).unwrap();
    ctl.set_setpoint(Newtons(2.7));
    let mut det = SlipDetector::try_new(SlipDetectorConfig::default()).unwrap();
    let mut k = 0u64;
    c.bench_function("slip/detector_plus_controller", |b| {
        b.iter(|| {
            let x = film[(k & 4095) as usize];
            k = k.wrapping_add(1);
            let d = det.update(black_box(x), false, 2.7, true);
            let out = ctl.update(black_box(SensorReadings::new(
                Volts(2.5 + 0.044 * 2.6),
                Some(Volts(x)),
                k * 1000,
            )));
            black_box((d, out))
        })
    });
    assert_eq!(
        ctl.fault(),
        None,
        "the benchmark must run the unfaulted path"
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
