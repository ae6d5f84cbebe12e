#!/usr/bin/env bash
# fuzz-smoke.sh [SECONDS] : builds the libFuzzer targets (preset `fuzz`, build-fuzz/) and
# runs each for SECONDS (default 20) from its seed corpus, tests/fuzz/corpus/<target>/.
# New inputs go to a scratch corpus (the committed seeds are never touched); any crash,
# leak, timeout or out-of-memory stops the script with the reproducer's path. CI runs it
# from scripts/test.sh; docs/robustness.md gives the long runs.
#
# Environment: PEPTFLOW_FUZZ_DIR (default ROOT/build-fuzz), PEPTFLOW_FUZZ_TARGETS (a
# space-separated subset), PEPTFLOW_FUZZ_ARTIFACTS (where reproducers go; default a
# scratch folder that is kept on failure).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
build=${PEPTFLOW_FUZZ_DIR:-$root/build-fuzz}
# fuzz_hdf5 (raw file bytes into libhdf5) is left out by default: Debian's libhdf5 1.10
# hangs on some corrupted files inside H5Aread (tests/fuzz/libhdf5-hangs/, docs/robustness.md),
# which peptflow cannot fix; fuzz_hdf5_schema covers peptflow's own HDF5 code.
targets=${PEPTFLOW_FUZZ_TARGETS:-"fuzz_birmingham fuzz_csv fuzz_hdf5_schema fuzz_adac fuzz_liggghts_dump fuzz_liggghts_torque fuzz_measured fuzz_config fuzz_ecat fuzz_camera_text fuzz_modular"}
"$root/scripts/install-fuzz-deps.sh"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DPEPTFLOW_FUZZ=ON -DPEPTFLOW_BUILD_TESTS=OFF -DPEPTFLOW_BUILD_APPS=OFF
fi
# shellcheck disable=SC2086
cmake --build "$build" --parallel "$(nproc)" --target $targets
scratch=$(mktemp -d "${TMPDIR:-/tmp}/peptflow-fuzz-smoke.XXXXXX")
artifacts=${PEPTFLOW_FUZZ_ARTIFACTS:-$scratch/artifacts}
mkdir -p "$artifacts"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in $targets; do
  mkdir -p "$scratch/$t"
  # -rss_limit_mb / -malloc_limit_mb: any single allocation or peak above 512 MB is a
  # finding (unbounded allocation); -timeout: one input taking more than 10 s is a hang.
  if TMPDIR=$scratch "$build/tests/fuzz/$t" "$scratch/$t" "$root/tests/fuzz/corpus/$t" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=512 -malloc_limit_mb=512 \
      -max_len=65536 -artifact_prefix="$artifacts/$t-" -print_final_stats=1 \
      >"$scratch/$t.log" 2>&1; then
    stats=$(grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "$scratch/$t.log" | tr '\n' ' ')
    cov=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+' "$scratch/$t.log" | tail -n 1)
    echo "fuzz-smoke: $t ok ($cov; $stats)"
  else
    echo "fuzz-smoke: $t FAILED; log $scratch/$t.log, reproducer in $artifacts:" >&2
    tail -n 40 "$scratch/$t.log" >&2
    status=1
  fi
done
if [ $status -eq 0 ]; then rm -rf "$scratch"; fi
exit $status
