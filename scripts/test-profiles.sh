#!/usr/bin/env bash
# FMUs work under any cargo profile (issue 11): builds the linux64 FMU libraries with the plain
# `release` and `dev` profiles (not only the `fmu` profile of `cargo fmus`), packages them under
# target/fmus-<profile>, runs the closed loop (c) fig10 on them with the master and requires
# results.csv bit-identical to the run on out/fmus (same code, no fast-math, same libm: the
# profile changes inlining and checks, never the arithmetic). A dev build also runs Rust's
# debug assertions and overflow checks inside the FMUs. Needs `cargo fmus` first.
set -euo pipefail
cd "$(dirname "$0")/.."

ls out/fmus/*.fmu >/dev/null 2>&1 || { echo "test-profiles: no FMUs in out/fmus: run \`cargo fmus\` first" >&2; exit 1; }
scenario=fig10_closed_loop
cargo microrobot run "scenarios/$scenario" --fmus out/fmus --out out/profiles/fmu >/dev/null 2>&1 \
    || { echo "test-profiles: run on out/fmus failed" >&2; exit 1; }
for profile in release dev; do
    start=$(date +%s)
    log="out/profiles/$profile.log"
    mkdir -p out/profiles
    cargo microrobot fmus --platform linux64 --profile "$profile" --out "target/fmus-$profile" >"$log" 2>&1 \
        || { cat "$log" >&2; echo "test-profiles: building the FMUs with the $profile profile failed" >&2; exit 1; }
    built=$(( $(date +%s) - start ))
    cargo microrobot run "scenarios/$scenario" --fmus "target/fmus-$profile" --out "out/profiles/$profile" >>"$log" 2>&1 \
        || { cat "$log" >&2; echo "test-profiles: $scenario with $profile-profile FMUs failed" >&2; exit 1; }
    if ! cmp -s out/profiles/fmu/results.csv "out/profiles/$profile/results.csv"; then
        echo "test-profiles: $scenario with $profile-profile FMUs differs from the fmu profile:" >&2
        diff <(head -c 2000 out/profiles/fmu/results.csv) <(head -c 2000 "out/profiles/$profile/results.csv") | head -5 >&2
        exit 1
    fi
    echo "   $profile: built in $built s; $scenario bit-identical to the fmu profile ($(grep -m1 -o '[0-9.]* s wall' "$log"))"
done
