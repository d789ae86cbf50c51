#!/usr/bin/env bash
# The web app's interactive speed (bench/web_speed.mjs) on the e2e test's data and the real
# CTs of ../shared/data/realct, written to bench/results/web_speed.md. Needs what the e2e test needs (scripts/test.sh installs it).
# Usage: bash bench/web_speed.sh [CBRTF_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
cbrtf=$(realpath "${1:-build/cbrtf}")
out=$(realpath -m build/web_speed)
rm -rf "$out"
mkdir -p "$out" bench/results
source tests/e2e/fixture.sh
e2e_data "$cbrtf" "$out/data"
e2e_serve "$cbrtf" "$out/data" "$out" "$(realpath ../shared/data/realct)"
node bench/web_speed.mjs "$url" bench/results/web_speed.md
