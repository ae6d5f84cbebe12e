#!/usr/bin/env bash
# The main job on the bundled samples: installs what is needed, builds, then
#  1. describes the real single-tracer recording (Birmingham text format),
#  2. converts it to peptflow's HDF5 schema,
#  3. reconstructs the tracer's locations from the HDF5 file (Birmingham method) and
#     summarises them,
#  4. times the reconstruction methods against their error on a simulated scene,
#  5. runs the mill-power chain on data-samples/mill/ (peptflow power),
#  6. runs the sample campaign data-samples/campaign/ (three speeds) with the Snakemake
#     workflow of scripts/workflow/ on the local cores: demo-output/campaign/campaign.html.
# Outputs go to demo-output/ (or $PEPTFLOW_DEMO_OUT).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
build=${PEPTFLOW_BUILD_DIR:-$root/build}
peptflow="$build/apps/peptflow/peptflow"
out=${PEPTFLOW_DEMO_OUT:-$root/demo-output}
mkdir -p "$out"
sample="$root/data-samples/birmingham/sample_1p_fluidised_bed.csv"

echo "== the recording"
"$peptflow" info "$sample"
echo "== convert to HDF5"
"$peptflow" convert "$sample" -o "$out/fluidised_bed_lors.h5"
echo "== reconstruct (Birmingham method, 200 LoRs per sample, fopt 0.5)"
"$peptflow" reconstruct "$out/fluidised_bed_lors.h5" -o "$out/fluidised_bed_locations.h5" \
  --sample-size 200 --fopt 0.5
"$peptflow" info "$out/fluidised_bed_locations.h5"
"$peptflow" convert "$out/fluidised_bed_locations.h5" -o "$out/fluidised_bed_locations.csv"
echo "== speed against error on the simulated standard scene"
"$peptflow" bench --lors 400000 --sample-sizes 100,200,500 --fopts 0.5 --corrupt 0.2,0.6 --repeat 1 \
  --csv "$out/bench.csv" --svg "$out/bench.svg"
echo "== mill power of the synthetic experiment (two classes, torque transducer log)"
"$peptflow" power "$root/data-samples/mill/experiment.ini" -o "$out/power-synthetic" --bench-svg "$out/bench.svg"
echo "== mill power of the DEM-derived experiment: virtual PEPT of a LIGGGHTS mill against its shell torque"
"$peptflow" power "$root/data-samples/dem/small70/experiment.ini" -o "$out/power"
echo "== a campaign: the synthetic mill at three speeds (Snakemake workflow, local cores)"
(cd "$out" && snakemake -s "$root/scripts/workflow/Snakefile" --cores "$(nproc)" -q \
  --config campaign="$root/data-samples/campaign/campaign.ini" out="$out/campaign" peptflow="$peptflow")
echo "demo: outputs are in $out; the mill power report is $out/power/report.html"
echo "demo: (the synthetic experiment's report is $out/power-synthetic/report.html;"
echo "demo:  the campaign's is $out/campaign/campaign.html)"
