#!/usr/bin/env bash
# Renders SCENE at SPP samples a pixel as a Slurm job array of TASKS parts, then merges them
# into OUT in a job that depends on the array: the image is bit-identical to one
# `lobe render SCENE --spp SPP` with the same flags.
#
# Usage: cluster/submit-slurm.sh SCENE SPP TASKS OUT [lobe render flags...]
#   e.g. cluster/submit-slurm.sh scenes/default.toml 4096 16 default.exr --layers variance
# Paths must be visible to every node (a shared file system). LOBE names the binary
# (default: target/release/lobe). Prints the two job ids.
set -euo pipefail
if (($# < 4)); then
    sed -n '2,10p' "$0" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
SCENE=$(realpath "$1")
SPP=$2
OUT=$(realpath -m "$4")
tasks=$3
shift 4
LOBE_ARGS="$*"
LOBE=$(realpath "${LOBE:-target/release/lobe}")
PARTS="${OUT%.exr}.parts"
export SCENE SPP OUT LOBE_ARGS LOBE PARTS
mkdir -p "$PARTS"
array=$(sbatch --parsable --export=ALL --array="0-$((tasks - 1))" "$here/slurm-array.sh")
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" "$here/slurm-merge.sh")
echo "$array $merge"
