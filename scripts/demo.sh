#!/usr/bin/env bash
# The main job on the bundled sample: installs what is needed, builds, then reads the
# real Birmingham recording in data-samples/, prints what it holds, and converts it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
build=${PEPTFLOW_BUILD_DIR:-$root/build}
peptflow="$build/apps/peptflow/peptflow"
out=${PEPTFLOW_DEMO_OUT:-$root/demo-output}
mkdir -p "$out"
sample="$root/data-samples/birmingham/sample_2p_42rpm.csv"

"$peptflow" info "$sample"
"$peptflow" convert "$sample" -o "$out/sample_2p_42rpm.h5"
"$peptflow" info "$out/sample_2p_42rpm.h5"
echo "demo: outputs are in $out"
