#!/usr/bin/env bash
# Builds cbrtf with AddressSanitizer + UndefinedBehaviorSanitizer (g++) in build-asan/ and
# runs every test there (the web app's too). Any report fails the run. About 2-3 times the
# plain test time; not part of CI, which must stay under 30 minutes (see README, Tests).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCBRTF_SANITIZE=ON >/dev/null
cmake --build build-asan -j "$(nproc)"
(cd tests/e2e && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
# Leaks are reported too, but not ITK's and GDCM's singletons kept until exit.
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp
ctest --test-dir build-asan --output-on-failure -j "$(nproc)"
