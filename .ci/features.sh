#!/usr/bin/env bash
# The README's two commands share one build: every library unit `cargo run -p piezogrip` builds
# must be one `cargo test --workspace --all-features` builds too (same package, features, mode
# and profile), or the second command recompiles it and all that depends on it. The features
# the test build adds are named in crates/cli/Cargo.toml; this compares the two unit graphs
# (cargo's --unit-graph, nightly only, resolves and builds nothing) and names any unit that
# differs, with the features of each side.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cargo +nightly build -p piezogrip --unit-graph -Z unstable-options >"$tmp/run.json"
cargo +nightly test --workspace --all-features --no-run --unit-graph -Z unstable-options >"$tmp/test.json"
python3 - "$tmp/run.json" "$tmp/test.json" <<'PY'
import json, sys

def units(path):
    d = {}
    for u in json.load(open(path))["units"]:
        kind = u["target"]["kind"]
        if "lib" in kind or "rlib" in kind or "proc-macro" in kind:
            key = (tuple(sorted(u["features"])), u["mode"], u["profile"]["opt_level"], u.get("platform"))
            d.setdefault(u["pkg_id"], set()).add(key)
    return d

run, test = units(sys.argv[1]), units(sys.argv[2])
bad = sorted(p for p in run if run[p] - test.get(p, set()))
for p in bad:
    print(f"  {p}: run builds {sorted(run[p] - test.get(p, set()))}, test builds {sorted(test.get(p, set()))}")
if bad:
    print(f"FAIL: {len(bad)} of the main job's {len(run)} library units are built differently by the test command;"
          " add the features the test build turns on to crates/cli/Cargo.toml's unification block")
    sys.exit(1)
print(f"== the main job's {len(run)} library units are all shared with the test build")
PY
