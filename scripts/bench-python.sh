#!/usr/bin/env bash
# bench-python.sh [BUILD_DIR] [-- options of scripts/bench_python.py]
# Measures the Python module's overhead: peptflow.reconstruct on an in-memory numpy array
# of 10^7 LoRs against the C++ library directly, in one run (docs/python.md has the table).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
shift || true
[ "${1:-}" = "--" ] && shift
cmake --build "$build" --target peptflow_python peptflow_bench_python_overhead
python=$(sed -n 's/^PEPTFLOW_PYTHON_EXECUTABLE:INTERNAL=//p' "$build/CMakeCache.txt")
PYTHONPATH="$build/python" "${python:-python3}" "$here/bench_python.py" \
  "$build/apps/bench/peptflow_bench_python_overhead" "$@"
