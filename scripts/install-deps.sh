#!/usr/bin/env bash
# Installs every Debian package peptflow needs to build, test and run its demo.
# Idempotent: installs only what is missing; runs apt-get update first when it must install.
set -euo pipefail
"$(dirname "$0")/install-liggghts.sh"  # DEM engine for the LIGGGHTS end-to-end test

packages=(
  g++ cmake ninja-build pkg-config
  libeigen3-dev libhdf5-dev libboost-program-options-dev catch2 libfmt-dev
  chromium fonts-dejavu-core  # headless rendering test of the power report
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
