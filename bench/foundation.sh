#!/usr/bin/env bash
# Foundation benchmark (issue 2): generating 20 phantoms, and extracting rays and
# building a KB (no CNN) from them, each against a 60 s budget on 2 cores.
# Reports the median of RUNS runs, peak memory, and a same-script baseline: the time to
# merely decompress the same NIfTI files (the I/O floor a KB build cannot beat).
# Writes bench/results/foundation.md. Usage: bash bench/foundation.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
bin=./build/cbrtf
[ -x "$bin" ] || bash scripts/setup.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
timed() {  # prints "seconds peak_kib" for the command
  /usr/bin/time -f "%e %M" -o "$work/t" "$@" >/dev/null 2>&1
  cat "$work/t"
}

gen=() ; build=() ; floor=() ; genmem=0 ; buildmem=0
for r in $(seq "$runs"); do
  rm -rf "$work/pop" "$work/kb.sqlite"
  read -r s m < <(timed "$bin" phantom --count 20 --seed 1 --quiet --out "$work/pop")
  gen+=("$s"); genmem=$((m > genmem ? m : genmem))
  read -r s m < <(timed "$bin" kb build --quiet --out "$work/kb.sqlite" "$work/pop")
  build+=("$s"); buildmem=$((m > buildmem ? m : buildmem))
  read -r s m < <(timed bash -c "for f in '$work'/pop/*.nii.gz; do gzip -dc \"\$f\" >/dev/null; done")
  floor+=("$s")
  echo "run $r: phantoms ${gen[-1]} s, kb build ${build[-1]} s, decompress-only ${floor[-1]} s" >&2
done
g=$(printf '%s\n' "${gen[@]}" | median)
b=$(printf '%s\n' "${build[@]}" | median)
f=$(printf '%s\n' "${floor[@]}" | median)
info=$("$bin" kb info --kb "$work/kb.sqlite")
size=$(du -m "$work/kb.sqlite" | cut -f1)
popsize=$(du -sm "$work/pop" | cut -f1)
mkdir -p bench/results
{
  echo "# Foundation benchmark"
  echo
  echo "\`bash bench/foundation.sh $runs\` on $(nproc) cores, $(date -u +%Y-%m-%d). Median of $runs runs."
  echo
  echo "| step | median | budget | share of budget | peak memory |"
  echo "|---|---|---|---|---|"
  printf '| generate and write 20 phantoms (%s MB of NIfTI) | %.1f s | 60 s | %.2f | %d MB |\n' "$popsize" "$g" "$(awk "BEGIN{print $g/60}")" $((genmem / 1024))
  printf '| extract rays and build the KB from them (%s MB) | %.1f s | 60 s | %.2f | %d MB |\n' "$size" "$b" "$(awk "BEGIN{print $b/60}")" $((buildmem / 1024))
  echo
  printf 'Baseline in the same script: only decompressing the 40 NIfTI files takes %.1f s, so the KB build costs %.1fx the bare I/O.\n' "$f" "$(awk "BEGIN{print $b/$f}")"
  echo
  echo '```'
  echo "$info"
  echo '```'
} > bench/results/foundation.md
cat bench/results/foundation.md
