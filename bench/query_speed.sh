#!/usr/bin/env bash
# Query speed on a 3840-ray KB (issue 3): 20 phantoms of seed 1 with MobileNet features as
# the KB, an unseen phantom (seed 99) as the query volume, then build/bench/query_bench.
# Writes bench/results/query_speed.txt. Usage: bash bench/query_speed.sh
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bench/query_bench ] || { bash scripts/setup.sh -DCBRTF_BENCH=ON; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
./build/cbrtf phantom --count 20 --seed 1 --quiet --out "$work/pop"
./build/cbrtf kb build --quiet --out "$work/kb.sqlite" "$work/pop" >/dev/null
./build/cbrtf kb features --quiet --kb "$work/kb.sqlite" --model mobilenet_v1_1.0_224_embedding.onnx
./build/cbrtf phantom --count 1 --seed 99 --quiet --out "$work/query"
mkdir -p bench/results
CBRTF_BENCH_KB="$work/kb.sqlite" CBRTF_BENCH_VOLUME="$work/query/phantom_000_ct.nii.gz" \
  ./build/bench/query_bench 2>&1 | tee bench/results/query_speed.txt
