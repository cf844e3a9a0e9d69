//! The shading-normal policy (src/shading.rs): no light leaks through a surface whatever its
//! shading normals say, and no black fringe where interpolated normals bend past the
//! silhouette.

use super::{render_film, temp_dir};
use lobe::scene::Scene;

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A 4×4 film looking down −z from z = 5 at the origin.
const FRONT_VIEW: &str =
    "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 30.0\n[film]\nwidth = 4\nheight = 4\n";

/// A floor quad made of two triangles whose vertex normals lean 80° sideways, lit only from
/// below by a light facing up at it, seen from above: it must stay black. Then the same
/// floor lit from above must be lit everywhere (no black fringes from the tilted normals).
#[test]
fn tilted_shading_normals_neither_leak_nor_blacken() {
    let dir = temp_dir("policy");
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
    let film = render_film(&Scene::load(&below, &lobe::scene::Overrides::default()).unwrap(), 2);
    assert!(film.mean().iter().all(|p| *p == glam::Vec3::ZERO), "light leaked through the floor");
    let above = write(
        &dir,
        "above.toml",
        &scene_text(2.0, "[0.0, 0.0, 6.0]").replace(
            "edge1 = [6.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, 6.0]",
            "edge1 = [0.0, 0.0, 6.0]\nedge2 = [6.0, 0.0, 0.0]",
        ),
    );
    let options = lobe::render::Options { threads: Some(2), aovs: true, ..Default::default() };
    let film =
        lobe::render::render(&Scene::load(&above, &lobe::scene::Overrides::default()).unwrap(), options, &|_| ())
            .unwrap()
            .film;
    let on_floor = film.depth().iter().filter(|d| **d > 0.0).count();
    let lit = film.mean().iter().zip(film.depth()).filter(|(p, d)| *d > 0.0 && p.x > 0.05).count();
    assert!(on_floor > 100 && lit == on_floor, "{lit} of {on_floor} floor pixels lit");
}

