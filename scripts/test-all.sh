#!/usr/bin/env bash
# Runs every test: builds the FMUs, the Rust unit, C-ABI, conformance and master tests, then
# the FMPy / fmutool / engine / Python-package tests in a venv, then a short run of every fuzz
# target. Exits non-zero on the first failing stage.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh --all
export VENV="${VENV:-$PWD/.venv}"
bash scripts/python-env.sh >/dev/null

# The tests record the importers' results here for the compatibility folder (src/compatibility.rs):
# start empty, so that only this run's results count.
rm -rf out/compatibility-records

echo "== building and packaging the FMUs"
cargo fmus

echo "== Rust tests (with the master's Model Exchange method: SUNDIALS' CVODE built in)"
cargo test --workspace --release

echo "== FMUs built with the release and dev profiles"
bash scripts/test-profiles.sh

echo "== win64 DLLs under wine64"
bash scripts/test-windows.sh

echo "== aarch64-linux binaries of the FMI 3.0 FMUs, our master under qemu-aarch64"
bash scripts/test-aarch64.sh

echo "== Python package of the master (python/: PyO3 + maturin wheel into the venv)"
bash scripts/python-package.sh >/dev/null

echo "== Python tests (FMPy, fmutool, microrobot package)"
"$VENV/bin/python" -m pytest tests/python -q -p no:cacheprovider

echo "== compatibility information: out/compatibility (FMPy's cross-check validator; docs/compatibility.md)"
cargo microrobot compatibility --out out/compatibility
"$VENV/bin/python" -m pytest tests/python/compatibility_check.py -q -p no:cacheprovider

echo "== fuzz targets, a short run of each (scripts/fuzz-short.sh; nightly + cargo-fuzz)"
FUZZ_SECONDS="${FUZZ_SECONDS:-15}" bash scripts/fuzz-short.sh
