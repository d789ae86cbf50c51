#!/usr/bin/env bash
# Installs cbrtf's Debian 12 build dependencies (as root, or with sudo) and builds it in
# build/ (Release). Safe to run again: apt is skipped when everything is installed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config
  libinsighttoolkit5-dev libsqlite3-dev zlib1g-dev libpng-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev
  libopencv-dev libnlopt-cxx-dev libcpp-httplib-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build build -j "$(nproc)"
