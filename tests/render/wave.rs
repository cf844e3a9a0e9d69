//! The renderer advances a tile's paths together, a stage at a time (`lobe::wave`); each path
//! must come out as the one-path loop (`integrator::trace`, the specification) traces it, to
//! the bit: the same numbers drawn, the same rays, the same sums. Checked on scenes that
//! reach every branch of an interaction: analytic shapes under glossy and brushed lobes and
//! a sky (the default scene), a closed room of triangles with no environment, a mesh on a
//! ground of two triangles under a sky, roulette and clamping, a textured mesh lit by an
//! environment map, and a mesh with vertex normals under an emitting OBJ triangle and a quad
//! light, with roulette, and brushed lobes by every tangent rule (the interactions the wave
//! takes eight at a time, `lobe::batch`, reach each of their branches there).

use super::temp_dir;
use lobe::film::{AovSums, PixelSums};
use lobe::integrator::camera_sample;
use lobe::render::{Options, render};
use lobe::scene::{Overrides, Scene, parse_defines};
use std::path::Path;

/// Every pixel's sums and ray count, by `integrator::camera_sample` per sample.
fn traced(scene: &Scene) -> (Vec<PixelSums>, Vec<AovSums>, u64) {
    let s = &scene.settings;
    let (mut sums, mut aovs, mut rays) = (Vec::new(), Vec::new(), 0);
    for y in 0..s.height {
        for x in 0..s.width {
            let (mut sum, mut aov) = (PixelSums::default(), AovSums::default());
            for k in 0..s.spp {
                let p = camera_sample(scene, &scene.accel, x, y, k);
                rays += p.rays as u64;
                assert!(p.radiance.is_finite());
                sum += PixelSums::of(p.radiance);
                aov += AovSums::of(p.albedo, p.normal, p.depth);
            }
            sums.push(sum);
            aovs.push(aov);
        }
    }
    (sums, aovs, rays)
}

fn assert_wave_is_trace(name: &str, scene: &Scene) {
    let film = render(scene, Options { aovs: true, ..Default::default() }, &|_| ()).unwrap().film;
    let (sums, aovs, rays) = traced(scene);
    assert_eq!(film.rays, rays, "{name}: rays");
    assert!(film.sums() == sums.as_slice(), "{name}: radiance sums differ");
    assert!(film.aov_sums() == aovs.as_slice(), "{name}: AOV sums differ");
}

/// A textured quad (`map_Kd`) seen at a slant, beside a glossy sphere, lit by a quad light
/// and an environment map that takes light samples.
fn textured_scene_in_an_environment_map() -> Scene {
    let dir = temp_dir("wave-textured");
    image::RgbImage::from_fn(4, 4, |x, y| image::Rgb([40 + 50 * x as u8, 200 - 40 * y as u8, 90]))
        .save(dir.join("tex.png"))
        .unwrap();
    std::fs::write(dir.join("quad.obj"), "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n").unwrap();
    std::fs::write(dir.join("quad.mtl"), "newmtl t\nKd 0.5 0.5 0.5\nmap_Kd tex.png\n").unwrap();
    exr::prelude::write_rgb_file(dir.join("sky.exr"), 8, 4, |x, y| (0.2 + 0.1 * x as f32, 0.3, 0.1 + 0.4 * y as f32))
        .unwrap();
    let text = r#"
[camera]
position = [0.5, 0.8, 2.5]
look_at = [0.0, 0.0, 0.0]
fov_y = 60.0
[film]
width = 20
height = 20
[render]
spp = 3
[environment]
map = "sky.exr"
[materials.metal]
type = "ashikhmin-shirley"
rs = 0.7
rd = [0.2, 0.1, 0.1]
nu = 50.0
nv = 5.0
[[shapes]]
type = "mesh"
file = "quad.obj"
[[shapes]]
type = "sphere"
center = [0.3, 0.2, 0.4]
radius = 0.3
material = "metal"
[[lights]]
type = "quad"
corner = [-0.5, 2.0, -0.5]
edge1 = [1.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 1.0]
radiance = [4.0, 4.0, 4.0]
"#;
    Scene::parse(text, &dir.join("s.toml"), &Overrides::default()).unwrap_or_else(|e| panic!("{e:#}"))
}

#[test]
fn the_wave_renders_what_the_one_path_loop_traces() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (file, defines) in [
        ("scenes/default.toml", &[][..]),
        ("scenes/bench/cornell-closed.toml", &[][..]),
        ("scenes/bench/bunny-ground.toml", &[][..]),
        ("scenes/default.toml", &["render.rr_depth=1", "render.clamp=0.5", "render.max_bounces=5"][..]),
        // The bench's glossy variants: a brushed metal, and a coated one, on triangles.
        (
            "scenes/bench/bunny-ground.toml",
            &[
                "materials.object.type=\"ashikhmin-shirley\"",
                "materials.object.rs=0.8",
                "materials.object.nu=100.0",
                "materials.object.nv=10.0",
                "materials.object.rd=0.0",
            ][..],
        ),
        (
            "scenes/bench/cornell-closed.toml",
            &[
                "materials.object.type=\"ashikhmin-shirley\"",
                "materials.object.rs=0.8",
                "materials.object.nu=100.0",
                "materials.object.nv=10.0",
                "materials.object.rd=0.3",
            ][..],
        ),
        // A strategy the batches leave to the one-path code.
        ("scenes/default.toml", &["render.sampling=\"lobe\""][..]),
    ] {
        // 21 × 19: a full 16 × 16 tile and partial ones beside it, of 5 × 16, 16 × 3 and
        // 5 × 3 pixels: whole groups of `LANES` camera paths and the pixels left over.
        let overrides = Overrides {
            width: Some(21),
            height: Some(19),
            spp: Some(3),
            ..Overrides::defines(parse_defines(defines.iter().copied()).unwrap())
        };
        let scene = Scene::load(&root.join(file), &overrides).unwrap();
        assert_wave_is_trace(&format!("{file} {defines:?}"), &scene);
    }
    assert_wave_is_trace("textured quad under an environment map", &textured_scene_in_an_environment_map());
    assert_wave_is_trace("smooth mesh under a triangle and a quad light", &smooth_mesh_under_two_lights());
    assert_wave_is_trace("brushed quads and meshes by every tangent rule", &brushed_by_every_tangent_rule());
}

