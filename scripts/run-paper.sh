#!/usr/bin/env bash
# The main job: builds the FMUs and runs the paper's closed-loop scenario (Fig. 10) with our
# co-simulation master, writing out/paper/results.csv, out/paper/plot.png and a summary.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cargo microrobot paper "$@"
