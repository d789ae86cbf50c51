#!/usr/bin/env bash
# The web app's end-to-end test: a small phantom KB with MobileNet features, `cbrtf serve`
# on a free port over an unseen phantom, the KB's own and the real CTs of
# ../shared/data/realct (a NIfTI and a DICOM series), and app.test.mjs in Debian's
# headless Chromium. Screenshots go to OUTDIR. Needs chromium and this folder's
# node_modules (scripts/test.sh installs both); without them it skips visibly (exit 77,
# which CTest reports as skipped), except under CI (CI=true), where that is a failure.
# Usage: bash tests/e2e/run.sh CBRTF_BINARY OUTDIR
set -euo pipefail
cbrtf=$(realpath "$1")
out=$(realpath -m "$2")
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

missing=""
[ -x /usr/bin/chromium ] || missing="/usr/bin/chromium"
[ -d "$here/node_modules/playwright-core" ] || missing="$missing tests/e2e/node_modules (npm ci)"
[ -d "$root/../shared/models" ] || missing="$missing ../shared/models"
realct="$root/../shared/data/realct"
[ -d "$realct/example_ct_dicom" ] || missing="$missing ../shared/data/realct"
if [ -n "$missing" ]; then
  if [ "${CI:-}" = "true" ]; then echo "e2e: FAILED: missing $missing" >&2; exit 1; fi
  echo "e2e: SKIPPED: missing $missing"
  exit 77
fi

rm -rf "$out"
mkdir -p "$out"
source "$here/fixture.sh"
cd "$root"  # kb features finds ../shared/models from here, as the demo does
e2e_data "$cbrtf" "$out/data"
e2e_serve "$cbrtf" "$out/data" "$out" "$realct"
node "$here/app.test.mjs" "$url" "$out/data/query/phantom_000_labels.nii.gz" "$out" "$realct"
