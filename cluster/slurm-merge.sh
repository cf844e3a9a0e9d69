#!/usr/bin/env bash
# The job that merges the array's parts once every task has succeeded (submit-slurm.sh
# queues it with --dependency=afterok on the array). Environment: LOBE, PARTS, OUT.
#SBATCH --job-name=lobe-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.log
set -euo pipefail
: "${LOBE:?}" "${PARTS:?}" "${OUT:?}"
exec "$LOBE" merge "$PARTS"/part-*.exr -o "$OUT"
