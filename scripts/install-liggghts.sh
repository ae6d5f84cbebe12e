#!/usr/bin/env bash
# Installs LIGGGHTS (Debian package `liggghts`, binary /usr/bin/liggghts) and python3 (the
# DEM mesh/input generator under scripts/dem/ uses only its standard library).
# Idempotent: installs only what is missing; runs apt-get update first when it must install.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
"$here/apt-install-missing.sh" install-liggghts liggghts python3
command -v liggghts >/dev/null || { echo "install-liggghts: liggghts not on PATH after install" >&2; exit 1; }
