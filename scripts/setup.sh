#!/usr/bin/env bash
# Installs cbrtf's Debian 12 build dependencies (as root, or with sudo) and builds it in
# build/ (Release). Safe to run again: apt is skipped when everything is installed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config
  libinsighttoolkit5-dev libsqlite3-dev zlib1g-dev libpng-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev
  libopencv-dev libnlopt-cxx-dev libcpp-httplib-dev libhnswlib-dev
)
bash scripts/install_packages.sh "${packages[@]}"

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build build -j "$(nproc)"
