#!/usr/bin/env bash
# Regenerates docs/accuracy/: `lobe converge` on every stored reference, every strategy,
# and a table of efficiencies (docs/accuracy/efficiency.csv); then the default strategy with
# each sampler: independent, Sobol and multijitter (docs/accuracy/samplers/, samplers.csv).
# About 10 minutes on 2 cores.
# Usage: bash docs/accuracy.sh   (from the repository root)
set -euo pipefail
cargo build --release --quiet
lobe=target/release/lobe
out=docs/accuracy
strategies=cosine,lobe,mis-half,mis-fresnel,mis-albedo,mis
spp=4,16,64,256,1024
samplers=independent
sub=
run() { # name scene [overrides...]
  local name=$1 scene=$2; shift 2
  local defs=()
  for d in "$@"; do defs+=(-D "$d"); done
  "$lobe" converge "$scene" --reference "reference/$name.exr" --strategies "$strategies" --samplers "$samplers" \
    --spp "$spp" -o "$out/$sub$name" "${defs[@]}" | tail -n +2 | sed "s/^/$name,/"
}
all() {
  run fig1 scenes/fig1.toml
  run fig2 scenes/fig2.toml
  run fig3-near-normal scenes/fig3.toml
  run fig3-45 scenes/fig3.toml "camera.position=[0.0, 5.0, 5.0]"
  run fig3-grazing scenes/fig3.toml "camera.position=[0.0, 0.9, 9.0]"
  run fig4 scenes/fig4.toml
  run fig6 scenes/fig6.toml
  run furnace scenes/test/furnace.toml
  run direct scenes/test/direct.toml
}
{ echo "reference,strategy,efficiency_at_1024_spp"; all; } > "$out/efficiency.csv"
cat "$out/efficiency.csv"
strategies=mis samplers=independent,sobol,multijitter sub=samplers/
{ echo "reference,strategy_and_sampler,efficiency_at_1024_spp"; all; } > "$out/samplers.csv"
cat "$out/samplers.csv"
