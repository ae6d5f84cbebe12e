#!/usr/bin/env bash
# Installs every Debian package peptflow needs to build, test and run its demo.
# Idempotent: installs only what is missing; runs apt-get update first when it must install.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
"$here/install-liggghts.sh"  # DEM engine for the LIGGGHTS end-to-end test

packages=(
  g++ cmake ninja-build pkg-config
  clang-format  # scripts/check-format.sh (CI checks the layout of every source file)
  libeigen3-dev libhdf5-dev libboost-program-options-dev catch2 libfmt-dev
  hdf5-tools  # h5dump: scripts/compare-outputs.py compares HDF5 outputs by content
  chromium fonts-dejavu-core  # headless rendering test of the power report
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module and its tests
  python3-venv python3-pip python3-setuptools python3-wheel python3-build  # wheel and pip install test
  dpkg-dev file  # the Debian package: cpack's DEB generator, dpkg-shlibdeps
  snakemake slurm-wlm munge  # campaigns: scripts/workflow (Snakemake; the single-node Slurm test)
)
"$here/apt-install-missing.sh" install-deps "${packages[@]}"
