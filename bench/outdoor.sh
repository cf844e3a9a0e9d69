#!/usr/bin/env bash
# Writes two scenes unlike the bench scenes, for timing what they do not exercise: the
# Stanford bunny on a textured ground of two OBJ triangles (`map_Kd`), in outdoor.toml lit by
# an environment map alone (no area light), so that every light sample is the map's, and in
# textured.toml by bunny-ground's quad light and constant sky. The map is lobe's own render
# of the default scene at 64 × 32; the texture, a chart from docs/accuracy/. Prints the two
# scenes' paths.
#
#   bash bench/outdoor.sh [DIR] [LOBE]     # default DIR target/outdoor, LOBE target/release/lobe
#   bash bench/ab.sh 8 target/outdoor/outdoor.toml "--spp 4 --threads 1" OLD NEW
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$root/target/outdoor}
lobe=${2:-$root/target/release/lobe}
mkdir -p "$dir"
if [ ! -f "$dir/sky.exr" ]; then
    "$lobe" render "$root/scenes/default.toml" -o "$dir/sky.exr" --width 64 --height 32 --spp 16 >/dev/null 2>&1
fi
cp "$root/docs/accuracy/fig1/converge.png" "$dir/ground.png"
cat > "$dir/ground.mtl" <<'MTL'
newmtl ground
Kd 0.5 0.5 0.5
map_Kd ground.png
MTL
cat > "$dir/ground.obj" <<'OBJ'
# A ground of two triangles, 16 x 16 at y = 0, facing up, its texture twice across.
mtllib ground.mtl
v -8 0 8
v 8 0 8
v 8 0 -8
v -8 0 -8
vt 0 0
vt 2 0
vt 2 2
vt 0 2
usemtl ground
f 1/1 2/2 3/3
f 1/1 3/3 4/4
OBJ
cat > "$dir/outdoor.toml" <<TOML
# Written by bench/outdoor.sh: the bench bunny on a textured ground under an environment map.
[camera]
position = [0.0, 1.2, 3.2]
look_at = [0.0, 0.45, 0.0]
fov_y = 30.0

[film]
width = 512
height = 512

[render]
spp = 64
max_bounces = 7
rr_depth = 1000

[environment]
map = "sky.exr"
radiance = 2.0

[materials.object]
type = "lambert"
rd = [0.7, 0.5, 0.3]

[[shapes]]
type = "mesh"
file = "ground.obj"

[[shapes]]
type = "mesh"
file = "$root/scenes/bunny.obj"
scale = 0.1
material = "object"
TOML
sed -e 's/^map = "sky.exr"$//' -e 's/^radiance = 2.0$/radiance = 0.1/' -e 's/under an environment map/under a quad light and a dim sky/' "$dir/outdoor.toml" > "$dir/textured.toml"
cat >> "$dir/textured.toml" <<'TOML'

[[lights]]
type = "quad"
corner = [-1.0, 4.0, -1.0]   # facing down
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 2.0]
radiance = [10.0, 10.0, 10.0]
TOML
echo "$dir/outdoor.toml"
echo "$dir/textured.toml"
