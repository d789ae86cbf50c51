#!/usr/bin/env bash
# What a denser KB buys (issue 15): `kb build --rays-per-axis N` for N = 64 (the paper's),
# 128 and 256 over the same 20 phantoms (seed 1, the demo's population), each with
# MobileNet and ray-band features. The queries are the same for every N, so that only the
# KB's density changes: every ray of 20 unseen phantoms (seed 2) at the paper's density,
# and every ray of the shared real CTs (../shared/data/realct). Methods: CNN alone, the
# paper's two-stage and our fused retrieval. Writes bench/results/rays_per_axis/README.md
# (recall per SOI and All, artery recall by the longest run of artery along the query, KB
# size and build time per N) and the evaluate reports beside it.
# Usage: bash bench/rays_per_axis.sh   (WORK=folder keeps the KBs between runs)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${CBRTF_BIN:-./build/cbrtf}
[ -x "$bin" ] || bash scripts/setup.sh
shared=../shared/data/realct
[ -d "$shared" ] || { echo "rays_per_axis: $shared is missing" >&2; exit 1; }
if [ -n "${WORK:-}" ]; then work=$WORK; mkdir -p "$work"; else work=$(mktemp -d); trap 'rm -rf "$work"' EXIT; fi
out=bench/results/rays_per_axis
rm -rf "$out" && mkdir -p "$out"
model=mobilenet_v1_1.0_224_embedding.onnx
methods=cnn,two-stage,fused

features() { "$bin" kb features --quiet --kb "$1" --model "$model" >/dev/null; }
[ -d "$work/pop" ] || "$bin" phantom --count 20 --seed 1 --quiet --out "$work/pop"
[ -d "$work/unseen" ] || "$bin" phantom --count 20 --seed 2 --quiet --out "$work/unseen"
if [ ! -f "$work/queries_phantom.sqlite" ]; then
  "$bin" kb build --quiet --out "$work/queries_phantom.sqlite" "$work/unseen" >/dev/null
  features "$work/queries_phantom.sqlite"
fi
if [ ! -f "$work/queries_realct.sqlite" ]; then
  "$bin" kb build --quiet --out "$work/queries_realct.sqlite" "$shared" >/dev/null
  features "$work/queries_realct.sqlite"
fi
: >"$work/builds.tsv"
for n in 64 128 256; do
  kb=$work/kb_$n.sqlite
  if [ ! -f "$kb" ]; then
    start=$(date +%s.%N)
    "$bin" kb build --quiet --rays-per-axis "$n" --out "$kb.tmp" "$work/pop" >/dev/null
    features "$kb.tmp"
    echo "$n $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.0f", b - a }')" >"$kb.seconds"
    mv "$kb.tmp" "$kb"
  fi
  "$bin" kb info --kb "$kb" --json >"$work/info_$n.json"
  rays=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["rays"])' "$work/info_$n.json")
  echo "$n $rays $(cut -d' ' -f2 "$kb.seconds") $(stat -c %s "$kb")" >>"$work/builds.tsv"
  extractor=$(/usr/bin/python3 -c 'import json,sys; print([k for k in json.load(open(sys.argv[1]))["features"] if k.startswith("mobilenet")][0])' "$work/info_$n.json")
  for q in phantom realct; do
    echo "rays per axis $n, $q queries" >&2
    "$bin" evaluate --kb "$kb" --queries "$work/queries_$q.sqlite" --methods "$methods" --extractors "$extractor" \
      --force --out "$out/${q}_$n" >/dev/null
  done
done

/usr/bin/python3 - "$out" "$work/builds.tsv" <<'PY'
import json, sys, datetime, os
out, builds = sys.argv[1:]
rows = [l.split() for l in open(builds)]
ns = [r[0] for r in rows]
def load(q, n):
    return json.load(open(f"{out}/{q}_{n}/evaluation.json"))["runs"][0]
lines = ["# What a denser KB buys: rays per axis 64, 128, 256", "",
         f"Written by `bench/rays_per_axis.sh` on {datetime.date.today()}. The KB: 20 phantoms of seed 1 "
         "built with `kb build --rays-per-axis N` (MobileNet v1 embedding and ray-band features). "
         "The queries are the same for every N: every ray of 20 unseen phantoms (seed 2) at the "
         "paper's density, and every ray of the shared real CTs. Recall as in `cbrtf evaluate`.", "",
         "| rays per axis | KB rays | build + features (s, machine shared) | KB size (MB) |", "|---|---|---|---|"]
for n, rays, secs, size in rows:
    lines.append(f"| {n} | {rays} | {secs} | {int(size) / 1e6:.1f} |")
for q, title in (("phantom", "unseen phantoms (seed 2)"), ("realct", "the shared real CTs")):
    first = load(q, ns[0])
    sois = sorted(first["methods"][0]["soi"].keys())
    lines += ["", f"## Recall, queries from {title} ({first['queries']} queries)", "",
              "| method | rays per axis | " + " | ".join(sois) + " | All |",
              "|---|---|" + "---|" * (len(sois) + 1)]
    for mi, m in enumerate(first["methods"]):
        for n in ns:
            r = load(q, n)["methods"][mi]
            cells = [f"{r['soi'][s]['recall']:.3f}" if s in r["soi"] else "-" for s in sois]
            lines.append(f"| {r['label']} | {n} | " + " | ".join(cells) + f" | {r['all_recall']:.3f} |")
    runs = first["methods"][-1]["recall_by_run"].get("artery", [])
    if runs:
        bounds = [b["min_run"] for b in runs]
        names = [f"{a}-{b - 1}" for a, b in zip(bounds, bounds[1:])] + [f">= {bounds[-1]}"]
        lines += ["", f"Artery recall of the fused method by the artery's longest run along the query "
                  "(samples of 1 mm; hits / queries):", "",
                  "| rays per axis | " + " | ".join(names) + " |",
                  "|---|" + "---|" * len(bounds)]
        for n in ns:
            rr = load(q, n)["methods"][-1]["recall_by_run"]["artery"]
            lines.append(f"| {n} | " + " | ".join(f"{b['hits'] / b['queries']:.3f} ({b['hits']}/{b['queries']})"
                                                    if b["queries"] else "-" for b in rr) + " |")
open(f"{out}/README.md", "w").write("\n".join(lines) + "\n")
print(f"wrote {out}/README.md")
PY
