#!/usr/bin/env bash
# libFuzzer on cbrtf's readers (issue 12): the NIfTI check, label-map JSON, the TF readers
# (cbrtf, Slicer .vp/.vp.json/presets.xml, ParaView) and the web API's JSON bodies. Builds the harnesses
# with Debian's clang (ASan + UBSan) in build-fuzz/, runs each for SECONDS (default 600)
# from small seeds, keeps the corpora in build-fuzz/corpus/ and writes
# bench/results/fuzz.md with the runs and time of each. Crashes are left as
# build-fuzz/crashes/<harness>/crash-*; each becomes a regression test.
# Usage: bash bench/fuzz.sh [SECONDS] [harness ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
harnesses=("${@:-nifti_check label_map tf_import api}")
read -r -a harnesses <<<"${harnesses[*]}"
bash scripts/setup.sh >/dev/null
bash scripts/install_packages.sh clang libclang-rt-14-dev
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCBRTF_FUZZ=ON -DCBRTF_TESTS=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target "${harnesses[@]/%/_fuzz}"

seeds=build-fuzz/seeds
mkdir -p "$seeds"/{nifti_check,label_map,tf_import,api}
# Seeds: one valid input of each kind, made by cbrtf itself where it writes the format.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
./build/cbrtf phantom --count 1 --seed 4 --quiet --out "$tmp/pop"
./build/cbrtf convert --in "$tmp/pop/phantom_000_labels.nii.gz" --labels --out "$tmp/l.nii" >/dev/null
head -c 4096 "$tmp/l.nii" >"$seeds/nifti_check/labels_head.nii"
cp "$tmp/pop/labels.json" "$seeds/label_map/labels.json"
printf '%s' '{"format":"cbrtf-transfer-function","version":1,"components":[{"name":"bone","colour":[1,1,0.8],"points":[{"hu":200,"opacity":0,"colour":[0,0,0]},{"hu":700,"opacity":0.3,"colour":[1,1,0.8]},{"hu":1200,"opacity":0,"colour":[0,0,0]}],"apex":1}]}' >"$seeds/tf_import/tf.json"
./build/cbrtf tf export --tf "$seeds/tf_import/tf.json" --out "$seeds/tf_import/tf.vp" --force
./build/cbrtf tf export --tf "$seeds/tf_import/tf.json" --out "$seeds/tf_import/tf.vp.json" --force
./build/cbrtf tf export --tf "$seeds/tf_import/tf.json" --out "$seeds/tf_import/tf-pv.json" --format paraview --force
# Two entries of Slicer's own presets file, cut down so that the fuzzer's mutations reach
# the XML structure rather than only long number lists.
if [ -f ../shared/data/slicer/presets.xml ]; then
  awk '/<VolumeProperty/ { n++ } n <= 2 || /<\/MRML>/' ../shared/data/slicer/presets.xml >"$seeds/tf_import/presets.xml"
fi
printf '%s' $'\x00{"volume":"phantom_000_ct.nii.gz","from":[-100,0,0],"to":[100,0,0]}' >"$seeds/api/query"
printf '%s' $'\x04{"format":"slicer-vp","tf":'"$(cat "$seeds/tf_import/tf.json")"'}' >"$seeds/api/export"

out=bench/results/fuzz.md
[ "${#harnesses[@]}" -eq 4 ] || out=build-fuzz/fuzz-partial.md  # the committed table is of a full run
{
  echo "# Fuzzing (bash bench/fuzz.sh $seconds)"
  echo
  echo "libFuzzer with AddressSanitizer and UndefinedBehaviorSanitizer (clang 14), $seconds s per harness"
  echo "on $(nproc) cores, one job each; leak detection off (ITK and GDCM keep singletons to exit)."
  echo
  echo "| harness | what it reads | runs | time | crashes |"
  echo "|---|---|---|---|---|"
} >"$out"
describe() {
  case $1 in
    nifti_check) echo "NIfTI-1/-2 header and data pass" ;;
    label_map) echo "label-map JSON and its cases" ;;
    tf_import) echo "cbrtf TF JSON (and its re-export), Slicer .vp / .vp.json / presets.xml, ParaView JSON" ;;
    api) echo "/api/query, pick, render, optimise, export and volume ids" ;;
  esac
}
for h in "${harnesses[@]}"; do
  corpus=build-fuzz/corpus/$h crashes=build-fuzz/crashes/$h
  mkdir -p "$corpus" "$crashes"
  echo "fuzz: $h for $seconds s" >&2
  log=build-fuzz/$h.log
  set +e
  ASAN_OPTIONS=detect_leaks=0 "./build-fuzz/fuzz/${h}_fuzz" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=4096 \
    -artifact_prefix="$crashes/" -print_final_stats=1 "$corpus" "$seeds/$h" >"$log" 2>&1
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || true)
  time=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' | tail -1 || true)
  found=$(find "$crashes" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' | wc -l)
  [ -n "$time" ] && time="$time s" || time="stopped at its first crash"
  echo "| $h | $(describe "$h") | ${runs:-?} | $time | $found |" >>"$out"
done
cat "$out"
