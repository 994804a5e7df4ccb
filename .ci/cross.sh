#!/usr/bin/env bash
# The Cortex-M4F cross build and processor-in-the-loop tools, from Debian's packages only
# (no toolchain download): Debian's rustc/cargo with the core sources for build-std, LLVM's
# linker, QEMU's Arm machines, the Arm binutils (size, objdump) and Debian's clippy. Idempotent:
# installs only what is missing, then builds both firmware images (QEMU mps2-an386 and the
# STM32F407 board), lints them with clippy, reports their sizes and fails when the board image's
# flash exceeds its budget.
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
# Debian's clippy for Debian's rustc (rustup's clippy is another compiler version).
[ -x /usr/bin/cargo-clippy ] && [ -x /usr/bin/clippy-driver ] || need+=(rust-web-clippy)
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
# The board image's flash budget (issue 12): .vector_table + .text + .rodata + .data ≤ 64 KiB.
BOARD_FLASH_MAX=65536
images=(
  "crates/firmware-m4|QEMU mps2-an386|piezogrip-firmware-m4"
  # The board crate shares firmware-m4's target directory (its .cargo/config.toml), so that
  # build-std's core is compiled once for both.
  "crates/firmware-stm32f4|STM32F407 board, 168 MHz|piezogrip-firmware-stm32f4"
)
for entry in "${images[@]}"; do
  IFS='|' read -r dir what bin <<<"$entry"
  start=$(date +%s)
  echo "== cross build: $dir ($what)"
  xbuild "$dir"
  # Debian's cargo has no clippy subcommand of its own: call Debian's cargo-clippy, which runs
  # Debian's cargo ($CARGO) with Debian's clippy-driver beside it. Only the image crate is
  # linted here; the firmware and link crates are linted in the host workspace.
  echo "== clippy: $dir"
  (cd "$dir" && CARGO=/usr/bin/cargo /usr/bin/cargo-clippy clippy -q --release --locked \
    -Z build-std=core --target thumbv7em-none-eabihf -- -D warnings)
  # The host workspace's `cargo fmt --all` does not reach these excluded crates.
  cargo fmt --check --manifest-path "$dir/Cargo.toml"
  elf="crates/firmware-m4/target/thumbv7em-none-eabihf/release/$bin"
  arm-none-eabi-size "$elf"
  echo "   ($dir: build + clippy $(($(date +%s) - start)) s)"
done

# Flash = what the linker places in the FLASH region's load image (size -A, bytes).
flash=$(arm-none-eabi-size -A crates/firmware-m4/target/thumbv7em-none-eabihf/release/piezogrip-firmware-stm32f4 |
  awk '$1==".vector_table"||$1==".text"||$1==".rodata"||$1==".data"{s+=$2} END{print s+0}')
echo "== STM32F407 image flash: $flash B (.vector_table + .text + .rodata + .data; budget $BOARD_FLASH_MAX B)"
if [ "$flash" -le 0 ] || [ "$flash" -gt "$BOARD_FLASH_MAX" ]; then
  echo "error: the STM32F407 image's flash, $flash B, is outside (0, $BOARD_FLASH_MAX] B" >&2
  exit 1
fi