/// Tangent rules: spheres circle their axis (u = axis × n), quads follow edge1, meshes with
/// UVs follow dP/du; every frame is orthonormal, including at a sphere's pole where axis × n
/// vanishes; isotropic materials skip the tangent altogether.
#[test]
fn tangent_rules_lay_u_where_documented() {
    let dir = temp_dir("tangent");
    // A unit square in the z = 0 plane whose u texture coordinate runs along +y.
    write(
        &dir,
        "uv.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 0 1\nvt 1 1\nvt 1 0\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    );
    let text = FRONT_VIEW.to_owned()
        + r#"
[materials.brushed]
type = "ashikhmin-shirley"
rs = 0.9
nu = 10.0
nv = 100.0
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "brushed"
[[shapes]]
type = "quad"
corner = [5.0, 0.0, 0.0]
edge1 = [0.0, 0.0, 2.0]
edge2 = [2.0, 0.0, 0.0]
material = "brushed"
[[shapes]]
type = "mesh"
file = "uv.obj"
material = "brushed"
translate = [10.0, 0.0, 0.0]
"#;
    let s = Scene::parse(&text, &dir.join("t.toml"), &lobe::scene::Overrides::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    // Ray origins in the file's coordinates, taken to the camera-relative ones the scene is in.
    let shade_at = |o: glam::Vec3, d: glam::Vec3| {
        let o = o - s.origin.as_vec3();
        let isect = s.accel.intersect(o, d, f32::INFINITY).expect("a hit");
        let hit = s.accel.hit(&isect, o, d);
        s.shade(&isect, hit, d, &mut None).frame
    };
    use glam::Vec3;
    let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-4;
    // Sphere, seen head-on at its equator point (0, 0, 1): u = y × z = x.
    let f = shade_at(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
    assert!(close(f.u, Vec3::X) && close(f.n, Vec3::Z), "{f:?}");
    // At the pole axis × n vanishes: still an orthonormal frame about n = +y.
    let f = shade_at(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y);
    assert!(close(f.n, Vec3::Y) && f.u.dot(f.n).abs() < 1e-5 && (f.u.length() - 1.0).abs() < 1e-5, "{f:?}");
    // Quad from above: u along edge1 = +z.
    let f = shade_at(Vec3::new(6.0, 3.0, 1.0), -Vec3::Y);
    assert!(close(f.u, Vec3::Z), "{f:?}");
    // Mesh from the front: dP/du runs along +y.
    let f = shade_at(Vec3::new(10.5, 0.5, 3.0), -Vec3::Z);
    assert!(close(f.u, Vec3::Y), "{f:?}");
    // The same sphere with an isotropic lobe gets a frame without consulting the tangent.
    let iso =
        Scene::parse(&text.replace("nv = 100.0", "nv = 10.0"), &dir.join("t.toml"), &lobe::scene::Overrides::default())
            .unwrap();
    let isect = iso.accel.intersect(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, f32::INFINITY).unwrap();
    let hit = iso.accel.hit(&isect, Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
    assert_eq!(iso.shade(&isect, hit, -Vec3::Z, &mut None).frame, lobe::shading::Frame::from_normal(hit.ng));
}

/// Interpolated normals follow their vertices wherever the loader stores them: two instances
/// of one mesh (the second's vertices after the first's in the shared positions, each mesh
/// reordered along a space-filling curve) shade a hit with the barycentric blend of the very
/// normals the OBJ gave its triangle's vertices.
#[test]
fn vertex_normals_follow_their_vertices_in_every_mesh() {
    use glam::Vec3;
    let dir = temp_dir("normals");
    // The unit square in z = 0, four distinct normals, listed in an order the curve changes.
    let normals =
        [Vec3::new(0.3, 0.0, 1.0), Vec3::new(0.0, -0.4, 1.0), Vec3::new(-0.2, 0.5, 1.0), Vec3::new(0.1, 0.1, 1.0)]
            .map(Vec3::normalize);
    let vn: String = normals.iter().map(|n| format!("vn {} {} {}\n", n.x, n.y, n.z)).collect();
    write(&dir, "n.obj", &format!("v 1 1 0\nv 0 0 0\nv 0 1 0\nv 1 0 0\n{vn}f 2//2 4//4 1//1\nf 2//2 1//1 3//3\n"));
    let text = FRONT_VIEW.to_owned()
        + r#"
[materials.white]
type = "lambert"
rd = 0.5
[[shapes]]
type = "mesh"
file = "n.obj"
material = "white"
[[shapes]]
type = "mesh"
file = "n.obj"
material = "white"
translate = [3.0, 0.0, 0.0]
"#;
    let s = Scene::parse(&text, &dir.join("t.toml"), &lobe::scene::Overrides::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    for x0 in [0.0, 3.0] {
        // (0.9, 0.1) on the first triangle (vertices 2, 4, 1: (0,0), (1,0), (1,1)) has
        // barycentrics 0.1, 0.8, 0.1.
        let (o, d) = (Vec3::new(x0 + 0.9, 0.1, 2.0), -Vec3::Z);
        let isect = s.accel.intersect(o, d, f32::INFINITY).expect("a hit");
        let hit = s.accel.hit(&isect, o, d);
        let expected = (0.1 * normals[1] + 0.8 * normals[3] + 0.1 * normals[0]).normalize();
        let n = s.shade(&isect, hit, d, &mut None).frame.n;
        assert!((n - expected).length() < 1e-5, "mesh at x = {x0}: {n} against {expected}");
    }
}

/// The AOV layers hold what the first hit saw, averaged over a pixel's samples: a wall of
/// Rd = (0.2, 0.4, 0.6) facing the camera 4 away gives that albedo, the normal +z and a depth
/// from 4 (the centre) to 4/cos of the corner ray's angle (~7.1° here: 4.031).
#[test]
fn the_aov_layers_hold_the_first_hit() {
    let text = r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 10.0
[film]
width = 8
height = 8
[render]
spp = 6
[environment]
radiance = 1.0
[materials.wall]
type = "lambert"
rd = [0.2, 0.4, 0.6]
[[shapes]]
type = "quad"
corner = [-5.0, -5.0, 0.0]
edge1 = [10.0, 0.0, 0.0]
edge2 = [0.0, 10.0, 0.0]
material = "wall"
"#;
    let options = lobe::render::Options { threads: Some(2), aovs: true, ..Default::default() };
    let film = lobe::render::render(&super::scene(text), options, &|_| ()).unwrap().film;
    assert!(film.has_aovs());
    let albedo = glam::Vec3::new(0.2, 0.4, 0.6);
    for ((a, n), d) in film.albedo().iter().zip(film.normal()).zip(film.depth()) {
        assert!((*a - albedo).abs().max_element() < 1e-6, "albedo {a}");
        assert!((n - glam::Vec3::Z).abs().max_element() < 1e-6, "normal {n}");
        assert!((4.0..4.032).contains(&d), "depth {d}");
    }
    // Every sample traces its camera ray and, 8 bounces at most, two rays a bounce.
    let samples = 64 * 6;
    assert!((samples..=samples * 18).contains(&film.rays), "{} rays", film.rays);
}
