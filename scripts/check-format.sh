#!/usr/bin/env bash
# Fails (exit 1) when any C/C++ file that git tracks differs from .clang-format's layout;
# lists the files. CI runs it first (scripts/test.sh). Fix with:
#   git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | xargs clang-format -i
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check-format: clang-format is not installed (scripts/install-deps.sh)" >&2; exit 1; }
bad=$(git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | while read -r f; do
  clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || echo "$f"
done)
if [ -n "$bad" ]; then
  echo "check-format: these files differ from .clang-format (clang-format -i FILE):" >&2
  echo "$bad" >&2
  exit 1
fi
echo "check-format: $(git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | wc -l) files formatted"
