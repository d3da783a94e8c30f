#!/bin/bash
# Merges the shards of a tether study flown by sweep.sbatch into the files one machine writes
# (docs/cluster.md). Submit it after the array:
#
#   sbatch --dependency=afterok:<array job id> examples/slurm/merge.sbatch
#
# OUT must be the array's (default `sweep`); the merged study goes to OUT/merged.
#SBATCH --job-name=tether-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=tether-merge-%j.out
set -euo pipefail
TETHER=${TETHER:-tether}
OUT=${OUT:-sweep}
shopt -s nullglob
shards=("$OUT"/task-*)
if [ ${#shards[@]} -eq 0 ]; then
    echo "merge.sbatch: no shard folders under $OUT/task-*: did the array run with the same OUT?" >&2
    exit 2
fi
exec "$TETHER" sweep --merge "${shards[@]}" --out "$OUT/merged"
