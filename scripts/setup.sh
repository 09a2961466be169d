#!/usr/bin/env bash
# Installs the system packages the build and the tests need, once: libclang for fmi-sys's
# bindgen, fontconfig and a font for the plots, valgrind for the leak checks, and the
# de_DE.UTF-8 locale for the decimal-comma test. Idempotent; quiet when all is there.
set -euo pipefail

packages=(libclang-dev pkg-config libfontconfig1-dev fonts-dejavu-core valgrind locales python3-venv)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if ! locale -a 2>/dev/null | grep -qi '^de_DE\.utf-\?8$'; then
  echo "setup: generating the de_DE.UTF-8 locale"
  as_root sed -i 's/^# *de_DE.UTF-8 UTF-8/de_DE.UTF-8 UTF-8/' /etc/locale.gen
  as_root locale-gen >/dev/null
fi

# Windows cross build and its test under wine (docs/windows.md, scripts/test-windows.sh).
win_missing=()
for p in wine64 gcc-mingw-w64-x86-64; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || win_missing+=("$p")
done
if [ ${#win_missing[@]} -gt 0 ]; then
  echo "setup: installing ${win_missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${win_missing[@]}" >/dev/null
fi
if ! [ -d "$(rustc --print sysroot)/lib/rustlib/x86_64-pc-windows-gnu/lib" ]; then
  echo "setup: adding the Rust target x86_64-pc-windows-gnu"
  rustup target add x86_64-pc-windows-gnu >/dev/null 2>&1
fi

# FMI 3.0 aarch64-linux binaries, cross-built and run under qemu-user (docs/fmi3.md), and
# headless Chromium for the documentation pages' screenshots (scripts/render-docs.sh).
extra_missing=()
for p in gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user chromium; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || extra_missing+=("$p")
done
if [ ${#extra_missing[@]} -gt 0 ]; then
  echo "setup: installing ${extra_missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${extra_missing[@]}" >/dev/null
fi
if ! [ -d "$(rustc --print sysroot)/lib/rustlib/aarch64-unknown-linux-gnu/lib" ]; then
  echo "setup: adding the Rust target aarch64-unknown-linux-gnu"
  rustup target add aarch64-unknown-linux-gnu >/dev/null 2>&1
fi

# The master's Model Exchange method (`--features model-exchange`, src/master/model_exchange/):
# SUNDIALS' CVODE from Debian (6.4); sundials-sys binds it with bindgen (libclang, above). Only
# the tests of that feature need it: the Co-Simulation build and the paper's run do not.
if ! dpkg-query -W -f='${Status}' libsundials-dev 2>/dev/null | grep -q "install ok installed"; then
  echo "setup: installing libsundials-dev"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libsundials-dev >/dev/null
fi

# The formatter and the linter .ci/run calls.
if ! cargo fmt --version >/dev/null 2>&1 || ! cargo clippy --version >/dev/null 2>&1; then
  echo "setup: adding the rustfmt and clippy components"
  rustup component add rustfmt clippy >/dev/null 2>&1
fi