/// Brushed Ashikhmin–Shirley surfaces of every tangent rule: quads along a direction, one
/// turned by a tangent rotation, a coated one; a mesh with texture coordinates brushed along
/// them (`tangent = "uv"`, which the batches leave to the one-path code) and the same mesh
/// brushed around an axis; an isotropic metal sphere; under a quad light and a sky.
fn brushed_by_every_tangent_rule() -> Scene {
    let dir = temp_dir("wave-brushed");
    std::fs::write(
        dir.join("roof.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 1 0.6 1\nv -1 0.6 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    )
    .unwrap();
    let text = r#"
[camera]
position = [0.4, 2.2, 3.4]
look_at = [0.0, 0.2, 0.0]
fov_y = 60.0
[film]
width = 20
height = 20
[render]
spp = 3
[environment]
radiance = 0.2
[materials.brushed]
type = "ashikhmin-shirley"
rs = 0.8
nu = 5.0
nv = 200.0
[materials.coated]
type = "ashikhmin-shirley"
rs = 0.05
rd = [0.6, 0.3, 0.2]
nu = 300.0
nv = 20.0
[materials.mirror]
type = "ashikhmin-shirley"
rs = 0.9
nu = 50.0
nv = 50.0
[[shapes]]
type = "quad"
corner = [-2.0, 0.0, 2.0]
edge1 = [4.0, 0.0, 0.0]
edge2 = [0.0, 0.0, -4.0]
material = "brushed"
tangent = { along = [1.0, 0.0, 1.0] }
tangent_rotation = 30.0
[[shapes]]
type = "quad"
corner = [-2.0, 0.0, -2.0]
edge1 = [4.0, 0.0, 0.0]
edge2 = [0.0, 2.0, 0.0]
material = "coated"
[[shapes]]
type = "mesh"
file = "roof.obj"
translate = [-0.9, 0.1, 0.0]
scale = 0.5
material = "brushed"
tangent = "uv"
[[shapes]]
type = "mesh"
file = "roof.obj"
translate = [0.9, 0.1, 0.0]
scale = 0.5
material = "coated"
tangent = { around = [0.0, 1.0, 0.0] }
tangent_rotation = -50.0
[[shapes]]
type = "sphere"
center = [0.0, 0.4, 0.6]
radius = 0.35
material = "mirror"
[[lights]]
type = "quad"
corner = [-0.5, 2.5, -0.5]
edge1 = [1.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 1.0]
radiance = [5.0, 5.0, 5.0]
"#;
    Scene::parse(text, &dir.join("s.toml"), &Overrides::default()).unwrap_or_else(|e| panic!("{e:#}"))
}

/// A tent of four Lambert triangles with vertex normals, bent so that some shading normals
/// face away from rays, on a floor of two, lit by an emitting OBJ triangle (`Ke`) and a quad
/// light, with roulette from the first interaction on.
fn smooth_mesh_under_two_lights() -> Scene {
    let dir = temp_dir("wave-smooth");
    std::fs::write(
        dir.join("tent.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 0.8 0\n\
         vn -0.9 0.3 -0.3\nvn 0.9 0.3 -0.3\nvn 0.3 0.3 0.9\nvn -0.3 -0.2 0.9\nvn 0 1 0\n\
         f 1//1 2//2 5//5\nf 2//2 3//3 5//5\nf 3//3 4//4 5//5\nf 4//4 1//1 5//5\n",
    )
    .unwrap();
    std::fs::write(dir.join("floor.obj"), "v -3 0 -3\nv 3 0 -3\nv 3 0 3\nv -3 0 3\nf 1 3 2\nf 1 4 3\n").unwrap();
    std::fs::write(
        dir.join("light.obj"),
        "mtllib light.mtl\nusemtl glow\nv -0.5 2 0.5\nv 0.5 2 0.5\nv 0 2 -0.5\nf 1 3 2\n",
    )
    .unwrap();
    std::fs::write(dir.join("light.mtl"), "newmtl glow\nKd 0 0 0\nKe 6 5 4\n").unwrap();
    let text = r#"
[camera]
position = [0.3, 1.6, 3.0]
look_at = [0.0, 0.3, 0.0]
fov_y = 60.0
[film]
width = 20
height = 20
[render]
spp = 3
rr_depth = 1
[materials.white]
type = "lambert"
rd = [0.7, 0.6, 0.5]
[[shapes]]
type = "mesh"
file = "tent.obj"
material = "white"
[[shapes]]
type = "mesh"
file = "floor.obj"
material = "white"
[[shapes]]
type = "mesh"
file = "light.obj"
[[lights]]
type = "quad"
corner = [1.0, 1.5, -1.0]
edge1 = [0.5, 0.0, 0.0]
edge2 = [0.0, 0.0, 0.5]
radiance = [3.0, 3.0, 3.0]
"#;
    Scene::parse(text, &dir.join("s.toml"), &Overrides::default()).unwrap_or_else(|e| panic!("{e:#}"))
}
