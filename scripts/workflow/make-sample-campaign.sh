#!/usr/bin/env bash
# Makes data-samples/campaign/speed{40,55,70}: the synthetic mill at three speeds, each a whole
# number of revolutions (6, 8, 10), the shoulder angle rising with speed (32, 40, 48 deg).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
for s in "40 32 6" "55 40 8" "70 48 10"; do
  set -- $s
  seconds=$(python3 -c "print(round(60 * $3 / $1, 6))")
  python3 "$root/scripts/make-mill-sample.py" "$root/data-samples/campaign/speed$1" --rpm "$1" \
    --seconds "$seconds" --shoulder-deg "$2" --seed $((20261222 + $1)) --experiment
done
