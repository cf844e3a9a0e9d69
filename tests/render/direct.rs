//! Direct lighting: a sphere under one quad light, `max_bounces = 1`, no environment. Each
//! pixel's expectation is ∫_light f(wo, wi) cos θi L cos θl / d² dA, computed here by the
//! library's adaptive cubature over the light (independent of light sampling and MIS) at
//! 2×2 sub-pixel positions. Checked per pixel and over the image as in the furnace test.

use super::{render_film, scene, z_threshold};
use glam::{DVec2, DVec3, Vec2, Vec3};
use lobe::geometry::Primitive;
use lobe::quadrature::integrate_2d;
use lobe::scene::Scene;

const SIZE: u32 = 24;
const SPP: u32 = 256;

fn direct_scene(material: &str) -> String {
    format!(
        r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 32.0
[film]
width = {SIZE}
height = {SIZE}
[render]
spp = {SPP}
max_bounces = 1
seed = 3
[materials.m]
{material}
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
[[lights]]
type = "quad"
corner = [-1.0, 2.5, 0.5]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 0.5, 1.5]
radiance = 5.0
"#
    )
}

/// The light's contribution at one camera ray, or None where the ray misses the sphere.
fn radiance_at(s: &Scene, d: Vec3) -> Option<f64> {
    // The unit sphere is at the file's origin, `s.origin` away from the camera's.
    let (o, oc) = (s.camera.position, s.camera.position + s.origin.as_vec3());
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - 1.0);
    if disc < 0.0 {
        return None;
    }
    let p = o + (-b - disc.sqrt()) * d;
    let isect = s.accel.intersect(o, d, f32::INFINITY).expect("the ray meets the sphere");
    assert!(matches!(s.accel.primitive(isect.primitive), Primitive::Sphere { .. }));
    let mut textured = None;
    let sp = s.shade(&isect, s.accel.hit(&isect, o, d), d, &mut textured);
    let wo = sp.frame.to_local(-d);
    let Primitive::Quad { corner, edge1, edge2 } =
        s.accel.primitives().find(|p| matches!(p, Primitive::Quad { .. })).unwrap()
    else {
        unreachable!()
    };
    let n_light = edge1.cross(edge2);
    let area = n_light.length() as f64;
    let n_light = n_light.normalize();
    let e = integrate_2d(
        |st: DVec2| {
            let q = corner + st.x as f32 * edge1 + st.y as f32 * edge2;
            let to = q - p;
            let d2 = to.length_squared();
            let wi = to / d2.sqrt();
            let cos_l = -n_light.dot(wi);
            if cos_l <= 0.0 || wi.dot(sp.ng) <= 0.0 {
                return DVec3::ZERO;
            }
            let wl = sp.frame.to_local(wi);
            (sp.material.f(wo, wl) * (5.0 * wl.z.max(0.0) * cos_l / d2)).as_dvec3() * area
        },
        &[(DVec2::ZERO, DVec2::ONE)],
        1e-5,
        400,
    );
    Some(e.value.x)
}

fn covered(s: &Scene, x: u32, y: u32) -> bool {
    (0..256).all(|k| {
        let film = Vec2::new(x as f32 + ((k % 16) as f32 + 0.5) / 16.0, y as f32 + ((k / 16) as f32 + 0.5) / 16.0);
        let d = s.camera.direction(film, SIZE, SIZE);
        let oc = s.camera.position + s.origin.as_vec3();
        oc.dot(d).powi(2) - (oc.length_squared() - 1.0) >= 0.0
    })
}

fn check(material: &str) {
    let s = scene(&direct_scene(material));
    let film = render_film(&s, 2);
    let (mean, variance) = (film.mean(), film.variance());
    let z_max = z_threshold((SIZE * SIZE) as usize);
    let (mut bias, mut var_sum, mut failed, mut lit) = (0.0, 0.0, 0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            let subpixels: Vec<Option<f64>> = (0..4)
                .map(|k| {
                    let film =
                        Vec2::new(x as f32 + 0.25 + 0.5 * (k % 2) as f32, y as f32 + 0.25 + 0.5 * (k / 2) as f32);
                    radiance_at(&s, s.camera.direction(film, SIZE, SIZE))
                })
                .collect();
            // Only pixels wholly on the sphere (all of 16×16 sub-pixel rays hit it): at the
            // silhouette a 2×2 rule misjudges coverage.
            let Some(values) = subpixels.into_iter().collect::<Option<Vec<f64>>>() else { continue };
            if !covered(&s, x, y) {
                continue;
            }
            let e = values.iter().sum::<f64>() / 4.0;
            lit += (e > 0.0) as usize;
            // Floor: the 2×2 rule's error on smooth shading (0.2 %), and 1e-4 absolute for
            // terminator pixels, where the few samples that would see the light's sliver may
            // all miss it and report zero variance.
            let se = ((variance[i].x as f64) / SPP as f64).sqrt().max(2e-3 * e).max(1e-4);
            let z = (mean[i].x as f64 - e) / se;
            failed += (z.abs() > z_max) as usize;
            bias += mean[i].x as f64 - e;
            var_sum += variance[i].x as f64 / SPP as f64;
        }
    }
    assert!(lit > 100, "{lit}");
    assert_eq!(failed, 0, "{failed} pixels failed at |z| > {z_max:.2} ({material})");
    let z_bias = bias / var_sum.sqrt();
    assert!(z_bias.abs() < 4.0, "mean bias z = {z_bias:.2} ({material})");
}

