#!/usr/bin/env bash
# Runs a fixed set of commands on the bundled samples with one peptflow binary and keeps
# every output (summary.json, CSV tables, locations, trajectories, fields, stdout) in OUTDIR,
# so that two builds (before and after a change that must not change behaviour) can be
# compared with scripts/compare-outputs.py.
#   scripts/sample-outputs.sh PEPTFLOW OUTDIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pf=$(realpath "$1")
out=$2
rm -rf "$out"
mkdir -p "$out"
s=$root/data-samples
run() {  # run NAME ARGS...: stdout to OUTDIR/NAME.stdout
  local name=$1
  shift
  "$pf" "$@" > "$out/$name.stdout"
}
for f in sample_1p_fluidised_bed sample_2p_42rpm sample_2p_static; do
  run "info-$f" info "$s/birmingham/$f.csv"
  run "convert-$f" convert "$s/birmingham/$f.csv" -o "$out/$f-lors.h5"
done
b=$s/birmingham/sample_1p_fluidised_bed.csv
run rec-birmingham reconstruct "$b" -o "$out/loc-birmingham.csv" --sample-size 200 --fopt 0.5
run rec-robust reconstruct "$b" -o "$out/loc-robust.csv" --method robust --sample-size 200
run rec-window reconstruct "$b" -o "$out/loc-window.csv" --time-window 20 --time-overlap 5
run rec-h5 reconstruct "$out/sample_1p_fluidised_bed-lors.h5" -o "$out/loc-birmingham.h5"
run info-loc-h5 info "$out/loc-birmingham.h5"
run rec-multi reconstruct "$s/birmingham/sample_2p_42rpm.csv" -o "$out/loc-multi.csv" --method multi --tracers 2 --sample-size 400
run track-1p track "$out/loc-birmingham.csv" -o "$out/traj-1p.csv"
run track-2p track "$out/loc-multi.csv" -o "$out/traj-2p.csv" --tracers 2 --frame-ms 1
run sim simulate --duration-ms 500 -o "$out/sim.csv" --truth "$out/sim-truth.csv"
run info-dem info "$s/dem/tiny/dump.mill" --dem-dt 2e-5
for e in mill/experiment.ini dem/small70/experiment.ini; do
  name=$(echo "$e" | tr '/.' '--')
  run "power-$name" power "$s/$e" -o "$out/power-$name" --no-bench
  run "bin-$name" bin "$s/$e" -o "$out/fields-$name.csv"
done
run vtk export-vtk --config "$s/mill/experiment.ini" -o "$out/vtk-mill"
echo "sample-outputs: $(find "$out" -type f | wc -l) files in $out"
