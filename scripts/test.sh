#!/usr/bin/env bash
# Sets up, builds and runs every test: the README's second command (CI runs it too).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"
