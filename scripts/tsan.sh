#!/usr/bin/env bash
# The web API's tests under ThreadSanitizer (issue 5 asks for one such run; rerun it after
# changing the server): builds build-tsan/ with -fsanitize=thread and runs the Server*
# tests, which include concurrent queries and a race to load one volume. Any report fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=thread" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" >/dev/null
cmake --build build-tsan -j "$(nproc)" --target cbrtf cbrtf_tests
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
  ./build-tsan/tests/cbrtf_tests --gtest_filter='Server*:ServeCli*'