#[test]
fn direct_lighting_matches_a_quadrature_over_the_light() {
    check("type = \"lambert\"\nrd = 0.8");
    check("type = \"ashikhmin-shirley\"\nrs = 0.05\nrd = 0.8\nnu = 50.0\nnv = 50.0");
    check("type = \"ashikhmin-shirley\"\nrs = 0.9\nnu = 20.0\nnv = 200.0");
}

/// A shadow ray from a surface with large coordinates (so a large lift off it) to a light in
/// plain view must reach the light. It once kept the direction from the unlifted point and
/// hit the light itself short of its end: 41 % of the light samples on a 16 m ground quad
/// came back shadowed, and the peers' renders of the bench scenes showed it.
#[test]
fn shadow_rays_from_large_surfaces_reach_the_light() {
    for size in [16.0f32, 1000.0] {
        let s = scene(&format!(
            r#"
[camera]
position = [0.0, 1.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 40.0
[film]
width = 8
height = 8
[materials.m]
type = "lambert"
rd = 0.5
[[shapes]]
type = "quad"
corner = [{lo}, 0.0, {hi}]
edge1 = [{size}, 0.0, 0.0]
edge2 = [0.0, 0.0, -{size}]
material = "m"
[[lights]]
type = "quad"
corner = [-1.0, 4.0, -1.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 2.0]
radiance = 10.0
"#,
            lo = -size / 2.0,
            hi = size / 2.0
        ));
        let ground =
            s.accel.primitives().position(|p| matches!(p, Primitive::Quad { edge1, .. } if edge1.x == size)).unwrap();
        let mut sampler = lobe::sampler::Sampler::new(lobe::sampler::SamplerKind::Independent, 1, 2, 3, 4);
        let mut shadowed = 0;
        for k in 0..2000 {
            let p = Vec3::new(-3.0 + 6.0 * sampler.get1(), 0.0, -3.0 + 6.0 * sampler.get1());
            let o = p + Vec3::Y;
            let hit = s.accel.primitive(ground as u32).hit(o, -Vec3::Y, 1.0);
            let ls = s.lights.sample(hit.p, sampler.get2()).expect("one light, in view");
            let lobe::geometry::Ray { o: so, d, tmax } = ls.shadow_ray(&hit);
            shadowed += s.accel.occluded(so, d, tmax) as u32;
            assert!(tmax > 0.0, "sample {k}");
        }
        assert_eq!(shadowed, 0, "ground of {size} m: {shadowed} of 2000 shadow rays stopped short of the light");
    }
}

/// A quad light emits from one side only, and lights nothing behind it: a sphere below a
/// light that faces up stays black, to the bit. BRDF samples that reach the light's back find
/// no emission (made two-sided, `Lights::emitted` fails this test); a light sample from its
/// back is refused twice over (`Lights::sample` returns none, and the power heuristic gives a
/// density ≤ 0 no weight), so cargo-mutants' `||` → `&&` in that refusal changes nothing.
#[test]
fn nothing_behind_a_one_sided_light_is_lit() {
    let s = scene(
        r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 40.0
[film]
width = 24
height = 24
[materials.m]
type = "lambert"
rd = 0.8
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
[[lights]]
type = "quad"
corner = [-1.0, 1.5, -1.0]
edge1 = [0.0, 0.0, 2.0]
edge2 = [2.0, 0.0, 0.0]
radiance = 5.0
[render]
spp = 16
max_bounces = 1
"#,
    );
    let film = render_film(&s, 2);
    assert!(film.mean().iter().all(|p| *p == Vec3::ZERO), "light reached the sphere from the back of a one-sided quad");
}
