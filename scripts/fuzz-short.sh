#!/usr/bin/env bash
# Short run of every fuzz target in fuzz/ (issue 16): about FUZZ_SECONDS (default 30) s each,
# from the committed seed corpus, which is read but not grown (new inputs go to a temp folder).
# A crash, abort, out-of-memory (> 2 GB RSS, or a single allocation > 1 GB from a length field)
# or an input taking over 1 s fails the script; libFuzzer saves the input in fuzz/artifacts/.
# Installs the nightly toolchain and cargo-fuzz when absent. Runs at nice 10.
#   bash scripts/fuzz-short.sh [target ...]
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${FUZZ_SECONDS:-30}"

rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal >/dev/null
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked --quiet

targets=("$@")
[ ${#targets[@]} -gt 0 ] || mapfile -t targets < <(cargo +nightly fuzz list)
nice -n 10 cargo +nightly fuzz build 2>&1 | grep -vE "^\s*(Compiling|Finished)" || true

status=0
for t in "${targets[@]}"; do
    work=$(mktemp -d)
    log="$work/log"
    if nice -n 10 cargo +nightly fuzz run "$t" "$work" "corpus/$t" -- \
        -max_total_time="$secs" -timeout=1 -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=65536 \
        -print_final_stats=1 >"$log" 2>&1; then
        execs=$(grep -oE "^stat::number_of_executed_units: *[0-9]+" "$log" | grep -oE "[0-9]+$" || echo "?")
        cov=$(grep -E "#[0-9]+.*(DONE|pulse|NEW|REDUCE)" "$log" | tail -1 | grep -oE "cov: [0-9]+ ft: [0-9]+" || echo "cov: ?")
        echo "fuzz $t: ok, $execs executions in ${secs} s, $cov"
    else
        status=1
        echo "fuzz $t: FINDING"
        grep -E "ERROR|panicked|SUMMARY|Test unit written|deadly signal|timeout|out-of-memory" "$log" | head -20
    fi
    rm -rf "$work"
done
exit $status
