#!/bin/bash
# An example Slurm job: the full noise sweep with 1000 seeds on 4 nodes, one MPI rank per
# node and one worker thread per core (docs/experiments.md, "Running on a cluster").
# Submit from the repository root after scripts/build:   sbatch scripts/slurm-example.sbatch
# If the job is preempted, requeued or hits its time limit, submitting it again continues
# where it stopped: --resume reuses every trial file already written in $OUT/trials/.
#SBATCH --job-name=hosmid-noise-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=hosmid-noise-sweep-%j.log
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"

OUT=${OUT:-results/noise_sweep_1000}
ARGS=(--seeds 1000 --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT" --resume --progress)

# srun starts the ranks itself when Slurm and Open MPI share PMIx (`srun --mpi=list`
# shows pmix); otherwise use Open MPI's launcher inside the allocation:
#   mpirun -np "$SLURM_NTASKS" --map-by ppr:1:node:pe="$SLURM_CPUS_PER_TASK" \
#     build/bin/exp_noise_sweep "${ARGS[@]}"
srun --mpi=pmix --cpus-per-task="${SLURM_CPUS_PER_TASK:-1}" build/bin/exp_noise_sweep "${ARGS[@]}"
