#!/usr/bin/env bash
# The win64 binaries on a Windows loader (issue 11; docs/windows.md): checks every .fmu in
# out/fmus holds binaries/win64/<Id>.dll beside the linux64 .so and that each DLL imports only
# Windows system DLLs (and that out/fmus/fmi3/<Id>.fmu holds the same DLL as x86_64-windows);
# cross-builds the C-ABI suites (tests/c_abi.rs, the state x function matrix
# tests/conformance_matrix.rs, the FMI 3.0 ABI tests/fmi3_abi.rs) and the master for Windows and runs them under wine64 on
# the DLLs out of the .fmu files: the master runs scenarios (b) fig6_7 and (c) fig10, whose
# figures must agree with the linux64 run (tests/windows/compare.py states the tolerances).
# Needs `cargo fmus` first and
# what `bash scripts/setup.sh --cross` installs (wine64, gcc-mingw-w64-x86-64, rustup target).
set -euo pipefail
cd "$(dirname "$0")/.."

target=x86_64-pc-windows-gnu
wine=$(command -v wine64 || echo /usr/lib/wine/wine64)
[ -x "$wine" ] || { echo "test-windows: wine64 is not installed (bash scripts/setup.sh --cross)" >&2; exit 1; }
command -v x86_64-w64-mingw32-gcc >/dev/null || { echo "test-windows: x86_64-w64-mingw32-gcc is not installed (bash scripts/setup.sh --cross)" >&2; exit 1; }
[ -d "$(rustc --print sysroot)/lib/rustlib/$target/lib" ] || { echo "test-windows: Rust target $target is not installed (rustup target add $target)" >&2; exit 1; }
ls out/fmus/*.fmu >/dev/null 2>&1 || { echo "test-windows: no FMUs in out/fmus: run \`cargo fmus\` first" >&2; exit 1; }

# fmi-sys's bindgen for the Windows target needs MinGW gcc's own include folder (mm_malloc.h);
# the same value as `cargo fmus` sets (src/package.rs), so nothing rebuilds between the two.
export BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu="${BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu:--I$(x86_64-w64-mingw32-gcc -print-file-name=include)}"

echo "-- win64 binaries in the .fmu files"
dlls=target/windows/dlls
rm -rf "$dlls" && mkdir -p "$dlls"
python3 - "$dlls" out/fmus/*.fmu <<'PY'
import sys, zipfile, pathlib
out = pathlib.Path(sys.argv[1])
for fmu in sys.argv[2:]:
    fmu = pathlib.Path(fmu)
    names = zipfile.ZipFile(fmu).namelist()
    for want in (f"binaries/linux64/{fmu.stem}.so", f"binaries/win64/{fmu.stem}.dll"):
        if want not in names:
            sys.exit(f"{fmu}: no {want}")
    (out / f"{fmu.stem}.dll").write_bytes(zipfile.ZipFile(fmu).read(f"binaries/win64/{fmu.stem}.dll"))
PY
# Only DLLs every Windows 10/11 has (no MinGW runtime such as libgcc_s_seh-1.dll or libwinpthread-1.dll).
system='^(kernel32|ntdll|msvcrt|bcryptprimitives|api-ms-win-core-synch-l1-2-0|advapi32|userenv|ws2_32|gdi32|user32|bcrypt)\.dll$'
for dll in "$dlls"/*.dll; do
    imports=$(x86_64-w64-mingw32-objdump -p "$dll" | sed -n 's/^\tDLL Name: //p' | tr 'A-Z' 'a-z' | sort -u)
    exports=$(x86_64-w64-mingw32-objdump -p "$dll" | grep -c '^\s*\[ *[0-9]*\] fmi2' || true)
    bad=$(echo "$imports" | grep -Ev "$system" || true)
    [ -z "$bad" ] || { echo "test-windows: $dll imports non-system DLLs: $bad" >&2; exit 1; }
    [ "$exports" -eq 44 ] || { echo "test-windows: $dll exports $exports fmi2 functions, not 44 (34 common and Co-Simulation, 10 Model Exchange)" >&2; exit 1; }
    printf '   %-24s %8d bytes, 44 fmi2 exports, imports %s\n' "$(basename "$dll")" "$(stat -c %s "$dll")" "$(echo $imports)"
done

echo "-- the FMI 3.0 files hold the same DLLs (binaries/x86_64-windows), with the 75 fmi3 exports"
python3 - out/fmus/*.fmu <<'PY'
import sys, zipfile, pathlib
for fmu in map(pathlib.Path, sys.argv[1:]):
    fmi3 = fmu.parent / "fmi3" / fmu.name
    dll = zipfile.ZipFile(fmu).read(f"binaries/win64/{fmu.stem}.dll")
    try:
        dll3 = zipfile.ZipFile(fmi3).read(f"binaries/x86_64-windows/{fmu.stem}.dll")
    except (OSError, KeyError) as e:
        sys.exit(f"{fmi3}: no binaries/x86_64-windows/{fmu.stem}.dll ({e})")
    if dll3 != dll:
        sys.exit(f"{fmi3}: its x86_64-windows DLL is not {fmu}'s win64 DLL")
PY
for dll in "$dlls"/*.dll; do
    exports=$(x86_64-w64-mingw32-objdump -p "$dll" | grep -c '^\s*\[ *[0-9]*\] fmi3' || true)
    [ "$exports" -eq 75 ] || { echo "test-windows: $dll exports $exports fmi3 functions, not 75" >&2; exit 1; }
done
echo "   $(ls "$dlls" | wc -l) DLLs, each 75 fmi3 exports"

echo "-- cross-building the master for $target"
start=$(date +%s)
cargo build --release --quiet --target "$target" -p microrobot --no-default-features --bin microrobot
bin="${CARGO_TARGET_DIR:-target}/$target/release"
# Debian's wine 8 has no bcryptprimitives.dll (Rust's std imports ProcessPrng from it): a
# test-only stand-in beside the executable (tests/windows/bcryptprimitives.c).
x86_64-w64-mingw32-gcc -O2 -Wall -shared -o "$bin/bcryptprimitives.dll" tests/windows/bcryptprimitives.c -ladvapi32
echo "   $(( $(date +%s) - start )) s"

# A private, headless wine prefix under target/ (wineboot runs once, on first use).
export WINEPREFIX="$PWD/target/wine" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
unset DISPLAY WAYLAND_DISPLAY
if [ ! -f "$WINEPREFIX/system.reg" ]; then
    echo "-- wineboot (first use of $WINEPREFIX)"
    "$wine" wineboot -i >/dev/null 2>&1
fi

echo "-- C-ABI suites cross-built for Windows, run under wine on the win64 DLLs"
start=$(date +%s)
cargo test --release --quiet --target "$target" -p microrobot --no-default-features --test c_abi --test conformance_matrix --test fmi3_abi --no-run
cp "$bin/bcryptprimitives.dll" "$bin/deps/"
log=target/windows/suites.log
if ! CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER="$wine" \
    cargo test --release --quiet --target "$target" -p microrobot --no-default-features --test c_abi --test conformance_matrix --test fmi3_abi -- --test-threads=2 --nocapture >"$log" 2>&1; then
    grep -E "panicked|FAILED|^  " "$log" | head -40 >&2
    echo "test-windows: the C-ABI suites failed under wine (log: $log)" >&2
    exit 1
fi
grep -E "matrix: .* cases|^test result" "$log" | sed 's/^/   /'
echo "   $(( $(date +%s) - start )) s"

status=0
for s in "open fig6_7_async_open_loop" "closed fig10_closed_loop"; do
    set -- $s
    kind=$1 scenario=$2
    echo "-- $scenario: linux64 and win64 (wine) masters"
    cargo microrobot run "scenarios/$scenario" --fmus out/fmus --out "out/windows/linux64/$scenario" >/dev/null 2>&1 \
        || { echo "test-windows: linux64 run of $scenario failed" >&2; exit 1; }
    start=$(date +%s%N)
    "$wine" "$bin/microrobot.exe" run "scenarios/$scenario" --fmus out/fmus --out "out/windows/win64/$scenario" \
        >"out/windows/wine-$scenario.log" 2>&1 \
        || { cat "out/windows/wine-$scenario.log" >&2; echo "test-windows: wine run of $scenario failed" >&2; exit 1; }
    echo "   wine run $(( ($(date +%s%N) - start) / 1000000 )) ms: $(grep -m1 ' steps of ' "out/windows/wine-$scenario.log")"
    python3 tests/windows/compare.py "$kind" "out/windows/linux64/$scenario/results.csv" "out/windows/win64/$scenario/results.csv" || status=1
done
exit $status
