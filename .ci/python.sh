#!/usr/bin/env bash
# The Python package (crates/python): build the abi3 wheel from a clean virtual environment,
# install it (the install itself needs no Rust), and run its pytest suite against python-control.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${PIEZOGRIP_VENV:-$(mktemp -d)/venv}"
echo "== python: fresh virtual environment in $venv"
python3 -m venv "$venv"
# shellcheck disable=SC1091
source "$venv/bin/activate"
python -m pip install -q --upgrade pip
python -m pip install -q maturin pytest numpy scipy control pandas

# CI builds the wheel with the workspace's dev profile (optimised numerics, see Cargo.toml), so
# that it reuses what the test build compiled instead of building every crate again in release;
# a release wheel (the default, `pip install ./crates/python`) is what the benchmarks measure.
echo "== python: building the wheel (maturin, abi3, profile ${PIEZOGRIP_WHEEL_PROFILE:-dev})"
wheels="$(mktemp -d)"
start=$(date +%s)
MATURIN_PEP517_ARGS="--profile ${PIEZOGRIP_WHEEL_PROFILE:-dev}" \
  python -m pip wheel -q --no-deps ./crates/python -w "$wheels"
echo "   wheel built in $(( $(date +%s) - start )) s: $(ls "$wheels")"
python -m pip install -q --no-index --find-links "$wheels" piezogrip

echo "== python: pytest"
# Run from the tests' directory, so that `import piezogrip` is the installed wheel.
(cd crates/python/tests && python -m pytest -q)

echo "== python: the quickstart example"
MPLBACKEND=Agg python examples/python/quickstart.py >/dev/null
