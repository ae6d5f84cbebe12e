#!/usr/bin/env bash
# Runs one LIGGGHTS laboratory-mill case end to end.
#
#   scripts/dem/run_case.sh CASE_DIR [--preset tiny|lab] [--set KEY=VALUE ...] [--np N]
#
# Writes into CASE_DIR: shell.stl, case_vars.in, case_classes.in, case.json (every
# parameter: dt, rotation start, omega), in.mill (the input used), log.liggghts (the
# LIGGGHTS log; screen output goes to screen.txt), dump.mill (dump custom: id type radius
# x y z vx vy vz, SI), torque.txt (fix ave/time: step Fx Fy Fz Tx Ty Tz, N and N*m about
# the origin on the mill axis +y: sums over the bead types) and torque_types.txt (step,
# T_y of each type's copy of the shell mesh: the torque of class k on the shell), plus
# force_check.txt with check_forces=1 (tiny). Exits non-zero if liggghts is missing or fails.
# --np N runs under mpirun with N ranks (needs mpirun; default 1 rank, no MPI launcher).
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
if [ $# -lt 1 ]; then
  sed -n '2,14p' "$0" >&2
  exit 2
fi
case_dir="$1"; shift
preset=tiny
np=1
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) preset="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --np) np="$2"; shift 2 ;;
    *) echo "run_case.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done

LIGGGHTS="${LIGGGHTS:-liggghts}"
if ! command -v "$LIGGGHTS" >/dev/null 2>&1; then
  echo "run_case.sh: '$LIGGGHTS' not found; install it with scripts/install-liggghts.sh" >&2
  exit 3
fi
PYTHON="${PYTHON:-python3}"
command -v "$PYTHON" >/dev/null 2>&1 || { echo "run_case.sh: python3 not found" >&2; exit 3; }

mkdir -p "$case_dir"
rm -f "$case_dir/dump.mill" "$case_dir/tracers.mill" "$case_dir/torque.txt" \
  "$case_dir/torque_types.txt" "$case_dir/force_check.txt" "$case_dir/log.liggghts"
"$PYTHON" "$here/make_case.py" --preset "$preset" --out "$case_dir" ${sets[@]+"${sets[@]}"}
cp "$here/in.mill" "$case_dir/in.mill"

start=$(date +%s.%N)
cd "$case_dir"
if [ "$np" -gt 1 ]; then
  # OpenMPI refuses to start as root without --allow-run-as-root (containers, CI).
  mpi_flags=()
  [ "$(id -u)" = 0 ] && mpi_flags+=(--allow-run-as-root)
  "${MPIRUN:-mpirun}" ${mpi_flags[@]+"${mpi_flags[@]}"} -np "$np" "$LIGGGHTS" -in in.mill \
    -log log.liggghts > screen.txt 2>&1 || status=$?
else
  "$LIGGGHTS" -in in.mill -log log.liggghts > screen.txt 2>&1 || status=$?
fi
status=${status:-0}
end=$(date +%s.%N)
wall=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }')
if [ "$status" -ne 0 ] || grep -q "^ERROR" log.liggghts screen.txt 2>/dev/null; then
  echo "run_case.sh: liggghts failed (status $status); last lines of $case_dir/log.liggghts:" >&2
  tail -n 15 log.liggghts >&2 || tail -n 15 screen.txt >&2
  exit 1
fi
for f in dump.mill torque.txt; do
  [ -s "$f" ] || { echo "run_case.sh: liggghts wrote no $f" >&2; exit 1; }
done
atoms=$(awk '/^ITEM: NUMBER OF ATOMS/ { getline; print; exit }' dump.mill)
echo "$wall" > wall_seconds.txt
echo "run_case.sh: $case_dir: preset $preset, $atoms particles, ${wall} s wall"
