# Snakemake profile: every rule a Slurm batch job (generic cluster mode: needs only sbatch,
# no accounting database). Jobs of a DEM run ask for its MPI ranks as tasks.
cluster: "sbatch --parsable --job-name=pf-{rule}-{wildcards} --ntasks={resources.tasks} --cpus-per-task={threads} --time={resources.runtime} --output=slurm-%j.out"
jobs: 100
latency-wait: 30
default-resources:
  - tasks=1
  - runtime=30
