//! End to end in a real browser: the server on an ephemeral port of 127.0.0.1, Debian's headless
//! Chromium loading the page, and the DOM it ends with (`--dump-dom`), which holds what the
//! page's JavaScript fetched and rendered.
//!
//! Gated: the tests run only when the crate was built with `PIEZOGRIP_BROWSER_TESTS=1` in the
//! environment (CI installs `chromium` and sets it; `build.rs` turns it into the
//! `piezogrip_browser_tests` cfg); otherwise the harness reports them as *ignored*, not passed.
//! `PIEZOGRIP_CHROMIUM` overrides the browser path (default `/usr/bin/chromium`).

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long Chromium may take before the test gives up on it.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(120);

/// Loads `path` (e.g. `/?gain=300`) from a fresh server in headless Chromium and returns the DOM.
fn dump_dom(path: &str) -> String {
    let chromium =
        std::env::var("PIEZOGRIP_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    assert!(
        std::path::Path::new(&chromium).exists(),
        "PIEZOGRIP_BROWSER_TESTS=1 but {chromium} does not exist: `apt-get install -y chromium`"
    );
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let addr = listener.local_addr().unwrap();
    runtime.spawn(async move { axum::serve(listener, piezogrip_dashboard::app()).await });

    let profile = tempfile::tempdir().unwrap();
    let mut child = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--virtual-time-budget=8000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("http://{addr}{path}"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {chromium}: {e}"));
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut dom = String::new();
        stdout.read_to_string(&mut dom).map(|_| dom)
    });
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > BROWSER_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("Chromium did not finish within {BROWSER_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let dom = reader.join().unwrap().unwrap();
    assert!(status.success(), "Chromium exited with {status}");
    runtime.shutdown_background();
    dom
}

/// The opening tag of the element with `id`, and what follows it up to `until`.
fn element<'a>(dom: &'a str, id: &str, until: &str) -> &'a str {
    let at = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no element #{id} in the DOM"));
    let start = dom[..at].rfind('<').unwrap();
    let end = dom[at..]
        .find(until)
        .map_or(dom.len(), |e| at + e + until.len());
    &dom[start..end]
}

fn opening_tag(html: &str) -> &str {
    &html[..html.find('>').unwrap() + 1]
}

#[test]
#[cfg_attr(
    not(piezogrip_browser_tests),
    ignore = "set PIEZOGRIP_BROWSER_TESTS=1 (and install chromium) to run the browser tests"
)]
fn page_renders_its_views_in_headless_chromium() {
    // §4.1 Test 1a: K = 300, ℓ = 0, read by the page from its URL.
    let dom = dump_dom("/?gain=300&rate_gain=0&loop=fig1");

    // The step-response SVG, fetched and placed by the script.
    let plot = element(&dom, "step-plot", "</svg>");
    assert!(plot.contains("<svg"), "no SVG in #step-plot: {plot:.300}");
    assert!(
        plot.contains("Closed-loop step response (Figure 1)"),
        "the step figure's title is missing"
    );
    assert!(plot.contains("K = 300, ℓ = 0"));

    // The metrics table, filled in from /api/step (python-control: rise 0.0370 s, 12.17 %).
    let metrics = element(&dom, "metrics", "</table>");
    assert!(
        opening_tag(metrics).contains("data-state=\"ready\""),
        "the metrics table was not filled: {}",
        opening_tag(metrics)
    );
    assert!(
        metrics.contains("<td data-key=\"rise_time\">37.00 ms</td>"),
        "{metrics}"
    );
    assert!(
        metrics.contains("<td data-key=\"overshoot\">12.17 %</td>"),
        "{metrics}"
    );
    // Four closed-loop poles with ℓ = 0.
    let poles = element(&dom, "poles", "</table>");
    assert_eq!(poles.matches("<tr").count(), 1 + 4, "{poles}");

    // The root locus and the margins.
    let locus = element(&dom, "locus-plot", "</svg>");
    assert!(locus.contains("Root locus against K — ℓ = 0 (Figure 1)"));
    let margins = element(&dom, "margins", "</table>");
    assert!(
        margins.contains("<td data-key=\"critical_gain\">1192.3530</td>"),
        "{margins}"
    );

    // The claims table from /api/reproduce.
    let claims = element(&dom, "claims", "</table>");
    assert!(
        opening_tag(claims).contains("data-state=\"ready\""),
        "{}",
        opening_tag(claims)
    );
    // No error box is showing.
    for id in ["step-error", "locus-error", "margins-error", "form-error"] {
        assert!(
            opening_tag(element(&dom, id, ">")).contains("hidden"),
            "#{id} is showing"
        );
    }
}

#[test]
#[cfg_attr(
    not(piezogrip_browser_tests),
    ignore = "set PIEZOGRIP_BROWSER_TESTS=1 (and install chromium) to run the browser tests"
)]
fn page_shows_the_servers_error_for_an_unstable_loop() {
    let dom = dump_dom("/?gain=1500&rate_gain=0");
    let error = element(&dom, "step-error", "</p>");
    assert!(!opening_tag(error).contains("hidden"), "{error}");
    assert!(
        error.contains("No result: the closed loop is unstable (K = 1500, ℓ = 0)"),
        "{error}"
    );
    assert!(!element(&dom, "step-plot", "</div>").contains("<svg"));
    assert!(element(&dom, "margins", "</table>").contains("UNSTABLE"));
}
