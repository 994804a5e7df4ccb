//! Turns `PIEZOGRIP_BROWSER_TESTS=1` into the `piezogrip_browser_tests` cfg, so that the
//! headless-Chromium tests are reported as ignored (not passed) when they cannot run.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(piezogrip_browser_tests)");
    println!("cargo::rerun-if-env-changed=PIEZOGRIP_BROWSER_TESTS");
    if std::env::var("PIEZOGRIP_BROWSER_TESTS").as_deref() == Ok("1") {
        println!("cargo::rustc-cfg=piezogrip_browser_tests");
    }
}
