#!/usr/bin/env bash
# Installs the system packages the project needs, once. Idempotent; quiet when all is there.
#
#   bash scripts/setup.sh          the main job (scripts/run-paper.sh): what building the linux64
#                                  FMUs and running the paper's closed loop needs: libclang for
#                                  fmi-sys's bindgen, fontconfig and a font for the plot, cmake
#                                  for the master's built-in SUNDIALS (Model Exchange method)
#   bash scripts/setup.sh --cross  that, plus the cross toolchains of the other platforms: MinGW
#                                  and wine64 (win64, docs/windows.md), Debian's aarch64 gcc and
#                                  qemu-user (aarch64-linux, docs/fmi3.md), cargo-zigbuild and
#                                  zig (macOS, docs/compatibility.md) and rustup's targets;
#                                  `cargo fmus --platform ...` runs it when a toolchain is missing
#   bash scripts/setup.sh --all    that, plus what the test command needs: valgrind, the de_DE
#                                  locale, python3-venv, headless Chromium, rustfmt and clippy
set -euo pipefail
cd "$(dirname "$0")/.."

level=main
case "${1:-}" in
  "") ;;
  --cross) level=cross ;;
  --all) level=all ;;
  *) echo "usage: bash scripts/setup.sh [--cross|--all]" >&2; exit 2 ;;
esac

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

updated=no
# Installs the Debian packages of "$@" that are missing (without recommends).
install() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${missing[*]}"
  if [ "$updated" = no ]; then
    as_root apt-get update -qq
    updated=yes
  fi
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# Adds rustup's target "$1" unless its standard library is there.
rust_target() {
  [ -d "$(rustc --print sysroot)/lib/rustlib/$1/lib" ] && return 0
  echo "setup: adding the Rust target $1"
  rustup target add "$1" >/dev/null 2>&1
}

# The main job: gcc and libc6-dev are on a fresh machine already (checked, not assumed). cmake
# builds SUNDIALS' CVODE for the master's Model Exchange method (sundials-sys's own source).
install gcc libc6-dev libclang-dev pkg-config libfontconfig1-dev fonts-dejavu-core cmake
[ "$level" = main ] && exit 0

# win64: cross-built with MinGW, tested under wine64; aarch64-linux (FMI 3.0 files only):
# Debian's cross gcc and sysroot, tested under qemu-user.
install wine64 gcc-mingw-w64-x86-64 gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user
rust_target x86_64-pc-windows-gnu
rust_target aarch64-unknown-linux-gnu
# macOS (darwin64, x86_64-darwin, aarch64-darwin): rustup's targets, cargo-zigbuild (crates.io)
# and zig as the linker from PyPI's ziglang in a venv (.tools/zig-venv; src/package.rs finds it
# there). Built and checked by tests/darwin_binaries.rs, not run (no macOS loader).
rust_target x86_64-apple-darwin
rust_target aarch64-apple-darwin
if ! command -v cargo-zigbuild >/dev/null; then
  echo "setup: installing cargo-zigbuild (cargo install)"
  cargo install --locked --quiet cargo-zigbuild@0.25.0
fi
if ! .tools/zig-venv/bin/python -m ziglang version >/dev/null 2>&1; then
  install python3-venv
  echo "setup: installing zig (PyPI ziglang) into .tools/zig-venv"
  python3 -m venv .tools/zig-venv
  .tools/zig-venv/bin/pip install --quiet ziglang==0.17.1
fi
[ "$level" = cross ] && exit 0

# The tests: valgrind (leak checks), the de_DE.UTF-8 locale (decimal-comma test), the Python
# venv (FMPy, fmutool, libcosim, ecos), Chromium (scripts/render-docs.sh).
install valgrind locales python3-venv chromium
if ! locale -a 2>/dev/null | grep -qi '^de_DE\.utf-\?8$'; then
  echo "setup: generating the de_DE.UTF-8 locale"
  as_root sed -i 's/^# *de_DE.UTF-8 UTF-8/de_DE.UTF-8 UTF-8/' /etc/locale.gen
  as_root locale-gen >/dev/null
fi
# The formatter and the linter .ci/run calls.
if ! cargo fmt --version >/dev/null 2>&1 || ! cargo clippy --version >/dev/null 2>&1; then
  echo "setup: adding the rustfmt and clippy components"
  rustup component add rustfmt clippy >/dev/null 2>&1
fi
