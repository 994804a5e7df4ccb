#!/usr/bin/env bash
# The Cortex-M4F cross build and processor-in-the-loop tools, from Debian's packages only
# (no toolchain download): Debian's rustc/cargo with the core sources for build-std, LLVM's
# linker, QEMU's Arm machines and the Arm binutils (size, objdump). Idempotent: installs only
# what is missing, then builds both firmware images and reports their sizes.
#
# Usage: bash .ci/cross.sh [--no-build]
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
command -v /usr/bin/rustc >/dev/null 2>&1 || need+=(rustc-web)
command -v /usr/bin/cargo >/dev/null 2>&1 || need+=(cargo-web)
[ -d /usr/lib/rustlib/src/rust/library/core ] || need+=(rust-web-src)
command -v ld.lld-22 >/dev/null 2>&1 || need+=(lld-22)
command -v qemu-system-arm >/dev/null 2>&1 || need+=(qemu-system-arm)
command -v arm-none-eabi-objdump >/dev/null 2>&1 || need+=(binutils-arm-none-eabi)
if [ ${#need[@]} -gt 0 ]; then
  echo "== installing (Debian) ${need[*]}"
  apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

[ "${1:-}" = "--no-build" ] && exit 0

# Debian's compiler named explicitly: rustup's proxies come first on PATH.
export RUSTC=/usr/bin/rustc RUSTDOC=/usr/bin/rustdoc RUSTC_BOOTSTRAP=1
export CARGO_TARGET_THUMBV7EM_NONE_EABIHF_LINKER=ld.lld-22
xbuild() { # crate dir, extra cargo args
  local dir=$1; shift
  (cd "$dir" && /usr/bin/cargo build -q --release --locked -Z build-std=core \
    --target thumbv7em-none-eabihf "$@")
}
echo "== cross build: crates/firmware-m4 (QEMU mps2-an386)"
xbuild crates/firmware-m4
arm-none-eabi-size crates/firmware-m4/target/thumbv7em-none-eabihf/release/piezogrip-firmware-m4
