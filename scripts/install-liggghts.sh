#!/usr/bin/env bash
# Installs LIGGGHTS (Debian package `liggghts`, binary /usr/bin/liggghts) and python3 (the
# DEM mesh/input generator under scripts/dem/ uses only its standard library).
# Idempotent: installs only what is missing; runs apt-get update first when it must install.
set -euo pipefail

packages=(liggghts python3)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-liggghts: liggghts and python3 present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-liggghts: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
command -v liggghts >/dev/null || { echo "install-liggghts: liggghts not on PATH after install" >&2; exit 1; }
