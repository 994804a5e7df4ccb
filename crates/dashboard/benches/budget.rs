//! The per-unit costs behind `budget` (the request budget's estimates), measured on whole
//! requests through the router (`oneshot`, no socket) and on the library calls they make:
//!
//! - `locus/thesis`: `/api/rlocus` at K = 300, ℓ = 25 — 601 root findings of the order-6
//!   characteristic polynomial (`budget::ROOTS6_SECONDS` is twice the per-gain share);
//! - `tune/thesis`: `/api/tune` on the default box (`budget::EVALUATION6_SECONDS` ×
//!   the evaluations it reports bounds it);
//! - `step/thesis`: `/api/step` with its defaults (the samples × states of `SAMPLE_STATE_SECONDS`);
//! - `simulate/force-step-0.5s`: `/api/simulate?t_end=0.5` on a fresh router (no cache).
//!
//! Run: `cargo bench -p piezogrip-dashboard --bench budget -- --warm-up-time 1
//! --measurement-time 3`.

use axum::body::Body;
use axum::http::{Request, header};
use criterion::{Criterion, criterion_group, criterion_main};
use http_body_util::BodyExt;
use piezogrip_dashboard::app;
use tower::ServiceExt;

fn get(rt: &tokio::runtime::Runtime, router: &axum::Router, uri: &str) -> usize {
    rt.block_on(async {
        let request = Request::get(uri)
            .header(header::HOST, "127.0.0.1")
            .body(Body::empty())
            .unwrap();
        let response = router.clone().oneshot(request).await.unwrap();
        assert!(
            response.status().is_success(),
            "{uri}: {}",
            response.status()
        );
        response
            .into_body()
            .collect()
            .await
            .unwrap()
            .to_bytes()
            .len()
    })
}

/// `/api/margins` for 10⁶/((s+1)(s+2)…(s+10)).
const ORDER_12: &str = "/api/margins?plant=1e6%2F((s%2B1)*(s%2B2)*(s%2B3)*(s%2B4)*(s%2B5)*(s%2B6)*(s%2B7)*(s%2B8)*(s%2B9)*(s%2B10))";

fn bench(c: &mut Criterion) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let router = app();
    c.bench_function("step/thesis", |b| b.iter(|| get(&rt, &router, "/api/step")));
    c.bench_function("locus/thesis", |b| {
        b.iter(|| get(&rt, &router, "/api/rlocus"))
    });
    c.bench_function("margins/thesis", |b| {
        b.iter(|| get(&rt, &router, "/api/margins"))
    });
    // A tenth-order plant (with the rate sensor, a closed loop of order 12): the estimate's
    // cubic scaling in the degree checked against a second point.
    c.bench_function("margins/order-12", |b| {
        b.iter(|| get(&rt, &router, ORDER_12))
    });
    c.bench_function("tune/thesis", |b| b.iter(|| get(&rt, &router, "/api/tune")));
    c.bench_function("simulate/force-step-0.5s", |b| {
        b.iter(|| get(&rt, &app(), "/api/simulate?t_end=0.5"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
