//! The shading-normal policy (src/shading.rs): no light leaks through a surface whatever its
//! shading normals say, and no black fringe where interpolated normals bend past the
//! silhouette.

use super::render_film;
use lobe::scene::Scene;

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A floor quad made of two triangles whose vertex normals lean 80° sideways, lit only from
/// below by a light facing up at it, seen from above: it must stay black. Then the same
/// floor lit from above must be lit everywhere (no black fringes from the tilted normals).
#[test]
fn tilted_shading_normals_neither_leak_nor_blacken() {
    let dir = std::env::temp_dir().join(format!("lobe-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lean = (80f32.to_radians().sin(), 80f32.to_radians().cos());
    write(
        &dir,
        "floor.obj",
        &format!(
            "v -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nvn {0} {1} 0\nvn -{0} {1} 0\nvn 0 {1} {0}\nvn 0 {1} -{0}\nf 1//1 3//3 2//2\nf 1//1 4//4 3//3\n",
            lean.0, lean.1
        ),
    );
    let scene_text = |light_y: f32, edge2: &str| {
        format!(
            r#"
[camera]
position = [0.0, 4.0, 0.01]
look_at = [0.0, 0.0, 0.0]
fov_y = 40.0
[film]
width = 16
height = 16
[render]
spp = 16
max_bounces = 2
[materials.m]
type = "lambert"
rd = 0.8
[[shapes]]
type = "mesh"
file = "floor.obj"
material = "m"
[[lights]]
type = "quad"
corner = [-3.0, {light_y}, -3.0]
edge1 = [6.0, 0.0, 0.0]
edge2 = {edge2}
radiance = 5.0
"#
        )
    };
    let below = write(&dir, "below.toml", &scene_text(-1.0, "[0.0, 0.0, 6.0]"));
    let film = render_film(&Scene::load(&below, &[]).unwrap(), 2);
    assert!(film.mean().iter().all(|p| *p == glam::Vec3::ZERO), "light leaked through the floor");
    let above = write(&dir, "above.toml", &scene_text(2.0, "[0.0, 0.0, 6.0]").replace("edge1 = [6.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, 6.0]", "edge1 = [0.0, 0.0, 6.0]\nedge2 = [6.0, 0.0, 0.0]"));
    let film = render_film(&Scene::load(&above, &[]).unwrap(), 2);
    let on_floor = film.depth().iter().filter(|d| **d > 0.0).count();
    let lit = film.mean().iter().zip(film.depth()).filter(|(p, d)| *d > 0.0 && p.x > 0.05).count();
    assert!(on_floor > 100 && lit == on_floor, "{lit} of {on_floor} floor pixels lit");
}
