#!/usr/bin/env bash
# How cbrtf grows with its KB (issue 15): KBs of about 10^4, 10^5 and 10^6 rays, built from
# more phantoms (seed 1) at denser rays, each with MobileNet and ray-band features and its
# image index. Per KB: build time (kb build + kb features + kb index) and rays per second,
# size on disk, the peak resident memory of one `cbrtf retrieve` process (fused, through
# the index), whole fused queries through the index including the CNN forward pass
# (median, p95; bench/scale_probe.cpp), the image stage's recall@40 against the exact scan,
# and end-to-end SOI recall through the index minus that of the exact scan (`cbrtf evaluate`
# with and without --exact-images). The queries are the same at every size: the rays of 5
# unseen phantoms (seed 2) at the paper's density, and lines through one of them.
# Writes bench/results/scale.json, bench/results/scale/README.md and query_time.png.
# KBs are cached in $WORK (default bench/.scale-cache, not committed): a 10^6-ray KB takes
# hours to build on 2 cores. SIZES picks rows: "label:phantoms:rays-per-axis ..."
# Usage: bash bench/scale.sh   (SIZES="1e4:20:167 1e5:40:833" for the two smaller KBs)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=./build/cbrtf
probe=./build/bench/scale_probe
[ -x "$bin" ] && [ -x "$probe" ] || { bash scripts/setup.sh -DCBRTF_BENCH=ON >/dev/null; cmake --build build -j "$(nproc)" --target scale_probe; }
/usr/bin/python3 -c "import matplotlib" 2>/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-matplotlib
work=${WORK:-bench/.scale-cache}
mkdir -p "$work"
out=bench/results/scale
mkdir -p "$out"
sizes=${SIZES:-"1e4:20:167 1e5:40:833 1e6:200:1667"}
model=mobilenet_v1_1.0_224_embedding.onnx
elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

if [ ! -f "$work/queries.sqlite" ]; then
  [ -d "$work/unseen" ] || "$bin" phantom --count 5 --seed 2 --quiet --out "$work/unseen"
  "$bin" kb build --quiet --out "$work/queries.sqlite.tmp" "$work/unseen" >/dev/null
  "$bin" kb features --quiet --kb "$work/queries.sqlite.tmp" --model "$model" >/dev/null
  mv "$work/queries.sqlite.tmp" "$work/queries.sqlite"
fi
volume=$work/unseen/phantom_000_ct.nii.gz
rows=()
for size in $sizes; do
  IFS=: read -r label phantoms n <<<"$size"
  kb=$work/kb_$label.sqlite
  if [ ! -f "$kb" ]; then
    [ -d "$work/pop_$phantoms" ] || "$bin" phantom --count "$phantoms" --seed 1 --quiet --out "$work/pop_$phantoms"
    echo "scale: building the $label KB ($phantoms phantoms, $n rays per axis)" >&2
    start=$(date +%s.%N)
    "$bin" kb build --rays-per-axis "$n" --out "$kb.tmp" "$work/pop_$phantoms" >/dev/null
    "$bin" kb features --kb "$kb.tmp" --model "$model" >/dev/null
    built=$(elapsed "$start")
    start=$(date +%s.%N)
    "$bin" kb index --kb "$kb.tmp" >/dev/null
    echo "$built $(elapsed "$start")" >"$kb.seconds"
    rm -rf "$work/eval_${label}_index" "$work/eval_${label}_exact"
    mv "$kb.tmp" "$kb"
  fi
  echo "scale: measuring the $label KB" >&2
  "$bin" kb info --kb "$kb" --json >"$work/info_$label.json"
  extractor=$(/usr/bin/python3 -c 'import json,sys; print([k for k in json.load(open(sys.argv[1]))["features"] if k.startswith("mobilenet")][0])' "$work/info_$label.json")
  "$probe" "$kb" "$work/queries.sqlite" "$volume" 4 >"$work/probe_$label.txt"
  # One query process, on the probe's first line (across the middle of the phantom).
  from=$(awk '$1 == "line_from" { print $2 }' "$work/probe_$label.txt")
  to=$(awk '$1 == "line_to" { print $2 }' "$work/probe_$label.txt")
  /usr/bin/time -v "$bin" retrieve --kb "$kb" --volume "$volume" --method fused --from "$from" --to "$to" \
    >/dev/null 2>"$work/rss_$label.txt"
  # SOI recall through the index and by the exact scan, cached with the KB (a rebuilt KB drops
  # them) and kept only for the same cbrtf binary: at 10^6 rays the exact scan of 960 queries
  # takes a quarter of an hour.
  binary=$(sha256sum "$bin" | cut -d' ' -f1)
  for mode in index exact; do
    flag=; [ "$mode" = exact ] && flag=--exact-images
    eval=$work/eval_${label}_$mode
    [ -f "$eval/evaluation.json" ] && [ "$(cat "$eval/binary.sha256" 2>/dev/null)" = "$binary" ] && continue
    "$bin" evaluate --kb "$kb" --queries "$work/queries.sqlite" --methods fused --extractors "$extractor" $flag \
      --force --out "$eval" >/dev/null
    echo "$binary" >"$eval/binary.sha256"
  done
  rows+=("$label $phantoms $n $kb")
done

