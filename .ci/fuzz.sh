#!/usr/bin/env bash
# Fuzzing (issue 16): every cargo-fuzz target in fuzz/ for FUZZ_SECONDS each (default 15) on the
# committed corpus (fuzz/corpus/<target>), new inputs going to a scratch directory so a CI run
# leaves the tree as it was. `FUZZ_KEEP=1 FUZZ_SECONDS=300 bash .ci/fuzz.sh` instead adds what it
# finds to fuzz/corpus and minimises it there (`cargo fuzz cmin`) — the way to grow the corpus.
# A crash, a timeout (> 10 s on one input) or an out-of-memory (> 2 GB) fails the script; the
# reproducer is under fuzz/artifacts/<target>/. Prints the executions each target reached.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
SECS="${FUZZ_SECONDS:-15}"
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz (crates.io)"
  cargo install cargo-fuzz --locked
fi
echo "== cargo fuzz build (nightly)"
cargo +nightly fuzz build -O
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
for t in $(cargo +nightly fuzz list); do
  mkdir -p "corpus/$t" "$scratch/$t"
  if [ "${FUZZ_KEEP:-0}" = 1 ]; then dirs=("corpus/$t"); else dirs=("$scratch/$t" "corpus/$t"); fi
  log="$scratch/$t.log"
  if ! timeout $((SECS + 120)) cargo +nightly fuzz run -O "$t" "${dirs[@]}" -- \
      -max_total_time="$SECS" -timeout=10 -rss_limit_mb=2048 -max_len=8192 >"$log" 2>&1; then
    tail -n 40 "$log"
    echo "FAIL: fuzz target $t (reproducer under fuzz/artifacts/$t/)"
    exit 1
  fi
  echo "$t: $(grep -Eo 'Done [0-9]+ runs in [0-9]+ second' "$log" | tail -n 1)"
  if [ "${FUZZ_KEEP:-0}" = 1 ]; then cargo +nightly fuzz cmin -O "$t" "corpus/$t" >/dev/null 2>&1 || true; fi
done
echo "fuzz ok"
