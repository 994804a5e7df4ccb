//! A bounded load test of the dashboard on 127.0.0.1 (issue 16): 200 concurrent clients, a few
//! thousand requests with the pathological ones of issue 16 mixed in, and slow clients — some
//! sending their headers a byte at a time, some sending nothing — that the server must time out.
//!
//! What is checked: every response is a well-formed HTTP/1.1 response whose status is one the
//! crate documents for that request (200, 400, 403, 422; 503 and 504 are the documented answers
//! of an overloaded server and are counted, anything else 5xx fails), whose body is JSON or SVG
//! as its `Content-Type` says; every slow client is disconnected within the header timeout plus
//! a margin. Latency (p50, p99) and the process's peak resident memory (`VmHWM` of
//! `/proc/self/status`: server and clients together) are printed, not asserted — speed is the
//! benchmarks' business. `PIEZOGRIP_LOAD_REQUESTS` sets the requests per client (default 10).
//!
//! Run with `cargo test -p piezogrip-dashboard --test load -- --nocapture` to see the figures.

use piezogrip_dashboard::{Connections, app, serve_on};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

const CLIENTS: usize = 200;
const HEADER_TIMEOUT: Duration = Duration::from_secs(2);

/// A request of the mix and the statuses the crate documents for it.
struct Case {
    uri: &'static str,
    host: &'static str,
    ok: &'static [u16],
}

const OK: &[u16] = &[200];
const BAD: &[u16] = &[400];
const UNANSWERABLE: &[u16] = &[422];

const MIX: &[Case] = &[
    Case {
        uri: "/api/step",
        host: "127.0.0.1",
        ok: OK,
    },
    Case {
        uri: "/api/step?gain=500&rate_gain=10",
        host: "localhost",
        ok: OK,
    },
    Case {
        uri: "/api/step.svg?gain=200",
        host: "127.0.0.1",
        ok: OK,
    },
    Case {
        uri: "/api/rlocus?gain=300",
        host: "127.0.0.1",
        ok: OK,
    },
    Case {
        uri: "/api/margins?gain=700&rate_gain=5",
        host: "[::1]",
        ok: OK,
    },
    Case {
        uri: "/api/simulate?t_end=0.5",
        host: "127.0.0.1",
        ok: OK,
    },
    Case {
        uri: "/api/step?gain=1e-320",
        host: "127.0.0.1",
        ok: BAD,
    },
    Case {
        uri: "/api/tune?gain_min=1e-320&gain_max=1e-310",
        host: "127.0.0.1",
        ok: BAD,
    },
    Case {
        uri: "/api/step?plant=1e-320%2F(s%2B1)",
        host: "127.0.0.1",
        ok: BAD,
    },
    Case {
        uri: "/api/step?t_end=1e-5",
        host: "127.0.0.1",
        ok: UNANSWERABLE,
    },
    Case {
        uri: "/api/step?gain=5000&rate_gain=0",
        host: "127.0.0.1",
        ok: UNANSWERABLE,
    },
    Case {
        uri: "/api/simulate?scenario=dc-response&t_end=1e-5",
        host: "127.0.0.1",
        ok: &[200, 400, 422],
    },
    Case {
        uri: "/api/step?plant=((((((((((s))))))))))",
        host: "127.0.0.1",
        ok: &[400, 422],
    },
    Case {
        uri: "/api/step?gian=3",
        host: "127.0.0.1",
        ok: BAD,
    },
    Case {
        uri: "/api/step",
        host: "evil.example",
        ok: &[403],
    },
    Case {
        uri: "/api/nowhere",
        host: "127.0.0.1",
        ok: &[404],
    },
];

/// Heavy requests, one in every `TUNE_EVERY` of the mix (a tune is ~100× a step).
const TUNE: Case = Case {
    uri: "/api/tune",
    host: "127.0.0.1",
    ok: OK,
};
const TUNE_EVERY: usize = 200;

