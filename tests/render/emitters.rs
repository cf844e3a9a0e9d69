//! An emissive OBJ triangle (`Ke`) lights a Lambert floor: the image mean against a cubature of
//! the direct light over the triangle, independent of light sampling and MIS.
//!
//! A camera looks straight down at the floor z = 0 from (0, 0, 0.5), under a triangle of
//! radiance Le that hangs at z = 1, facing down (above the camera, so that it hides no floor). A floor point p gets (ρ/π) ∫ Le cos θp cos θl / r² dA from it;
//! each pixel's expectation is that averaged over the pixel (4 × 4 sub-pixel positions), and
//! the image's mean over the pixels is z-tested against the render's, with the render's own
//! variance (independent samples). `max_bounces = 1`: direct light only.

use super::{red_mean, red_mean_se, render_film, temp_dir, z_threshold};
use glam::{DVec2, DVec3, Vec2, Vec3};
use lobe::quadrature::integrate_2d;
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene};

const SIZE: u32 = 16;
const RHO: f64 = 0.5;
const LE: f64 = 4.0;
/// The triangle, wound so that its normal points down, toward the floor.
const TRIANGLE: [[f32; 3]; 3] = [[-0.6, -0.4, 1.0], [0.2, 0.7, 1.0], [0.5, -0.5, 1.0]];

fn scene_text() -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 0.5]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y = 60.0\n\
         [film]\nwidth = {SIZE}\nheight = {SIZE}\n[render]\nspp = 256\nmax_bounces = 1\n\
         [materials.floor]\ntype = \"lambert\"\nrd = {RHO}\n\
         [[shapes]]\ntype = \"quad\"\ncorner = [-10.0, -10.0, 0.0]\nedge1 = [20.0, 0.0, 0.0]\nedge2 = [0.0, 20.0, 0.0]\nmaterial = \"floor\"\n\
         [[shapes]]\ntype = \"mesh\"\nfile = \"light.obj\"\n"
    )
}

/// (ρ/π) ∫ Le cos θp cos θl / r² dA over the triangle, at floor point `p`, by cubature over
/// the unit square mapped onto the triangle (v0 + s(v1 − v0) + st(v2 − v1), Jacobian 2A·s).
fn floor_radiance(p: DVec3) -> f64 {
    let v = TRIANGLE.map(|c| Vec3::from_array(c).as_dvec3());
    let cross = (v[1] - v[0]).cross(v[2] - v[0]);
    let (two_area, n) = (cross.length(), cross.normalize());
    assert!(n.z < 0.0, "the triangle faces the floor");
    let e = integrate_2d(
        |st: DVec2| {
            let q = v[0] + st.x * (v[1] - v[0]) + st.x * st.y * (v[2] - v[1]);
            let to = q - p;
            let d2 = to.length_squared();
            let wi = to / d2.sqrt();
            let (cos_p, cos_l) = (wi.z, -n.dot(wi));
            DVec3::splat(RHO / std::f64::consts::PI * LE * cos_p * cos_l / d2 * two_area * st.x)
        },
        &[(DVec2::ZERO, DVec2::ONE)],
        1e-7,
        2000,
    );
    e.value.x
}

#[test]
fn an_emissive_obj_triangle_lights_as_its_quadrature_says() {
    let dir = temp_dir("emitter");
    let [a, b, c] = TRIANGLE;
    let obj = format!(
        "mtllib light.mtl\nusemtl lamp\nv {} {} {}\nv {} {} {}\nv {} {} {}\nf 1 2 3\n",
        a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]
    );
    std::fs::write(dir.join("light.obj"), obj).unwrap();
    std::fs::write(dir.join("light.mtl"), format!("newmtl lamp\nKd 0 0 0\nKe {LE} {LE} {LE}\n")).unwrap();
    let overrides = Overrides { sampler: Some(SamplerKind::Independent), ..Overrides::default() };
    let s = Scene::parse(&scene_text(), &dir.join("s.toml"), &overrides).unwrap_or_else(|e| panic!("{e:#}"));
    let film = render_film(&s, 2);
    // The expectation: each pixel's sub-pixel positions projected onto the floor.
    let mut exact = 0.0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            for k in 0..16 {
                let f = Vec2::new(x as f32 + ((k % 4) as f32 + 0.5) / 4.0, y as f32 + ((k / 4) as f32 + 0.5) / 4.0);
                let d = s.camera.direction(f, SIZE, SIZE).as_dvec3();
                // The camera is 0.5 above the floor.
                let t = 0.5 / -d.z;
                let p = DVec3::new(t * d.x, t * d.y, 0.0);
                exact += floor_radiance(p) / (16.0 * (SIZE * SIZE) as f64);
            }
        }
    }
    let (mean, se) = (red_mean(&film), red_mean_se(&film));
    let z = (mean - exact) / se;
    eprintln!("emissive triangle: image mean {mean:.6} against {exact:.6} (z = {z:.2})");
    assert!(z.abs() <= z_threshold(1), "image mean {mean} against {exact}: z = {z:.2}");
}
