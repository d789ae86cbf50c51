#!/usr/bin/env bash
# Visibility optimisation speed (issue 4: <= 1 s on a 256^3 volume at a 256^2 view, 2 cores):
# build/bench/optimise_bench, medians of 5. Writes bench/results/optimise_speed.txt.
# Usage: bash bench/optimise_speed.sh
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bench/optimise_bench ] || bash scripts/setup.sh -DCBRTF_BENCH=ON
mkdir -p bench/results
./build/bench/optimise_bench 2>&1 | tee bench/results/optimise_speed.txt
