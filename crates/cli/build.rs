//! `cfg(pil_tests)` when PIEZOGRIP_PIL_TESTS=1 (as in crates/pil/build.rs): the CLI tests that
//! need QEMU and the firmware image (`virtual --pil`) then run, and fail if they are missing,
//! instead of being reported as ignored.
fn main() {
    println!("cargo:rustc-check-cfg=cfg(pil_tests)");
    println!("cargo:rerun-if-env-changed=PIEZOGRIP_PIL_TESTS");
    if std::env::var("PIEZOGRIP_PIL_TESTS").is_ok_and(|v| v == "1") {
        println!("cargo:rustc-cfg=pil_tests");
    }
}
