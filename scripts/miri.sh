#!/usr/bin/env bash
# Miri on the export layer's unsafe code (issue 16, item 2): the tests that call the exported
# fmi2 functions in-process on a test model (fmu/export/tests/miri_ffi.rs), with Miri's default
# (permissive) provenance: the export layer keeps FMU states as addresses (exposed provenance), which
# -Zmiri-strict-provenance does not support. Installs the nightly toolchain and its miri and rust-src components when absent.
set -euo pipefail
cd "$(dirname "$0")/.."
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal >/dev/null
rustup component list --toolchain nightly --installed | grep -q '^miri' || rustup component add --toolchain nightly miri rust-src >/dev/null
cargo +nightly miri setup >/dev/null 2>&1
nice -n 10 cargo +nightly miri test -q -p fmi-export --test miri_ffi
