#!/usr/bin/env bash
# AddressSanitizer run of the C-ABI and conformance tests (issue 16, item 4): the FMU libraries
# and the test binaries built with nightly `-Zsanitizer=address` (own target folder,
# target/asan), the FMUs repackaged as out/asan-fmus/<Id>.fmu (out/fmus/<Id>.fmu with the
# instrumented library), and the suites pointed at them through MICROROBOT_FMU_DIR.
# Any heap/stack overflow, use after free or leak report fails the run. Needs `cargo fmus` first.
#   bash scripts/asan.sh [test ...]     (default: c_abi and the conformance suites but memory,
#                                        which runs valgrind and cannot run under ASan)
set -euo pipefail
cd "$(dirname "$0")/.."
host=x86_64-unknown-linux-gnu
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(c_abi conformance_matrix conformance_random conformance_values conformance_threads conformance_locale
    conformance_model_exchange)
ls out/fmus/*.fmu >/dev/null 2>&1 || { echo "no FMUs in out/fmus: run \`cargo fmus\` first" >&2; exit 1; }
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal >/dev/null

export CARGO_TARGET_DIR="$PWD/target/asan" RUSTFLAGS="-Zsanitizer=address" RUSTDOCFLAGS="-Zsanitizer=address"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:detect_stack_use_after_return=1"
packages=()
for m in fmu/*/Cargo.toml; do
    grep -q '^\[package.metadata.fmu\]' "$m" && packages+=(-p "$(sed -n 's/^name = "\(.*\)"/\1/p' "$m" | head -1)")
done
echo "== building the FMU libraries with AddressSanitizer"
nice -n 10 cargo +nightly build --release --quiet --target "$host" "${packages[@]}"
rm -rf out/asan-fmus && mkdir -p out/asan-fmus/fmi3
python3 - "$CARGO_TARGET_DIR/$host/release" <<'PY'
import sys, zipfile, glob, os
lib_dir = sys.argv[1]
# FMI 2.0 files (binaries/linux64) and FMI 3.0 files (fmi3/, binaries/x86_64-linux).
for src in sorted(glob.glob("out/fmus/*.fmu") + glob.glob("out/fmus/fmi3/*.fmu")):
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(src.replace("out/fmus/", "out/asan-fmus/"), "w", zipfile.ZIP_DEFLATED) as out:
        for info in z.infolist():
            data = z.read(info)
            if info.filename.startswith(("binaries/linux64/", "binaries/x86_64-linux/")) and info.filename.endswith(".so"):
                ident = os.path.basename(info.filename)[:-3]
                libs = [p for p in glob.glob(lib_dir + "/lib*.so") if os.path.basename(p)[3:-3].replace("_", "") == ident.lower()]
                data = open(libs[0], "rb").read() if libs else sys.exit(f"no ASan library for {ident} in {lib_dir}")
            out.writestr(info, data)
PY
status=0
for t in "${tests[@]}"; do
    echo "== $t (AddressSanitizer)"
    log=$(mktemp)
    # The test binary exports the ASan runtime's symbols (--export-dynamic) so that the
    # instrumented FMU libraries it dlopens resolve them; `cargo rustc` passes the link flag
    # to that binary only.
    bin=$(nice -n 10 cargo +nightly rustc --release -q --target "$host" -p microrobot --test "$t" \
        --message-format=json -- -Clink-arg=-Wl,--export-dynamic |
        python3 -c 'import sys, json
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable"): print(m["executable"])' | tail -1)
    if MICROROBOT_FMU_DIR="$PWD/out/asan-fmus" CONFORMANCE_CALLS="${CONFORMANCE_CALLS:-100000}" \
        nice -n 10 "$bin" --test-threads=2 >"$log" 2>&1; then
        grep -E "test result" "$log" || true
    else
        status=1
        grep -E "ERROR: AddressSanitizer|SUMMARY|panicked at|^    #[0-9]+ .* in " "$log" | head -40 || tail -20 "$log"
    fi
    rm -f "$log"
done
[ $status -eq 0 ] && echo "asan: clean"
exit $status
