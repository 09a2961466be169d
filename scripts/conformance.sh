#!/usr/bin/env bash
# Full-size conformance run of the FMI 2.0 (issue 6) and FMI 3.0 (issue 15) FMUs: 1e6 random calls
# per FMU and version, 10k valgrind cycles per FMU and version, plus the state x function matrix,
# bad values, threads and locale suites of both.
#   scripts/conformance.sh [--calls N] [--cycles N] [--seed HEX]
# Needs the FMUs (`cargo fmus`), valgrind and the de_DE.UTF-8 locale:
#   apt-get install -y valgrind locales
#   sed -i 's/# de_DE.UTF-8/de_DE.UTF-8/' /etc/locale.gen && locale-gen
set -euo pipefail
cd "$(dirname "$0")/.."

calls=1000000
cycles=10000
seed=""
while [ $# -gt 0 ]; do
    case "$1" in
        --calls) calls="$2"; shift 2 ;;
        --cycles) cycles="$2"; shift 2 ;;
        --seed) seed="$2"; shift 2 ;;
        *) echo "usage: $0 [--calls N] [--cycles N] [--seed HEX]" >&2; exit 2 ;;
    esac
done

export CONFORMANCE_CALLS="$calls" CONFORMANCE_VALGRIND_CYCLES="$cycles"
[ -n "$seed" ] && export CONFORMANCE_SEED="$seed"

ls out/fmus/*.fmu out/fmus/fmi3/*.fmu >/dev/null 2>&1 || { echo "no FMUs in out/fmus(/fmi3): run \`cargo fmus\` first" >&2; exit 1; }

log=$(mktemp)
status=0
# Each suite runs for both versions (`for_each_version!`: tests fmi2::... and fmi3::...).
for t in c_abi conformance_matrix conformance_random conformance_values conformance_threads conformance_locale \
    conformance_memory conformance_model_exchange; do
    echo "== $t"
    start=$(date +%s)
    if ! cargo test --release -q -p microrobot --test "$t" -- --nocapture --test-threads=2 >"$log" 2>&1; then
        status=1
        echo "   FAILED:"
        grep -E "panicked at|^  |^[A-Z][A-Za-z]+: .*(mismatch|fmi2|fmi3|Fatal)" "$log" | head -40 || true
    fi
    grep -E "cases over|calls made|calls, |valgrind:|bit-identical|checked:|cases:|cells compared|\[time\]|test result" "$log" || true
    echo "   $(( $(date +%s) - start )) s"
done
rm -f "$log"
# Issue 16 (nightly): the short fuzz runs, Miri on the export layer, the AddressSanitizer run.
for s in fuzz-short miri asan; do
    echo "== $s"
    start=$(date +%s)
    bash "scripts/$s.sh" || status=1
    echo "   $(( $(date +%s) - start )) s"
done
exit $status
