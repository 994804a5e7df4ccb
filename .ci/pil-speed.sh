#!/usr/bin/env bash
# Wall time of 1 s of processor-in-the-loop force step at 1 kHz and 5 kHz (the issue's targets:
# ≤ 10 s and ≤ 30 s). Not part of the test suite; run after `bash .ci/cross.sh`:
#   bash .ci/pil-speed.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q -p piezogrip  # the test profile: deps at opt-level 3, the workspace at 1
for hz in 1000 5000; do
  start=$(date +%s.%N)
  ./target/debug/piezogrip pil --scenario force-step --t-end 1 --sample-rate "$hz" | grep "processor in the loop"
  end=$(date +%s.%N)
  echo "force-step 1 s at $hz Hz: $(echo "$end - $start" | bc) s wall, QEMU boot included"
done
uptime
