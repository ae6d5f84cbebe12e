#!/usr/bin/env bash
# Installs what is needed, builds, and runs every test. This is what CI runs:
#   1. the layout check (scripts/check-format.sh), the Release build (build/, warnings as
#      errors) and its whole test suite;
#   2. the same suite built with AddressSanitizer + UndefinedBehaviorSanitizer (preset
#      asan-ubsan, build-asan/, -O1, only the test targets and the CLI), except the
#      installed-package consumer test (it builds a project of its own, unsanitised) and the
#      campaign-workflow tests (Python and shell around the CLI: Snakemake, Slurm);
#   3. every libFuzzer target for a short time (scripts/fuzz-smoke.sh, build-fuzz/);
#   4. the wheel and `pip install .` into fresh venvs, reusing the Release tree
#      (scripts/test-wheel.sh; the Debian package is a CTest of phase 1, package:debian).
# Each phase prints its duration. PEPTFLOW_SKIP_SANITIZERS=1 / PEPTFLOW_SKIP_FUZZ=1 /
# PEPTFLOW_SKIP_WHEEL=1 leave out phase 2 / 3 / 4 (for a quick local run);
# PEPTFLOW_FUZZ_SECONDS sets the time per target.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
jobs=$(nproc)
phase_start=$SECONDS
phase() { echo "test.sh: $1 took $((SECONDS - phase_start)) s"; phase_start=$SECONDS; }

"$root/scripts/install-deps.sh"
"$root/scripts/check-format.sh"
PEPTFLOW_WERROR=1 "$root/scripts/build.sh"
build=${PEPTFLOW_BUILD_DIR:-$root/build}
ctest --test-dir "$build" --output-on-failure --parallel "$jobs"
phase "release build and tests"

if [ "${PEPTFLOW_SKIP_SANITIZERS:-0}" != 1 ]; then
  asan=$root/build-asan
  if [ ! -f "$asan/CMakeCache.txt" ]; then
    (cd "$root" && cmake --preset asan-ubsan)
  fi
  cmake --build "$asan" --parallel "$jobs" --target peptflow_tests
  (cd "$root" && ctest --preset asan-ubsan --parallel "$jobs" -E '^(package|workflow):')
  phase "sanitizer (asan-ubsan) build and tests"
fi

if [ "${PEPTFLOW_SKIP_FUZZ:-0}" != 1 ]; then
  "$root/scripts/fuzz-smoke.sh" "${PEPTFLOW_FUZZ_SECONDS:-10}"
  phase "fuzz smoke"
fi

if [ "${PEPTFLOW_SKIP_WHEEL:-0}" != 1 ]; then
  "$root/scripts/test-wheel.sh" "$build"
  phase "wheel and pip install"
fi
