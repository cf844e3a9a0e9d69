//! The white furnace: a sphere in a constant environment of 1 with one bounce. A convex
//! object sees only the environment, so each pixel's expectation is the directional albedo
//! of the material at that pixel's view direction — given independently by the quadrature
//! of `lobe::albedo`. Checked per pixel (z-test with the render's own variance,
//! Šidák-corrected over the pixels) and over the whole image (mean-bias z-score). The
//! sphere's albedo depends on the view's angle alone, so anisotropic lobes get a quad seen
//! from one direction at a time, against the quadrature at that direction.

use super::{red_mean, red_mean_se, render_film, scene, z_threshold};
use glam::{Vec2, Vec3};
use lobe::albedo::directional_albedo;
use lobe::brdf::Material;

const SIZE: u32 = 32;
const SPP: u32 = 256;

fn furnace_scene(material: &str, sampling: &str) -> String {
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
sampling = "{sampling}"
seed = 7
[environment]
radiance = 1.0
[materials.m]
{material}
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
"#
    )
}

/// The albedo at view angles 0..90° in 512 steps, for linear interpolation (isotropic lobes).
fn albedo_table(m: &Material) -> Vec<f64> {
    (0..=512)
        .map(|i| directional_albedo(m, lobe::albedo::direction_from_degrees(90.0 * i as f64 / 512.0, 0.0)).value.x)
        .collect()
}

fn interpolate(table: &[f64], cos_theta: f32) -> f64 {
    let x = (cos_theta.clamp(0.0, 1.0).acos() as f64).to_degrees() / 90.0 * 512.0;
    let i = (x as usize).min(511);
    table[i] + (x - i as f64) * (table[i + 1] - table[i])
}

/// A pixel's expectation, the mean over 32×32 sub-pixel rays of the albedo where the ray
/// hits the sphere and 1 (the environment) where it misses, and the fraction that hit.
fn expected(scene: &lobe::scene::Scene, table: &[f64], x: u32, y: u32) -> (f64, f64) {
    const N: u32 = 32;
    let (mut sum, mut hits) = (0.0, 0);
    for j in 0..N {
        for i in 0..N {
            let film = Vec2::new(x as f32 + (i as f32 + 0.5) / N as f32, y as f32 + (j as f32 + 0.5) / N as f32);
            let d = scene.camera.direction(film, SIZE, SIZE);
            // The camera seen from the unit sphere's centre, the file's origin.
            let o = scene.camera.position + scene.origin.as_vec3();
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            sum += if disc < 0.0 {
                1.0
            } else {
                hits += 1;
                let n: Vec3 = (o + (-b - disc.sqrt()) * d).normalize();
                interpolate(table, n.dot(-d))
            };
        }
    }
    let n = (N * N) as f64;
    (sum / n, hits as f64 / n)
}

fn check(material: &str, sampling: &str) {
    let s = scene(&furnace_scene(material, sampling));
    let table = albedo_table(&s.materials[0]);
    let film = render_film(&s, 2);
    let (mean, variance) = (film.mean(), film.variance());
    let z_max = z_threshold((SIZE * SIZE) as usize);
    let (mut bias, mut var_sum, mut failed) = (0.0, 0.0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            let (e, coverage) = expected(&s, &table, x, y);
            bias += mean[i].x as f64 - e;
            var_sum += variance[i].x as f64 / SPP as f64;
            // Silhouette pixels join only the image-wide bias test: whether any of 256
            // samples lands on a sliver of sphere is a rare event, and a pixel whose samples
            // all missed reports zero variance.
            if coverage > 0.0 && coverage < 1.0 {
                continue;
            }
            // Floor on the standard error: the interpolated albedo table is good to ~1e-5,
            // and a pixel of pure environment has zero variance.
            let se = ((variance[i].x as f64) / SPP as f64).sqrt().max(1e-4);
            let z = (mean[i].x as f64 - e) / se;
            failed += (z.abs() > z_max) as usize;
        }
    }
    assert_eq!(failed, 0, "{failed} pixels failed the z-test at |z| > {z_max:.2} ({material}, {sampling})");
    let z_bias = bias / var_sum.sqrt();
    assert!(z_bias.abs() < 4.0, "mean bias z = {z_bias:.2} ({material}, {sampling})");
    assert_eq!(film.nonfinite, 0);
}

