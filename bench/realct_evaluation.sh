#!/usr/bin/env bash
# Retrieval on the real CTs of ../shared/data/realct (issue 3's second report): every ray of
# the real CTs as a query against the phantom KB (20 phantoms, seed 1), and leave-one-out
# across the real CTs themselves. Builtin and MobileNet features in both KBs. Writes
# bench/results/realct_vs_phantoms/ and bench/results/realct_loo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${CBRTF_BIN:-./build/cbrtf}
[ -x "$bin" ] || bash scripts/setup.sh
shared=../shared/data/realct
[ -d "$shared" ] || { echo "realct_evaluation: $shared is missing" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" phantom --count 20 --seed 1 --quiet --out "$work/pop"
"$bin" kb build --quiet --out "$work/phantoms.sqlite" "$work/pop" >/dev/null
"$bin" kb build --quiet --out "$work/realct.sqlite" "$shared" >/dev/null
for kb in "$work/phantoms.sqlite" "$work/realct.sqlite"; do
  "$bin" kb features --quiet --kb "$kb" --builtin
  "$bin" kb features --quiet --kb "$kb" --model mobilenet_v1_1.0_224_embedding.onnx
done
mkdir -p bench/results
"$bin" evaluate --kb "$work/phantoms.sqlite" --queries "$work/realct.sqlite" --methods ed,dtw,cnn,two-stage,fused \
  --extractors all --force --out bench/results/realct_vs_phantoms
"$bin" evaluate --kb "$work/realct.sqlite" --folds 2 --methods ed,dtw,cnn,two-stage,fused \
  --extractors all --force --out bench/results/realct_loo
