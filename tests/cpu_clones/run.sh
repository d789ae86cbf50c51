#!/usr/bin/env bash
# The DTW kernels are compiled for x86-64-v3 and for the baseline x86-64, and the CPU picks
# (src/core/cpu_clones.h): both must compute the same distances to the bit. Runs DIGEST on
# this CPU and under qemu-user emulating a CPU without AVX (Westmere), which makes the
# baseline clones run, and compares the outputs. Skips (77) where this CPU has no AVX2 or
# qemu-user is missing, except under CI (CI=true), where a missing qemu-user is a failure.
# Usage: bash tests/cpu_clones/run.sh DIGEST
set -euo pipefail
digest=$1
if ! grep -qw avx2 /proc/cpuinfo; then echo "cpu_clones: SKIPPED: this CPU has no AVX2, so only the baseline clones run"; exit 77; fi
if ! command -v qemu-x86_64 >/dev/null; then
  if [ "${CI:-}" = "true" ]; then echo "cpu_clones: FAILED: qemu-x86_64 (Debian's qemu-user) is missing" >&2; exit 1; fi
  echo "cpu_clones: SKIPPED: qemu-x86_64 (Debian's qemu-user) is missing"
  exit 77
fi
native=$("$digest")
baseline=$(qemu-x86_64 -cpu Westmere "$digest")
lines=$(printf '%s\n' "$native" | wc -l)
if [ "$native" != "$baseline" ]; then
  echo "cpu_clones: FAILED: the x86-64-v3 and baseline kernels differ:" >&2
  diff <(printf '%s\n' "$native") <(printf '%s\n' "$baseline") | head -5 >&2
  exit 1
fi
echo "cpu_clones: the x86-64-v3 and baseline kernels agree on all $lines lines"