# Rows of sizes not measured in this run stay as an earlier run wrote them, each with the
# date and commit it was measured at.
commit=$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src bench ':!bench/results' || echo "+changes")
/usr/bin/python3 - "$work" "$out" "$commit" "${rows[@]}" <<'PY'
import datetime, json, os, re, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
work, out, commit, rows = sys.argv[1], sys.argv[2], sys.argv[3], [r.split() for r in sys.argv[4:]]
def kv(path):
    return dict(l.split(None, 1) for l in open(path).read().splitlines() if l.strip())
def fused(label, mode):
    return json.load(open(f"{work}/eval_{label}_{mode}/evaluation.json"))["runs"][0]["methods"][0]
table = []
for label, phantoms, n, kb in rows:
    probe = kv(f"{work}/probe_{label}.txt")
    build_s, index_s = (float(x) for x in open(kb + ".seconds").read().split())
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(f"{work}/rss_{label}.txt").read())
    idx, exact = fused(label, "index"), fused(label, "exact")
    rays = int(probe["rays"])
    table.append({"rays": rays, "build_s": round(build_s + index_s, 1), "kb_bytes": os.path.getsize(kb),
                  "peak_rss_bytes": int(rss.group(1)) * 1024, "query_ms_median": float(probe["query_ms_median"]),
                  "query_ms_p95": float(probe["query_ms_p95"]),
                  "recall_at_40_vs_exact": float(probe["recall_at_40_vs_exact"]),
                  "soi_recall_delta": round(idx["all_recall"] - exact["all_recall"], 4),
                  "label": label, "phantoms": int(phantoms), "rays_per_axis": int(n),
                  "index_build_s": index_s, "rays_per_s": round(rays / (build_s + index_s), 1),
                  "soi_recall": round(idx["all_recall"], 4), "soi_recall_exact": round(exact["all_recall"], 4),
                  "retrieve_ms_median_index": round(idx["median_ms"], 2), "retrieve_ms_median_exact": round(exact["median_ms"], 2),
                  "recall_queries": int(probe["recall_queries"]), "soi_queries": json.load(open(f"{work}/eval_{label}_index/evaluation.json"))["runs"][0]["queries"],
                  "measured": str(datetime.date.today()), "commit": commit})
measured = {r["label"] for r in table}
if os.path.exists("bench/results/scale.json"):
    table += [r for r in json.load(open("bench/results/scale.json")) if r["label"] not in measured]
table.sort(key=lambda r: r["rays"])
json.dump(table, open("bench/results/scale.json", "w"), indent=1)
fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
x = [r["rays"] for r in table]
ax.loglog(x, [r["query_ms_median"] for r in table], "o-", label="fused query, median (CNN included)")
ax.loglog(x, [r["query_ms_p95"] for r in table], "s--", label="fused query, p95")
ax.loglog(x, [r["retrieve_ms_median_exact"] for r in table], "^:", label="retrieval alone, exact image scan (median)")
ax.loglog(x, [r["retrieve_ms_median_index"] for r in table], "v:", label="retrieval alone, image index (median)")
ax.set_xlabel("KB rays"); ax.set_ylabel("ms per query"); ax.grid(True, which="both", alpha=0.3); ax.legend(fontsize=7)
ax.set_title("Query time against KB size (2 cores)")
fig.tight_layout(); fig.savefig(f"{out}/query_time.png")
lines = ["# Query cost against KB size", "",
         f"Written by `bench/scale.sh` on {datetime.date.today()}, {os.cpu_count()} cores, load average at the end "
         f"{open('/proc/loadavg').read().split()[0]}; rows not measured in that run keep the date and commit they were "
         "measured at. KBs of phantoms of seed 1 with MobileNet and ray-band features "
         "and their image index (`cbrtf kb index`, defaults); queries: the rays of 5 unseen phantoms (seed 2) for "
         "recall, 48 lines through one of them for whole-query time. Times on a shared machine.", "",
         "| KB rays | phantoms x rays per axis | build + features + index (s) | rays/s | KB size (MB) | query process peak RSS (MB) "
         "| fused query median (ms) | p95 (ms) | retrieval alone, index / exact (ms) | image recall@40 vs exact | SOI recall index / exact (delta) "
         "| measured |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
for r in table:
    lines.append(f"| {r['rays']} | {r['phantoms']} x {r['rays_per_axis']} | {r['build_s']} | {r['rays_per_s']} | "
                 f"{r['kb_bytes'] / 1e6:.0f} | {r['peak_rss_bytes'] / 1e6:.0f} | {r['query_ms_median']:.1f} | {r['query_ms_p95']:.1f} | "
                 f"{r['retrieve_ms_median_index']:.1f} / {r['retrieve_ms_median_exact']:.1f} | {r['recall_at_40_vs_exact']:.3f} "
                 f"({r['recall_queries']} queries) | {r['soi_recall']:.3f} / {r['soi_recall_exact']:.3f} ({r['soi_recall_delta']:+.3f}, "
                 f"{r['soi_queries']} queries) | {r.get('measured', 'an earlier run')} {r.get('commit', '')} |")
lines += ["", "![query time against KB size](query_time.png)", ""]
open(f"{out}/README.md", "w").write("\n".join(lines))
print(f"wrote bench/results/scale.json and {out}/README.md")
PY
