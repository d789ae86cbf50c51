#!/usr/bin/env bash
# The paper's evaluation on the phantom population (issue 3): 20 phantoms (seed 1), their
# KB with builtin and MobileNet features (and the ray-band features), and `cbrtf evaluate`
# over 10 folds with every method and the two-stage N sweep (Table A2). Writes
# bench/results/evaluation/ (evaluation.md, evaluation.json, recall.png), the DTW band
# variant to bench/results/evaluation_band10/, and the same evaluation on a second,
# held-out population (seed 2; the fused method's weights were chosen on seed 1) to
# bench/results/evaluation_seed2/. Usage: bash bench/evaluation.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${CBRTF_BIN:-./build/cbrtf}
[ -x "$bin" ] || bash scripts/setup.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" phantom --count 20 --seed 1 --quiet --out "$work/pop"
"$bin" kb build --quiet --out "$work/kb.sqlite" "$work/pop" >/dev/null
"$bin" kb features --kb "$work/kb.sqlite" --builtin
"$bin" kb features --kb "$work/kb.sqlite" --model mobilenet_v1_1.0_224_embedding.onnx
mkdir -p bench/results
"$bin" evaluate --kb "$work/kb.sqlite" --folds 10 --methods ed,dtw,cnn,two-stage,fused --extractors all \
  --top-n 5,10,20,40,80,160 --votes 5 --force --out bench/results/evaluation
# The Sakoe-Chiba band is an approximation of the paper's DTW: evaluated on its own.
"$bin" evaluate --kb "$work/kb.sqlite" --folds 10 --methods dtw,two-stage --band 10 \
  --extractors mobilenet_v1_1.0_224_embedding-10c184df --force --out bench/results/evaluation_band10
# Held out: the fused method's weights were picked on seed 1; seed 2 checks they carry over.
"$bin" phantom --count 20 --seed 2 --quiet --out "$work/pop2"
"$bin" kb build --quiet --out "$work/kb2.sqlite" "$work/pop2" >/dev/null
"$bin" kb features --quiet --kb "$work/kb2.sqlite" --model mobilenet_v1_1.0_224_embedding.onnx
"$bin" evaluate --kb "$work/kb2.sqlite" --folds 10 --methods ed,dtw,cnn,two-stage,fused --force \
  --out bench/results/evaluation_seed2
