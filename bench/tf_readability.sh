#!/usr/bin/env bash
# TF readability, the paper's tents against cbrtf's (issue 13, item 5): the demo's KB (20
# phantoms of seed 1, MobileNet features) queried with user-style lines on two unseen
# phantoms (seed 2) and on the real CTs of ../shared/data/realct; see bench/tf_readability.cpp
# for the measures. Writes bench/results/tf_readability/ (README.md and renderings).
# Usage: bash bench/tf_readability.sh [LINES_PER_VOLUME]   (BUILD: a -DCBRTF_BENCH=ON build)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
lines=${1:-6}
shared=../shared/data/realct
[ -d "$shared" ] || { echo "tf_readability: $shared is missing" >&2; exit 1; }
if [ ! -x "$BUILD/bench/tf_readability" ] || [ ! -x "$BUILD/cbrtf" ]; then
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DCBRTF_BENCH=ON >/dev/null
  cmake --build "$BUILD" -j "$(nproc)" --target cbrtf tf_readability
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ -n "${KEEP_WORK:-}" ] && trap - EXIT && echo "work: $work"
out=bench/results/tf_readability
rm -rf "$out" && mkdir -p "$out"
"$BUILD/cbrtf" phantom --count 20 --seed 1 --quiet --out "$work/pop"
"$BUILD/cbrtf" kb build --quiet --out "$work/kb.sqlite" "$work/pop" >/dev/null
"$BUILD/cbrtf" kb features --quiet --kb "$work/kb.sqlite" --model mobilenet_v1_1.0_224_embedding.onnx >/dev/null
"$BUILD/cbrtf" phantom --count 2 --seed 2 --quiet --out "$work/phantoms_seed2"
mkdir -p "$work/realct" && ln -s "$(cd "$shared" && pwd)"/* "$work/realct/"
"$BUILD/bench/tf_readability" "$work/kb.sqlite" "$out" "$lines" "$work/phantoms_seed2" "$work/realct"
echo "tf_readability: see $out/README.md"
