#!/usr/bin/env bash
# Query speed on a 3840-ray KB (issue 3): 20 phantoms of seed 1 with MobileNet features as
# the KB, an unseen phantom (seed 99) as the query volume, then build/bench/query_bench.
# Writes bench/results/query_speed.txt. Usage: bash bench/query_speed.sh [query_bench flags]
#   KEEP=dir      keep the KB and query volume in dir and reuse them when already there
#                 (building them takes minutes)
#   BASELINE=exe  another query_bench build (say, before a change) run alternately with this
#                 one on the same KB, ROUNDS times each (default 2), into
#                 bench/results/query_speed_baseline.txt and query_speed_rounds.txt
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bench/query_bench ] || { bash scripts/setup.sh -DCBRTF_BENCH=ON; }
if [ -n "${KEEP:-}" ]; then
  work=$KEEP
  mkdir -p "$work"
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
fi
if [ ! -f "$work/ready" ]; then
  rm -rf "$work/pop" "$work/query" "$work/kb.sqlite"
  ./build/cbrtf phantom --count 20 --seed 1 --quiet --out "$work/pop"
  ./build/cbrtf kb build --quiet --out "$work/kb.sqlite" "$work/pop" >/dev/null
  ./build/cbrtf kb features --quiet --kb "$work/kb.sqlite" --model mobilenet_v1_1.0_224_embedding.onnx
  ./build/cbrtf phantom --count 1 --seed 99 --quiet --out "$work/query"
  touch "$work/ready"
fi
export CBRTF_BENCH_KB="$work/kb.sqlite" CBRTF_BENCH_VOLUME="$work/query/phantom_000_ct.nii.gz"
mkdir -p bench/results
if [ -z "${BASELINE:-}" ]; then
  ./build/bench/query_bench "$@" 2>&1 | tee bench/results/query_speed.txt
  exit 0
fi
: >bench/results/query_speed_rounds.txt
for round in $(seq "${ROUNDS:-2}"); do
  for side in baseline build; do
    exe=./build/bench/query_bench
    [ "$side" = baseline ] && exe=$BASELINE
    echo "== round $round, $side: $exe" | tee -a bench/results/query_speed_rounds.txt
    "$exe" "$@" 2>&1 | tee -a bench/results/query_speed_rounds.txt |
      tee "bench/results/query_speed$([ "$side" = baseline ] && echo _baseline).txt"
  done
done
