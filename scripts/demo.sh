#!/usr/bin/env bash
# Sets up, builds and runs the demo on the built-in phantom population: the README's first command.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
./build/cbrtf demo --force --out demo
echo "demo: see demo/README.md"
