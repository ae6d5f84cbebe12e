#!/usr/bin/env bash
# Installs what the libFuzzer targets (tests/fuzz, CMake option PEPTFLOW_FUZZ) need: clang
# and its compiler-rt runtime, which holds libFuzzer (libclang_rt.fuzzer) and the ASan /
# UBSan runtimes for clang. Debian 12 packages; idempotent.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
"$here/apt-install-missing.sh" install-fuzz-deps clang libclang-rt-dev
