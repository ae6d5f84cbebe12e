#!/usr/bin/env bash
# A campaign as a plain Slurm job array, without Snakemake:
#
#   scripts/workflow/slurm-campaign.sh CAMPAIGN OUT [sbatch options...]
#
# submits one array task per run (task i runs `campaign.py run CAMPAIGN OUT --index i
# --skip-existing`, so a re-submission redoes only what is missing or changed) and an
# aggregation job that starts after every task succeeded (--dependency=afterok) and writes
# OUT/campaign.{html,csv,json}. Prints the two job ids. PEPTFLOW names the binary; a DEM run
# ([dem] with ranks > 1) needs its ranks as tasks: give e.g. --ntasks=2 among the options.
set -euo pipefail
if [ $# -lt 2 ]; then sed -n '2,11p' "$0" >&2; exit 2; fi
here=$(cd "$(dirname "$0")" && pwd)
campaign=$(realpath "$1"); out=$(realpath -m "$2"); shift 2
python3 "$here/campaign.py" check "$campaign" >/dev/null
n=$(python3 "$here/campaign.py" list "$campaign" | wc -l)
mkdir -p "$out/slurm"
peptflow=${PEPTFLOW:-$(python3 -c "import sys; sys.path.insert(0, '$here'); import campaign; print(campaign.default_peptflow())")}
array=$(sbatch --parsable --job-name=pf-runs --array=0-$((n - 1)) --output="$out/slurm/run-%a.out" "$@" \
  --wrap "python3 '$here/campaign.py' run '$campaign' '$out' --index \$SLURM_ARRAY_TASK_ID --skip-existing --peptflow '$peptflow'")
report=$(sbatch --parsable --job-name=pf-report --dependency=afterok:"${array%%;*}" \
  --output="$out/slurm/report.out" --wrap "python3 '$here/campaign.py' report '$campaign' '$out'")
echo "runs: job $array ($n tasks); report: job $report (after all succeed)"