/// Each strategy where its variance is finite at 256 spp: cosine sampling of an n = 100 lobe
/// seen near grazing has rare, huge weights (the failure issue 5 charts), so it is checked on
/// a wider lobe.
#[test]
fn furnace_dielectrics() {
    check("type = \"ashikhmin-shirley\"\nrs = 0.05\nrd = 0.8\nnu = 100.0\nnv = 100.0", "mis");
    check("type = \"ashikhmin-shirley\"\nrs = 0.05\nrd = 0.8\nnu = 10.0\nnv = 10.0", "cosine");
}

#[test]
fn furnace_metal_and_lambert() {
    check("type = \"ashikhmin-shirley\"\nrs = 0.9\nnu = 1000.0\nnv = 1000.0", "lobe");
    check("type = \"ashikhmin-shirley\"\nrs = 0.9\nnu = 1000.0\nnv = 1000.0", "mis");
    check("type = \"lambert\"\nrd = 0.7", "mis");
}

/// A test that cannot fail is a defect: the same comparison rejects an albedo 2 % off.
#[test]
fn furnace_rejects_a_two_percent_bias() {
    let s = scene(&furnace_scene("type = \"lambert\"\nrd = 0.7", "mis"));
    let film = render_film(&s, 2);
    let (mean, variance) = (film.mean(), film.variance());
    let (mut bias, mut var_sum) = (0.0, 0.0);
    let table = vec![0.7 * 1.02; 513];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            bias += mean[i].x as f64 - expected(&s, &table, x, y).0;
            var_sum += variance[i].x as f64 / SPP as f64;
        }
    }
    assert!((bias / var_sum.sqrt()).abs() > 4.0, "a 2 % bias went unseen: z = {}", bias / var_sum.sqrt());
}

