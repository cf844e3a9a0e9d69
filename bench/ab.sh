#!/usr/bin/env bash
# Render times of two or more lobe builds on one scene, runs interleaved (A B A B ...) so that
# the machine's drift falls on every build alike; prints each build's min and median of
# lobe's own render time ("in X s", load and BVH build excluded).
#
#   bash bench/ab.sh RUNS SCENE "RENDER ARGS" BUILD...
#   bash bench/ab.sh 8 scenes/bench/cornell.toml "--spp 4 --threads 1" /tmp/lobe-before target/release/lobe
#
# The steps table (docs/steps.md) measures a change this way: the build before it (from
# `git worktree add /tmp/before <rev> && cargo build --release --manifest-path
# /tmp/before/Cargo.toml --target-dir /tmp/before-target`) against the build with it.
set -euo pipefail
if [ $# -lt 4 ]; then
    sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
fi
runs=$1 scene=$2 args=$3
shift 3
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in $(seq "$runs"); do
    for b in $(seq $#); do
        build=${!b}
        # shellcheck disable=SC2086 # the render arguments are meant to split
        line=$("$build" render "$scene" -o "$out/image.exr" $args 2>&1 | grep -o 'in [0-9.]* s' | head -1) || {
            echo "$build did not render $scene" >&2
            exit 1
        }
        echo "${line//[^0-9.]/}" >> "$out/$b"
    done
done
for b in $(seq $#); do
    sort -g "$out/$b" | awk -v name="${!b}" '{ t[NR] = $1 } END {
        median = NR % 2 ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2
        printf "%-40s min %.3f s  median %.3f s  (%d runs)\n", name, t[1], median, NR
    }'
done
