#!/usr/bin/env bash
# Configures and builds peptflow (Release) into build/ (or $PEPTFLOW_BUILD_DIR).
# PEPTFLOW_WERROR=1 treats warnings as errors (scripts/test.sh sets it: CI builds with it);
# further arguments go to the first cmake configure.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${PEPTFLOW_BUILD_DIR:-$root/build}
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
fi
# Re-configuring an existing tree is cheap and keeps the warning setting as asked.
cmake -S "$root" -B "$build" -DPEPTFLOW_WERROR="$([ "${PEPTFLOW_WERROR:-0}" = 1 ] && echo ON || echo OFF)" >/dev/null
cmake --build "$build" --parallel "$(nproc)"
