#!/usr/bin/env bash
# The three-class power chain on simulated LoRs, whole process (issue 17 item 5: 10^8 LoRs
# in at most 10 s of wall time on two cores).
#
#   scripts/bench-power-chain.sh [--rate R] [--runs N] PEPTFLOW WORKDIR
#
# Three classes of one tracer each, the paths of data-samples/mill (class_3mm.csv tracers 0
# and 1, class_6mm.csv tracer 0), each simulated over 29.4 s by
#   PEPTFLOW simulate --tracer "trajectory file=F tracer=K" --duration-ms 29400 --rate R
# (faces camera, geometric rate model: R LoRs/s with the tracer at the centre of the field
# of view, fewer elsewhere; seed 1). R = 1600000 (the default) gives 1.00e8 LoRs in all
# (3.3e7 a class, 64 bytes a LoR in HDF5: 6.4 GB in WORKDIR; R = 300000: 1.9e7). The LoR
# files are made once and reused while their rate is the same (WORKDIR/rate).
# WORKDIR/experiment.ini is data-samples/mill/experiment.ini with the three classes
# (3mm_a, 3mm_b: 3 mm, 6 kg; 6mm: 6 mm, 15 kg; data = lors_*.h5), `[track] tracers = 1`
# and `[time] end = 28.3636` (26 revolutions at 55 rpm); Birmingham reconstruction with the
# defaults. Then `PEPTFLOW power experiment.ini -o OUT --no-bench` runs N times (default 3)
# under /usr/bin/time, after one untimed run that puts the LoR files in the page cache.
# Printed: a table of wall, user, sys and CPU/wall per run with the load average before it;
# the LoR total; and whether summary.json (without its version lines) is the same every run.
# The wall time means something only when the machine is quiet (load average below 1.5).
set -euo pipefail
rate=1600000
runs=3
while [[ $# -gt 2 ]]; do
  case $1 in
    --rate) rate=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    *) echo "usage: $0 [--rate R] [--runs N] PEPTFLOW WORKDIR" >&2; exit 2 ;;
  esac
done
if [[ $# -ne 2 ]]; then
  echo "usage: $0 [--rate R] [--runs N] PEPTFLOW WORKDIR" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
pf=$(realpath "$1")
work=$2
mill=$root/data-samples/mill
mkdir -p "$work"
work=$(realpath "$work")

if [[ "$(cat "$work/rate" 2>/dev/null)" != "$rate" ]]; then
  rm -f "$work/rate" "$work"/lors_*.h5 "$work/lors.txt"
  for spec in "a $mill/class_3mm.csv 0" "b $mill/class_3mm.csv 1" "c $mill/class_6mm.csv 0"; do
    read -r name file tracer <<< "$spec"
    "$pf" simulate --tracer "trajectory file=$file tracer=$tracer" --duration-ms 29400 \
      --rate "$rate" --seed 1 -o "$work/lors_$name.h5" | grep "^simulated" | tee -a "$work/lors.txt"
  done
  echo "$rate" > "$work/rate"
fi
total=$(awk '{ n += $2 } END { printf "%d", n }' "$work/lors.txt")

# The experiment: the mill sample's file with the three LoR classes.
awk -v mill="$mill" '
  /^\[class\]/ { skip = 1; next }
  /^\[/ && skip { skip = 0 }
  skip { next }
  /^torque_log/ { sub(/torque\.csv/, mill "/torque.csv") }
  /^end = / { $0 = "end = 28.363636363636   # s: 26 whole revolutions at 55 rpm" }
  { print }' "$mill/experiment.ini" > "$work/experiment.ini"
cat >> "$work/experiment.ini" << 'EOF'

[class]
name = 3mm_a
diameter = 3
mass = 6
data = lors_a.h5

[class]
name = 3mm_b
diameter = 3
mass = 6
data = lors_b.h5

[class]
name = 6mm
diameter = 6
mass = 15
data = lors_c.h5

[track]
tracers = 1
EOF

"$pf" power "$work/experiment.ini" -o "$work/out-warm" --no-bench > /dev/null
echo "peptflow power, three classes, $total LoRs (rate $rate), $(nproc) cores; $pf"
echo
echo "| run | load average before | wall s | user s | sys s | CPU / wall | M LoRs/s wall |"
echo "|---|---|---:|---:|---:|---:|---:|"
same=yes
for ((k = 1; k <= runs; ++k)); do
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  rm -rf "$work/out"
  /usr/bin/time -f "%e %U %S" -o "$work/time.txt" \
    "$pf" power "$work/experiment.ini" -o "$work/out" --no-bench > /dev/null
  read -r wall user sys < "$work/time.txt"
  awk -v k="$k" -v l="$load" -v w="$wall" -v u="$user" -v s="$sys" -v n="$total" \
    'BEGIN { printf "| %d | %s | %.2f | %.2f | %.2f | %.2f | %.1f |\n", k, l, w, u, s, (u + s) / w, n / w / 1e6 }'
  if ! diff -q <(grep -v version "$work/out/summary.json") \
    <(grep -v version "$work/out-warm/summary.json") > /dev/null; then
    same=NO
  fi
done
echo
echo "summary.json the same in every run: $same"
