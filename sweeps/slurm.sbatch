#!/bin/bash
# Run a sweep as a Slurm job array of N shards, then merge.
#   sbatch --array=1-8 sweeps/slurm.sbatch sweeps/design-space.toml
#   # when all tasks are done:
#   elevib merge results/design-space/shard-*-of-8 --out results/design-space/merged
# Each task runs the deterministic slice K/N (ids with id mod N = K - 1) into its own
# folder; `elevib merge` checks that the shards come from the same sweep file (sha256)
# and cover every id exactly once. A task that was killed can be rerun with --resume.
#SBATCH --job-name=elevib-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=elevib-%A_%a.log
set -euo pipefail
SWEEP=${1:?usage: sbatch --array=1-N slurm.sbatch SWEEP.toml}
K=${SLURM_ARRAY_TASK_ID:?run as a job array}
N=${SLURM_ARRAY_TASK_COUNT:?run as a job array}
elevib sweep "$SWEEP" --shard "$K/$N" --threads "${SLURM_CPUS_PER_TASK:-1}" --resume 2>/dev/null \
  || elevib sweep "$SWEEP" --shard "$K/$N" --threads "${SLURM_CPUS_PER_TASK:-1}"