/// Both stratified samplers (multijitter, the default, and Sobol) are unbiased and beat
/// independent numbers: over 8 renders with different seeds, the mean furnace image matches
/// the quadrature within 4 standard errors of the replicas (randomised QMC: each render's own
/// sample variance would overstate its error, the spread of the replicas does not), and its
/// per-pixel mean squared error is below 0.7× that of independent samples at the same spp
/// (docs/accuracy.md measures 2.4× (Sobol) and 2.5× (multijitter) in efficiency on the furnace
/// reference, 3.7× and 3.8× before the environment was left to BRDF sampling; here Sobol's MSE
/// was 8× lower when written).
#[test]
fn stratified_samplers_are_unbiased_and_beat_independent_samples() {
    let text = furnace_scene("type = \"ashikhmin-shirley\"\nrs = 0.05\nrd = 0.8\nnu = 100.0\nnv = 100.0", "mis");
    let table = albedo_table(&scene(&text).materials[0]);
    let replica = |sampler: &str, seed: u64| {
        let o = lobe::scene::Overrides {
            sampler: lobe::sampler::SamplerKind::from_name(sampler),
            seed: Some(seed),
            spp: Some(64),
            ..lobe::scene::Overrides::default()
        };
        let s = lobe::scene::Scene::parse(&text, std::path::Path::new("furnace.toml"), &o).unwrap();
        let mean = render_film(&s, 2).mean();
        let (mut bias, mut se, mut n) = (0.0, 0.0, 0);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (e, coverage) = expected(&s, &table, x, y);
                let d = mean[(y * SIZE + x) as usize].x as f64 - e;
                bias += d;
                if coverage == 1.0 {
                    (se, n) = (se + d * d, n + 1);
                }
            }
        }
        (bias / (SIZE * SIZE) as f64, se / n as f64)
    };
    const REPLICAS: u64 = 8;
    let independent: Vec<(f64, f64)> = (0..REPLICAS).map(|k| replica("independent", 100 + k)).collect();
    let mse = |rs: &[(f64, f64)]| rs.iter().map(|r| r.1).sum::<f64>() / rs.len() as f64;
    let n = REPLICAS as f64;
    for sampler in ["multijitter", "sobol"] {
        let stratified: Vec<(f64, f64)> = (0..REPLICAS).map(|k| replica(sampler, 100 + k)).collect();
        let mean_bias = stratified.iter().map(|r| r.0).sum::<f64>() / n;
        let spread = (stratified.iter().map(|r| (r.0 - mean_bias).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        assert!(mean_bias.abs() < 4.0 * spread, "{sampler}: mean bias {mean_bias:.2e}, standard error {spread:.2e}");
        let (mse_stratified, mse_independent) = (mse(&stratified), mse(&independent));
        assert!(
            mse_stratified < 0.7 * mse_independent,
            "per-pixel MSE: {sampler} {mse_stratified:.3e}, independent {mse_independent:.3e}"
        );
    }
}

/// Anisotropy against the quadrature: a quad of an anisotropic metal (nu = 10 across its
/// tangent, nv = 1000 along v), alone in the environment of 1 and seen from far away through
/// a 0.05° field of view, so that every pixel sees it from one direction (θ, φ) in its frame.
/// Each pixel's expectation is then the directional albedo there, which at θ = 60° runs from
/// 0.602 (φ = 0) to 0.743 (φ = 90°): with nu and nv swapped (or the frame turned by 90°) the
/// renders are 20–270 standard errors off at four of the five views (φ = 45° cannot tell).
/// Asserted: the image mean within 4 standard errors (the pixels' own variances) of the
/// quadrature, plus its error estimate. The view's spread (±0.025°) moves the albedo by
/// < 1e-5, below the standard errors (5e-4–1.2e-3). Measured when written, over 24 seeds at
/// (60°, 0°) and (85°, 30°): combined z = 0.20 and 0.52, the z's spread 1.25 and 1.06. (For a
/// metal the mixture is lobe sampling; a dielectric of the same lobe over rd = 0.8 checks the
/// mixture proper at two views.)
#[test]
fn furnace_anisotropic_quad_matches_the_quadrature_at_every_azimuth() {
    let metal = "type = \"ashikhmin-shirley\"\nrs = 0.9\nnu = 10.0\nnv = 1000.0";
    let dielectric = "type = \"ashikhmin-shirley\"\nrs = 0.05\nrd = 0.8\nnu = 10.0\nnv = 1000.0";
    let views = [
        (metal, 60.0, 0.0),
        (metal, 60.0, 90.0),
        (metal, 60.0, 45.0),
        (metal, 85.0, 30.0),
        (metal, 30.0, 70.0),
        (dielectric, 60.0, 0.0),
        (dielectric, 80.0, 90.0),
    ];
    for (material, theta, phi) in views {
        let wo = lobe::albedo::direction_from_degrees(theta, phi);
        let text = format!(
            r#"
[camera]
position = [{}, {}, {}]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, 1.0]
fov_y = 0.05
[film]
width = 8
height = 8
[render]
spp = 2048
max_bounces = 1
sampling = "mis"
seed = 3
[environment]
radiance = 1.0
[materials.m]
{material}
[[shapes]]
type = "quad"
corner = [-1.0, -1.0, 0.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 2.0, 0.0]
material = "m"
"#,
            100.0 * wo.x,
            100.0 * wo.y,
            100.0 * wo.z
        );
        let s = scene(&text);
        let expected = directional_albedo(&s.materials[0], wo);
        let film = render_film(&s, 2);
        assert_eq!(film.nonfinite, 0);
        let (mean, se) = (red_mean(&film), red_mean_se(&film));
        let allowed = 4.0 * se + expected.error;
        assert!(
            (mean - expected.value.x).abs() <= allowed,
            "{material}, θ = {theta}°, φ = {phi}°: mean {mean:.5} against the quadrature's {:.5} (allowed ±{allowed:.5})",
            expected.value.x
        );
    }
}
