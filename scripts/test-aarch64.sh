#!/usr/bin/env bash
# aarch64-linux (issue 15; docs/fmi3.md, "aarch64-linux"): checks every FMI 3.0 .fmu in
# out/fmus/fmi3 holds binaries/aarch64-linux/<Id>.so (an AArch64 ELF shared object), cross-builds
# our master for aarch64-unknown-linux-gnu and runs scenario (c) fig10 under qemu-aarch64 on
# those binaries, then compares the result with the x86_64 master on the x86_64-linux binaries
# of the same files: bit-identical is reported as such, otherwise tests/windows/compare.py
# applies the tolerances of the win64 comparison (docs/windows.md). Needs `cargo fmus` first and
# what `bash scripts/setup.sh --cross` installs (gcc-aarch64-linux-gnu, qemu-user, the rustup target).
set -euo pipefail
cd "$(dirname "$0")/.."

target=aarch64-unknown-linux-gnu
sysroot=/usr/aarch64-linux-gnu
command -v qemu-aarch64 >/dev/null || { echo "test-aarch64: qemu-aarch64 is not installed (bash scripts/setup.sh --cross)" >&2; exit 1; }
command -v aarch64-linux-gnu-gcc >/dev/null || { echo "test-aarch64: aarch64-linux-gnu-gcc is not installed (bash scripts/setup.sh --cross)" >&2; exit 1; }
[ -d "$(rustc --print sysroot)/lib/rustlib/$target/lib" ] || { echo "test-aarch64: Rust target $target is not installed (rustup target add $target)" >&2; exit 1; }
ls out/fmus/fmi3/*.fmu >/dev/null 2>&1 || { echo "test-aarch64: no FMUs in out/fmus/fmi3: run \`cargo fmus\` first" >&2; exit 1; }

# The same linker and bindgen sysroot as `cargo fmus` uses (src/package.rs), so nothing
# rebuilds between the two. The master's plot (plotters -> font-kit) needs fontconfig, which
# has no aarch64 development files here: it is loaded at run time instead (and missing under
# qemu, so the plot is drawn without text), and the bundled freetype is compiled as C by gcc.
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER="${CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER:-aarch64-linux-gnu-gcc}"
export BINDGEN_EXTRA_CLANG_ARGS_aarch64_unknown_linux_gnu="${BINDGEN_EXTRA_CLANG_ARGS_aarch64_unknown_linux_gnu:---sysroot=$sysroot}"
export RUST_FONTCONFIG_DLOPEN=1 CXX_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc CXXSTDLIB_aarch64_unknown_linux_gnu=

echo "-- aarch64-linux binaries in the FMI 3.0 .fmu files"
python3 - out/fmus/fmi3/*.fmu <<'PY'
import struct, sys, zipfile, pathlib
for fmu in map(pathlib.Path, sys.argv[1:]):
    names = zipfile.ZipFile(fmu).namelist()
    want = f"binaries/aarch64-linux/{fmu.stem}.so"
    for need in (want, f"binaries/x86_64-linux/{fmu.stem}.so"):
        if need not in names:
            sys.exit(f"{fmu}: no {need}")
    so = zipfile.ZipFile(fmu).read(want)
    cls, kind, machine = so[4], *struct.unpack_from("<HH", so, 16)
    if so[:4] != b"\x7fELF" or (cls, kind, machine) != (2, 3, 183):
        sys.exit(f"{fmu}: {want} is not a 64-bit AArch64 shared object (class {cls}, type {kind}, machine {machine})")
    print(f"   {fmu.name:<26} {want}: {len(so):8d} bytes, ELF64 AArch64 shared object")
PY

echo "-- cross-building the master for $target"
start=$(date +%s)
cargo build --release --quiet --target "$target" -p microrobot --no-default-features --bin microrobot
bin="${CARGO_TARGET_DIR:-target}/$target/release/microrobot"
echo "   $(( $(date +%s) - start )) s"

scenario=fig10_closed_loop
out=out/aarch64
echo "-- $scenario on the FMI 3.0 FMUs: x86_64 master, aarch64 master under qemu"
cargo microrobot run "scenarios/$scenario" --fmus out/fmus/fmi3 --out "$out/x86_64/$scenario" >/dev/null 2>&1 \
    || { echo "test-aarch64: x86_64 run of $scenario failed" >&2; exit 1; }
start=$(date +%s%N)
qemu-aarch64 -L "$sysroot" "$bin" run "scenarios/$scenario" --fmus out/fmus/fmi3 --out "$out/aarch64/$scenario" \
    >"$out/qemu-$scenario.log" 2>&1 \
    || { cat "$out/qemu-$scenario.log" >&2; echo "test-aarch64: qemu run of $scenario failed" >&2; exit 1; }
echo "   qemu run $(( ($(date +%s%N) - start) / 1000000 )) ms: $(grep -m1 ' steps of ' "$out/qemu-$scenario.log")"
if cmp -s "$out/x86_64/$scenario/results.csv" "$out/aarch64/$scenario/results.csv"; then
    echo "   results.csv of aarch64 (qemu) and x86_64 are bit-identical ($(wc -l <"$out/x86_64/$scenario/results.csv") lines)"
else
    python3 tests/windows/compare.py closed "$out/x86_64/$scenario/results.csv" "$out/aarch64/$scenario/results.csv" "aarch64 (qemu)"
fi
