#!/usr/bin/env bash
# Sets up, builds and runs every test: the README's second command (CI runs it too).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# The web app's end-to-end test runs in Debian's Chromium, driven by npm's playwright-core
# (which must never download a browser of its own).
e2e_packages=(chromium fonts-dejavu-core)
command -v npm >/dev/null || e2e_packages+=(nodejs npm)
bash scripts/install_packages.sh "${e2e_packages[@]}"
# qemu-user runs the DTW kernels' baseline clones on an emulated CPU without AVX (tests/cpu_clones).
bash scripts/install_packages.sh qemu-user
(cd tests/e2e && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
ctest --test-dir build --output-on-failure -j "$(nproc)"
