//! Paths of many bounces against an analytic answer, and what `rr_depth` promises.
//!
//! Inside a closed room whose walls are all Lambertian of albedo ρ and all emit Le, the
//! radiance is the same everywhere and in every direction: L = Le + ρ L, so L = Le / (1 − ρ),
//! whatever the room's shape. A camera inside sees L in every pixel; a path tracer that drops
//! or double-counts a bounce's share (roulette's 1/q, MIS between emission and light samples
//! at every bounce, the emitters' one-sidedness) shows it as a bias of the image mean.

use super::{red_mean, red_mean_se, render_film, temp_dir, z_threshold};
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene, parse_defines};

/// A cube of side 2 about the origin, its 12 triangles wound to face inward (lobe's emitters
/// emit along the winding's normal), and its MTL.
fn write_room(dir: &std::path::Path, rho: f32, le: f32) {
    let corner =
        |i: usize| [(i & 1) as f32 * 2.0 - 1.0, (i >> 1 & 1) as f32 * 2.0 - 1.0, (i >> 2 & 1) as f32 * 2.0 - 1.0];
    let mut obj = String::from("mtllib room.mtl\nusemtl wall\n");
    for i in 0..8 {
        let [x, y, z] = corner(i);
        obj += &format!("v {x} {y} {z}\n");
    }
    // Each face's four corners, in order around it.
    let faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    for f in faces {
        for [a, b, c] in [[f[0], f[1], f[2]], [f[0], f[2], f[3]]] {
            let p = [a, b, c].map(|i| glam::Vec3::from_array(corner(i)));
            let inward = (p[1] - p[0]).cross(p[2] - p[0]).dot(-(p[0] + p[1] + p[2])) > 0.0;
            let [a, b, c] = if inward { [a, b, c] } else { [a, c, b] };
            obj += &format!("f {} {} {}\n", a + 1, b + 1, c + 1);
        }
    }
    std::fs::write(dir.join("room.obj"), obj).unwrap();
    std::fs::write(dir.join("room.mtl"), format!("newmtl wall\nKd {rho} {rho} {rho}\nKe {le} {le} {le}\n")).unwrap();
}

const ROOM: &str = r#"
[camera]
position = [0.1, -0.2, 0.3]
look_at = [1.0, 0.4, -0.5]
fov_y = 100.0
[film]
width = 16
height = 16
[render]
spp = 64
max_bounces = 400
[[shapes]]
type = "mesh"
file = "room.obj"
"#;

/// Le / (1 − ρ) at ρ up to 0.9 (a path of ~10 bounces on average, 400 at most: the truncation
/// leaves ρ^401 < 1e-18), with roulette from the 3rd interaction and without it. The z-test's
/// error is the image's own (independent samples), Šidák-corrected over the four renders.
#[test]
fn a_closed_lambert_room_glows_at_le_over_one_minus_rho() {
    let tests = [(0.5, false), (0.5, true), (0.9, false), (0.9, true)];
    let threshold = z_threshold(tests.len());
    for (rho, roulette) in tests {
        let dir = temp_dir(&format!("room-{rho}-{roulette}"));
        let le = 0.25;
        write_room(&dir, rho, le);
        let defines = parse_defines([format!("render.rr_depth={}", if roulette { 3 } else { 1000 })]).unwrap();
        let overrides = Overrides { defines, sampler: Some(SamplerKind::Independent), ..Overrides::default() };
        let scene = Scene::parse(ROOM, &dir.join("room.toml"), &overrides).unwrap_or_else(|e| panic!("{e:#}"));
        let film = render_film(&scene, 2);
        let (mean, se) = (red_mean(&film), red_mean_se(&film));
        let exact = le as f64 / (1.0 - rho as f64);
        let z = (mean - exact) / se;
        eprintln!("ρ = {rho}, roulette {roulette}: {mean:.5} against {exact:.5} (z = {z:.2})");
        assert!(z.abs() <= threshold, "ρ = {rho}, roulette {roulette}: {mean} against {exact}, z = {z:.2}");
    }
}

/// `rr_depth` ≥ `max_bounces` turns roulette off: the image is the one without roulette, bit
/// for bit (roulette used to decide before the path's last segment too, drawing a number and
/// ending paths there).
#[test]
fn rr_depth_at_max_bounces_is_no_roulette() {
    let dir = temp_dir("rr-depth");
    write_room(&dir, 0.7, 0.25);
    let render = |rr_depth: u32| {
        let defines = parse_defines([format!("render.rr_depth={rr_depth}"), "render.max_bounces=5".into()]).unwrap();
        let overrides = Overrides { defines, spp: Some(4), ..Overrides::default() };
        render_film(&Scene::parse(ROOM, &dir.join("room.toml"), &overrides).unwrap(), 2).mean()
    };
    assert!(render(5) == render(1000), "rr_depth = max_bounces changed the image");
    assert!(render(4) != render(1000), "roulette from the 4th interaction left the image as it was");
}
