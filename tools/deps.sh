#!/usr/bin/env bash
# deps.sh - make sure the Debian packages ptpb builds and tests with are installed.
# As root: installs what is missing with apt-get. Otherwise: prints the one apt-get line
# needed and fails. Usage: tools/deps.sh [extra-package ...]
set -eu
# ffmpeg: `ptpb video` and its test (ffprobe); chromium: the HTML viewer's browser test;
# python3-dev, python3-pytest: the Python module (make python) and its test; libopenvdb-dev,
# libboost-dev: .vdb density grids (optional in CMake: without them .vdb files are refused);
# libhdf5-dev, python3-h5py, python3-yaml: the nlos camera's capture.hdf5 (optional in CMake)
# and its test; libopenmpi-dev, openmpi-bin: mpirun -np N ptpb render (optional in CMake)
# and tests/test_mpi.sh.
# Optional, installed by `make fuzz` only (tools/deps.sh clang libomp-dev): clang with
# libFuzzer and its OpenMP, for the fuzz targets of tests/fuzz.
pkgs="build-essential cmake pkg-config libembree-dev libcjson-dev libopenexr-dev libassimp-dev libpng-dev python3 python3-numpy ffmpeg chromium python3-dev python3-pytest libopenvdb-dev libboost-dev libhdf5-dev python3-h5py python3-yaml libopenmpi-dev openmpi-bin $*"
missing=""
for p in $pkgs; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" != 0 ]; then
  echo "ptpb needs these Debian packages; install them with:" >&2
  echo "  sudo apt-get install -y$missing" >&2
  exit 1
fi
echo "ptpb: installing Debian packages:$missing" >&2
export DEBIAN_FRONTEND=noninteractive
if ! apt-get install -y -q --no-install-recommends $missing; then
  apt-get update -q
  apt-get install -y -q --no-install-recommends $missing
fi
