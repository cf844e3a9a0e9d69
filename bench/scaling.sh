#!/usr/bin/env bash
# Whether lobe's 2-thread scaling is lobe's or the host's: per round, one 1-thread render alone,
# two 1-thread renders as separate processes at once (which share no code, data or lock, so
# what they lose is the machine's), and one 2-thread render; prints both efficiencies.
#
#   bash bench/scaling.sh [SCENE] [SPP] [ROUNDS]      # default: scenes/bench/cornell.toml 16 5
#   LOBE=/tmp/other/lobe bash bench/scaling.sh        # another build
#
# pair = alone / the slower of the pair; threads = alone / (2 × the 2-thread render's time);
# busy = the share of the 2-thread render's thread time spent on tiles (lobe's own loss is 1 − busy).
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-scenes/bench/cornell.toml} spp=${2:-16} rounds=${3:-5}
lobe=${LOBE:-target/release/lobe}
[ -n "${LOBE:-}" ] || cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
render() {
    "$lobe" render "$scene" -o "$out/$1.exr" --threads "$2" --spp "$spp" 2>&1
}
# The render time in a render's summary line, read from standard input.
seconds_in() {
    grep -o 'in [0-9.]* s' | head -1 | tr -dc '0-9.'
}
seconds() {
    render "$@" | seconds_in
}
for _ in $(seq "$rounds"); do
    alone=$(seconds alone 1)
    seconds first 1 > "$out/first" &
    second=$(seconds second 1)
    wait
    first=$(cat "$out/first")
    line=$(render threads 2)
    threads=$(echo "$line" | seconds_in)
    busy=$(echo "$line" | grep -o '[0-9.]* % busy' | head -1 | tr -dc '0-9.')
    echo "$alone $first $second $threads $busy" | awk '{
        slower = $2 > $3 ? $2 : $3
        printf "1 thread alone %6.2f s | two at once %6.2f %6.2f s: pair %5.1f %% | 2 threads %6.2f s: threads %5.1f %%, busy %5.1f %%\n",
            $1, $2, $3, 100 * $1 / slower, $4, 100 * $1 / (2 * $4), $5
    }'
done
