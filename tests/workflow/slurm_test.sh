#!/usr/bin/env bash
# Starts a real single-node Slurm (Debian's slurm-wlm with munge, private socket, ports and
# state under WORK) and runs the sample campaign through it: the plain job array of
# scripts/workflow/slurm-campaign.sh (with its afterok aggregation job) and the Snakemake
# workflow with its Slurm profile. Checks the results, and that a failing run keeps the
# aggregation job from starting. Prints the wall times.  Usage: slurm_test.sh SOURCE WORK
set -euo pipefail
src=$(realpath "$1"); work=$(realpath -m "$2")
peptflow=${PEPTFLOW:?PEPTFLOW must name the peptflow binary}
fail() { echo "slurm_test: FAIL: $*" >&2; exit 1; }
[ "$(id -u)" = 0 ] || fail "must run as root (it starts slurmctld, slurmd and munged)"
for c in munged slurmctld slurmd sbatch squeue sinfo scontrol snakemake; do
  command -v "$c" >/dev/null || fail "'$c' not found: scripts/install-deps.sh installs slurm-wlm, munge, snakemake"
done
[ -r /etc/munge/munge.key ] || fail "/etc/munge/munge.key missing (the munge package makes it)"

rm -rf "$work"; mkdir -p "$work"/{state,spool,log}
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 / 2)}' /proc/meminfo)
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=peptflowtest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge.sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPort=$port
SlurmdPort=$((port + 1))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
cleanup() {
  for p in slurmd slurmctld munged; do
    [ -f "$work/$p.pid" ] && kill "$(cat "$work/$p.pid")" 2>/dev/null || true
  done
}
trap cleanup EXIT
munged --socket="$work/munge.sock" --pid-file="$work/munged.pid" --log-file="$work/log/munged.log" \
  --seed-file="$work/munge.seed" --force
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for i in $(seq 60); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 1
  [ "$i" = 60 ] && { tail -20 "$work"/log/*.log >&2; fail "the node did not come up in 60 s"; }
done
echo "slurm_test: single-node Slurm up ($host, port $port)"

wait_jobs() {  # wait until no job of ours is pending or running (at most $1 s)
  for i in $(seq "$1"); do
    [ -z "$(squeue -h -o %i -t PENDING,RUNNING,CONFIGURING,COMPLETING 2>/dev/null)" ] && return 0
    sleep 1
  done
  squeue >&2; fail "jobs still queued after $1 s"
}

# 1. The plain job array with an afterok aggregation job.
out=$work/array
t0=$(date +%s.%N)
PEPTFLOW=$peptflow "$src/scripts/workflow/slurm-campaign.sh" "$src/data-samples/campaign/campaign.ini" "$out"
wait_jobs 300
t1=$(date +%s.%N)
[ -f "$out/campaign.csv" ] || { cat "$out"/slurm/*.out >&2 || true; fail "the aggregation job wrote no campaign.csv"; }
rows=$(($(wc -l < "$out/campaign.csv") - 1))
[ "$rows" = 3 ] || fail "campaign.csv has $rows runs, expected 3"
for r in speed40 speed55 speed70; do
  grep -q '"status": "ok"' "$out/runs/$r/run.json" || fail "run $r did not finish"
done
echo "slurm_test: job array + afterok report: $(python3 -c "print(f'{$t1 - $t0:.1f}')") s wall"

# 2. A campaign with a failing run: the report job must never start (afterok).
bad=$work/bad
mkdir -p "$bad"
printf '[mill]\ndiameter = -1\n' > "$bad/broken.ini"
sed "s#^experiment = speed55/experiment.ini#experiment = $bad/broken.ini#; s#^experiment = speed#experiment = $src/data-samples/campaign/speed#" \
  "$src/data-samples/campaign/campaign.ini" > "$bad/campaign.ini"
PEPTFLOW=$peptflow "$src/scripts/workflow/slurm-campaign.sh" "$bad/campaign.ini" "$bad/out" >/dev/null
for i in $(seq 120); do
  reason=$(squeue -h -n pf-report -o %r 2>/dev/null || true)
  [ "$reason" = DependencyNeverSatisfied ] && break
  sleep 1
done
[ "$reason" = DependencyNeverSatisfied ] || fail "the report job of a failed campaign is '$reason', not held"
[ ! -e "$bad/out/campaign.csv" ] || fail "a failed campaign got a report"
scancel -n pf-report
echo "slurm_test: a failed run holds the report job (DependencyNeverSatisfied)"

# 3. The same Snakemake workflow as on the local cores, through its Slurm profile.
smk=$work/snakemake
mkdir -p "$smk"
t0=$(date +%s.%N)
(cd "$smk" && snakemake -s "$src/scripts/workflow/Snakefile" --profile "$src/scripts/workflow/profiles/slurm" \
  -q --config campaign="$src/data-samples/campaign/campaign.ini" out="$smk/out" peptflow="$peptflow") \
  > "$smk/log.txt" 2>&1 || { tail -30 "$smk/log.txt" >&2; fail "snakemake with the Slurm profile failed"; }
t1=$(date +%s.%N)
cmp <(cut -d, -f1-2 "$out/campaign.csv") <(cut -d, -f1-2 "$smk/out/campaign.csv") ||
  fail "Snakemake on Slurm and the job array disagree on the runs"
ls "$smk"/slurm-*.out >/dev/null 2>&1 || fail "Snakemake did not go through sbatch"
echo "slurm_test: Snakemake with the Slurm profile: $(python3 -c "print(f'{$t1 - $t0:.1f}')") s wall"
echo "slurm_test: PASS"
