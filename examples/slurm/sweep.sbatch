#!/bin/bash
# One shard of a tether study per array task (docs/cluster.md). Submit it as an array, then the
# merge job after it:
#
#   jid=$(sbatch --parsable --array=0-9 examples/slurm/sweep.sbatch --targets 10..100:10 --seeds 20)
#   sbatch --dependency=afterok:$jid examples/slurm/merge.sbatch
#
# The script's arguments are the study's grid flags (those of `tether sweep`; none: the paper's
# grid). It writes under OUT (default `sweep`), one folder per task: OUT/task-<id>. TETHER names
# the binary (default: `tether` on PATH). A task killed at its time limit and requeued resumes
# where it stopped (--requeue).
#SBATCH --job-name=tether-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --requeue
#SBATCH --output=tether-sweep-%A_%a.out
set -euo pipefail
TETHER=${TETHER:-tether}
OUT=${OUT:-sweep}
exec "$TETHER" sweep "$@" --shard slurm --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$OUT/task-$SLURM_ARRAY_TASK_ID"
