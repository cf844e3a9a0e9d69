#!/usr/bin/env bash
# One task of a Slurm job array: renders its share of the samples as a part. Submit it with
# cluster/submit-slurm.sh, which also queues the merge. Every task renders the same scene
# with the same settings; task i takes samples [i*SPP/N, (i+1)*SPP/N).
#
# Environment (exported by submit-slurm.sh): LOBE (the binary), SCENE, SPP, PARTS (a
# directory), and LOBE_ARGS (any further `lobe render` flags, the same for every task).
#
# Requeued or rerun after a time limit (Slurm sends SIGTERM, lobe writes what it has), a task
# resumes its own part: `--resume` continues it, and says "nothing to render" if it was done.
#SBATCH --job-name=lobe-part
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
: "${LOBE:?}" "${SCENE:?}" "${SPP:?}" "${PARTS:?}"
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array)}
i=${SLURM_ARRAY_TASK_ID:?run as a job array}
a=$((i * SPP / n))
b=$(((i + 1) * SPP / n))
part="$PARTS/part-$i.exr"
resume=()
[[ -f $part ]] && resume=(--resume "$part")
# exec: the time limit's SIGTERM then reaches lobe itself, not a shell that would die first.
# shellcheck disable=SC2086 # LOBE_ARGS is a list of flags
exec "$LOBE" render "$SCENE" --spp "$SPP" --samples "$a..$b" --threads "${SLURM_CPUS_PER_TASK:-1}" \
    ${LOBE_ARGS:-} "${resume[@]}" -o "$part"
