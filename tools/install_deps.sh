#!/usr/bin/env bash
# Installs the Debian 12 packages the build needs, and only those that are missing.
# Usage: tools/install_deps.sh [extra-package ...]   (bench/ passes its peers here)
set -euo pipefail
packages=(cmake g++ make pkg-config zlib1g-dev libtbb-dev libopenvdb-dev libboost-iostreams-dev
          libblosc-dev libdraco-dev libgtest-dev libgmock-dev libbenchmark-dev
          libcli11-dev nlohmann-json3-dev "$@")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "installing missing packages: ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "error: need root to install: ${missing[*]} (run: sudo apt-get install ${missing[*]})" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