struct Answer {
    status: u16,
    latency: Duration,
}

/// One request on a fresh connection; the whole response, checked. The clients are plain
/// blocking sockets on threads of their own, independent of the server's runtime.
fn request(addr: SocketAddr, case: &Case) -> Result<Answer, String> {
    let start = Instant::now();
    let mut stream = TcpStream::connect(addr).map_err(|e| e.to_string())?;
    stream
        .set_read_timeout(Some(Duration::from_secs(120)))
        .map_err(|e| e.to_string())?;
    let head = format!(
        "GET {} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n\r\n",
        case.uri, case.host
    );
    stream
        .write_all(head.as_bytes())
        .map_err(|e| e.to_string())?;
    let mut raw = Vec::new();
    stream
        .read_to_end(&mut raw)
        .map_err(|e| format!("{}: no whole answer: {e}", case.uri))?;
    let latency = start.elapsed();
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .ok_or_else(|| format!("{}: no end of headers", case.uri))?;
    let head = std::str::from_utf8(&raw[..split]).map_err(|e| e.to_string())?;
    let body = &raw[split + 4..];
    let mut lines = head.split("\r\n");
    let status_line = lines.next().unwrap_or("");
    let status: u16 = status_line
        .strip_prefix("HTTP/1.1 ")
        .and_then(|r| r.get(..3))
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| format!("{}: bad status line {status_line:?}", case.uri))?;
    let header = |name: &str| {
        head.split("\r\n").skip(1).find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case(name).then(|| v.trim().to_string())
        })
    };
    if let Some(len) = header("content-length") {
        let len: usize = len
            .parse()
            .map_err(|_| format!("{}: bad length", case.uri))?;
        if len != body.len() {
            return Err(format!(
                "{}: {} body bytes, header says {len}",
                case.uri,
                body.len()
            ));
        }
    }
    let content_type = header("content-type").unwrap_or_default();
    if content_type.starts_with("application/json") {
        let v: serde_json::Value = serde_json::from_slice(body)
            .map_err(|e| format!("{}: {status} body is not JSON: {e}", case.uri))?;
        if status != 200 && v["error"].as_str().is_none_or(|s| s.is_empty()) {
            return Err(format!(
                "{}: {status} without an error message: {v}",
                case.uri
            ));
        }
    } else if content_type == "image/svg+xml" {
        let text = std::str::from_utf8(body).map_err(|e| e.to_string())?;
        roxmltree::Document::parse(text).map_err(|e| format!("{}: bad SVG: {e}", case.uri))?;
    } else {
        return Err(format!(
            "{}: {status} with content type {content_type:?}",
            case.uri
        ));
    }
    let documented_overload = status == 503 || status == 504;
    if !case.ok.contains(&status) && !documented_overload {
        return Err(format!(
            "{}: status {status}, expected one of {:?}: {}",
            case.uri,
            case.ok,
            String::from_utf8_lossy(&body[..body.len().min(300)])
        ));
    }
    Ok(Answer { status, latency })
}

/// A client that sends the start of a request a byte every `pause`, or nothing at all when
/// `pause` is `None`, and returns how long the server kept the connection open.
fn slow_client(addr: SocketAddr, pause: Option<Duration>) -> Duration {
    let start = Instant::now();
    let mut stream = TcpStream::connect(addr).expect("connect");
    let mut buf = [0u8; 1024];
    match pause {
        None => {
            // Nothing sent: the server closes (EOF or reset) once its header timeout passes.
            stream
                .set_read_timeout(Some(Duration::from_secs(60)))
                .unwrap();
            let _ = stream.read(&mut buf);
        }
        Some(pause) => {
            let head = b"GET /api/step HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa";
            stream.set_read_timeout(Some(pause)).unwrap();
            for b in head.iter().cycle().take(600) {
                if stream.write_all(std::slice::from_ref(b)).is_err() {
                    break;
                }
                // The server's answer (a 408 or a close) or the close itself ends the client;
                // a read that times out means the connection is still open.
                match stream.read(&mut buf) {
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                        ) => {}
                    _ => break,
                }
            }
        }
    }
    start.elapsed()
}

fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_hundred_clients_slow_clients_and_hostile_requests() {
    let per_client: usize = std::env::var("PIEZOGRIP_LOAD_REQUESTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(serve_on(
        listener,
        app(),
        Connections {
            max: 512,
            header_timeout: HEADER_TIMEOUT,
        },
        async {
            let _ = stopped.await;
        },
    ));
    let rss_before = peak_rss_kib();

    let slow: Vec<_> = (0..10)
        .map(|i| {
            let pause = (i % 2 == 0).then_some(Duration::from_millis(300));
            std::thread::spawn(move || slow_client(addr, pause))
        })
        .collect();

    let started = Instant::now();
    let clients: Vec<_> = (0..CLIENTS)
        .map(|c| {
            std::thread::spawn(move || {
                let mut answers = Vec::with_capacity(per_client);
                for r in 0..per_client {
                    let n = c * per_client + r;
                    let case = if n.is_multiple_of(TUNE_EVERY) {
                        &TUNE
                    } else {
                        &MIX[(c * 7 + r * 3) % MIX.len()]
                    };
                    answers.push(request(addr, case).map(|a| (case.uri, a)));
                }
                answers
            })
        })
        .collect();
    let mut latencies = Vec::new();
    let mut statuses: BTreeMap<u16, usize> = BTreeMap::new();
    let mut failures = Vec::new();
    let (answers, slow_held) = tokio::task::spawn_blocking(move || {
        let answers: Vec<_> = clients
            .into_iter()
            .map(|c| c.join().expect("client thread"))
            .collect();
        let held: Vec<_> = slow
            .into_iter()
            .map(|s| s.join().expect("slow client thread"))
            .collect();
        (answers, held)
    })
    .await
    .unwrap();
    for client in answers {
        for answer in client {
            match answer {
                Ok((_, a)) => {
                    latencies.push(a.latency);
                    *statuses.entry(a.status).or_default() += 1;
                }
                Err(e) => failures.push(e),
            }
        }
    }
    let wall = started.elapsed();
    // The server still answers after all that.
    let after = tokio::task::spawn_blocking(move || request(addr, &MIX[0]))
        .await
        .unwrap();
    let _ = stop.send(());
    let _ = tokio::time::timeout(Duration::from_secs(30), server).await;

    latencies.sort();
    let total = latencies.len();
    println!(
        "load: {total} requests from {CLIENTS} clients in {:.1} s; statuses {statuses:?}; \
         latency p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms; peak RSS {} KiB (before {} KiB); \
         slow clients held {:?}",
        wall.as_secs_f64(),
        percentile(&latencies, 0.5).as_secs_f64() * 1e3,
        percentile(&latencies, 0.99).as_secs_f64() * 1e3,
        latencies.last().map_or(0.0, |d| d.as_secs_f64() * 1e3),
        peak_rss_kib().unwrap_or(0),
        rss_before.unwrap_or(0),
        slow_held
    );
    assert!(
        failures.is_empty(),
        "{} bad answers, first: {:?}",
        failures.len(),
        &failures[..failures.len().min(5)]
    );
    assert_eq!(total, CLIENTS * per_client);
    assert!(
        after.is_ok_and(|a| a.status == 200),
        "the server answers after the load"
    );
    for held in slow_held {
        // Closed by the header timeout (with the margin of a loaded machine), not by the client
        // giving up (60 s for the silent ones, 600 bytes × 0.3 s = 180 s for the slow ones).
        assert!(
            held < HEADER_TIMEOUT + Duration::from_secs(20),
            "a slow client was held {held:?}"
        );
    }
}
