#!/usr/bin/env bash
# Installs LIGGGHTS (Debian package `liggghts`, binary /usr/bin/liggghts) and python3 (the
# DEM mesh/input generator under scripts/dem/ uses only its standard library), and
# openmpi-bin (mpirun: Debian's liggghts is built against OpenMPI; run_case.sh --np N).
# Idempotent: installs only what is missing; runs apt-get update first when it must install.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
"$here/apt-install-missing.sh" install-liggghts liggghts python3 openmpi-bin
command -v liggghts >/dev/null || { echo "install-liggghts: liggghts not on PATH after install" >&2; exit 1; }
