#!/usr/bin/env bash
# Installs the Debian 12 packages the build needs, and only those that are missing
# (the Python module's: pybind11 and Debian's python3 with numpy, pytest and the tools
# `pip install --no-build-isolation .` uses; Open MPI for edgegroups-mpi, which the build
# makes when it finds MPI and `make test` runs under mpirun).
# Usage: tools/install_deps.sh [extra-package ...]   (bench/ passes its peers here)
set -euo pipefail
packages=(cmake g++ make pkg-config zlib1g-dev libtbb-dev libopenvdb-dev libboost-iostreams-dev
          libblosc-dev libdraco-dev libgtest-dev libgmock-dev libbenchmark-dev
          libcli11-dev nlohmann-json3-dev
          pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest
          python3-setuptools python3-wheel python3-pip python3-venv
          libopenmpi-dev openmpi-bin "$@")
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
