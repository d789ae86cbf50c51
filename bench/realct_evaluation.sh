#!/usr/bin/env bash
# Retrieval on the real CTs of ../shared/data/realct (issue 10): the real CTs as queries
# against the phantom-only KB (20 phantoms, seed 1: the demo's population), both with
# KB-style axis-aligned rays (`evaluate --queries`) and with user-style oblique lines
# (`evaluate-lines`); leave-one-out across the real CTs themselves; the same user-style
# lines on two unseen phantoms (seed 2) for comparison; the population's HU beside the real
# scans' per phase (population.md); and the orientation check: example_ct re-stored LPS and
# PIL must give the same recall. Builtin and MobileNet features. Writes
# bench/results/realct/ (README.md gathers the tables) and the evaluate reports beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${CBRTF_BIN:-./build/cbrtf}
[ -x "$bin" ] || bash scripts/setup.sh
shared=../shared/data/realct
[ -d "$shared" ] || { echo "realct_evaluation: $shared is missing" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/realct
rm -rf "$out" && mkdir -p "$out"
model=mobilenet_v1_1.0_224_embedding.onnx

"$bin" phantom --count 20 --seed 1 --quiet --out "$work/pop" --calibrate-with "$shared"
sed -n '/^## By contrast phase/,/^## Patients/p' "$work/pop/population.md" | sed '$d' > "$out/calibration.md"
"$bin" phantom --count 2 --seed 2 --quiet --out "$work/unseen"
"$bin" kb build --quiet --out "$work/phantoms.sqlite" "$work/pop" >/dev/null
"$bin" kb build --quiet --out "$work/realct.sqlite" "$shared" >/dev/null
# The orientation check: example_ct and its labels re-stored, with a label map naming them.
mkdir -p "$work/stored"
for order in LPS PIL; do
  "$bin" convert --in "$shared/example_ct.nii.gz" --out "$work/stored/ct_$order.nii.gz" --order "$order" >/dev/null
  "$bin" convert --labels --in "$shared/example_ct_soi.nii.gz" --out "$work/stored/soi_$order.nii.gz" --order "$order" >/dev/null
  /usr/bin/python3 - "$shared/labels.json" "$work/stored" "$order" <<'PY'
import json, sys
src, folder, order = sys.argv[1:]
m = json.load(open(src))
case = m["cases"]["example_ct"]
case["files"] = {"ct": f"ct_{order}.nii.gz", "soi": f"soi_{order}.nii.gz"}
m["cases"] = {f"example_ct_{order}": case}
json.dump(m, open(f"{folder}/labels_{order}.json", "w"), indent=1)
PY
  "$bin" kb build --quiet --out "$work/stored_$order.sqlite" "$work/stored/labels_$order.json" >/dev/null
done
for kb in "$work/phantoms.sqlite" "$work/realct.sqlite" "$work/stored_LPS.sqlite" "$work/stored_PIL.sqlite"; do
  "$bin" kb features --quiet --kb "$kb" --builtin >/dev/null
  "$bin" kb features --quiet --kb "$kb" --model "$model" >/dev/null
done
mkdir -p bench/results
"$bin" evaluate --kb "$work/phantoms.sqlite" --queries "$work/realct.sqlite" --methods ed,dtw,cnn,two-stage,fused \
  --extractors all --force --out bench/results/realct_vs_phantoms >/dev/null
"$bin" evaluate --kb "$work/realct.sqlite" --folds 2 --methods ed,dtw,cnn,two-stage,fused \
  --extractors all --force --out bench/results/realct_loo >/dev/null
for order in LPS PIL; do
  "$bin" evaluate --kb "$work/phantoms.sqlite" --queries "$work/stored_$order.sqlite" --methods ed,two-stage,fused \
    --extractors all --force --out "$work/orientation_$order" >/dev/null
done
"$bin" evaluate-lines --quiet --kb "$work/phantoms.sqlite" --lines 100 --out "$work/lines_real" "$shared" >/dev/null
"$bin" evaluate-lines --quiet --kb "$work/phantoms.sqlite" --lines 100 --out "$work/lines_unseen" "$work/unseen" >/dev/null

{
  echo "# Real CT against the phantom KB"
  echo
  echo "Made by \`bash bench/realct_evaluation.sh\` on $(date -u +%Y-%m-%d). KB: 20 phantoms of seed 1 (the demo's population)."
  echo "Queries: the two labelled real CTs of \`../shared/data/realct\` (example_ct: non-contrast, 3 mm; example_ct_dicom:"
  echo "portal venous slab of 20 slices)."
  echo
  echo "## KB-style rays (every axis-aligned KB ray of the real CTs as a query)"
  echo
  sed -n '/^## Recall (Table 1 form), image features: mobilenet/,/^## Time per query/p' bench/results/realct_vs_phantoms/evaluation.md | sed '$d'
  sed -n '/^## Labels along the query and trust, image features: mobilenet/,/^## /p' bench/results/realct_vs_phantoms/evaluation.md | sed '$d'
  echo "## User-style oblique lines (100 per real CT, MobileNet, fused)"
  echo
  sed -n '/^| volume/,$p' "$work/lines_real/lines.md"
  echo
  echo "## The same lines on two unseen phantoms (seed 2)"
  echo
  sed -n '/^| volume/,$p' "$work/lines_unseen/lines.md"
  echo
  echo "## Orientation check: example_ct stored LPS and PIL (All recall against the phantom KB)"
  echo
  echo "| method | stored LPS | stored PIL |"
  echo "|---|---|---|"
  for m in ed two-stage fused; do
    a=$(grep -m1 "^| $m |" "$work/orientation_LPS/evaluation.md" | awk -F'|' '{print $(NF-1)}' | tr -d ' ')
    b=$(grep -m1 "^| $m |" "$work/orientation_PIL/evaluation.md" | awk -F'|' '{print $(NF-1)}' | tr -d ' ')
    echo "| $m | $a | $b |"
  done
  echo
  cat "$out/calibration.md"
} > "$out/README.md"
cat "$out/README.md"
