//! Where each strategy fails, asserted (issue 5). Cost is counted in traced rays, which is
//! deterministic (wall time belongs to benchmarks, not tests): efficiency = 1 / (relMSE ×
//! rays). Every render uses fixed seeds, so each ratio below is one fixed number; the
//! thresholds leave a wide margin under the ratios measured when the tests were written
//! (quoted beside each), which is what lets them stand for the estimator rather than for one
//! lucky seed.

use super::{red_mean, red_mean_se, render_film, scene};
use lobe::converge::errors;
use lobe::scene::Scene;

fn with(text: &str, sampling: &str, spp: u32, seed: u64) -> Scene {
    scene(&format!("{text}\n[render]\nspp = {spp}\nseed = {seed}\nsampling = \"{sampling}\"\nmax_bounces = 4\n"))
}

/// (relMSE, rays) of `sampling` at `spp` against a 2048-spp `mis` render of the same scene.
fn cost_and_error(text: &str, sampling: &str, spp: u32, reference: &[glam::Vec3]) -> (f64, u64) {
    let film = render_film(&with(text, sampling, spp, 11), 2);
    (errors(&film.mean(), reference).rel_mse, film.rays)
}

fn efficiency(text: &str, sampling: &str, spp: u32, reference: &[glam::Vec3]) -> f64 {
    let (rel_mse, rays) = cost_and_error(text, sampling, spp, reference);
    1.0 / (rel_mse * rays as f64)
}

fn reference(text: &str) -> Vec<glam::Vec3> {
    render_film(&with(text, "mis", 2048, 99), 2).mean()
}

const SHARP_METAL: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 32.0
[film]
width = 24
height = 24
[environment]
radiance = 0.2
[materials.m]
type = "ashikhmin-shirley"
rs = 0.9
nu = 1e4
nv = 2e4
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
[[lights]]
type = "quad"
corner = [-1.0, 2.0, 2.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, -0.5, 1.0]
radiance = 20.0
"#;

/// Cosine sampling of a lobe with nu, nv ≥ 1e4 undersamples a large integrand — the
/// paper's "serious error": at equal cost its relMSE is far above the mixture's.
/// Asserted: mixture efficiency > 1000× cosine's (measured when written: 14929×).
#[test]
fn cosine_sampling_fails_on_sharp_lobes() {
    let r = reference(SHARP_METAL);
    let (mis, cosine) = (efficiency(SHARP_METAL, "mis", 64, &r), efficiency(SHARP_METAL, "cosine", 64, &r));
    eprintln!("sharp lobe: mis / cosine efficiency = {:.1}", mis / cosine);
    assert!(mis > 1000.0 * cosine, "mis {mis:.3e} vs cosine {cosine:.3e}");
}

const GRAZING_DIFFUSE: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 32.0
[film]
width = 24
height = 24
[environment]
radiance = 1.0
[materials.m]
type = "ashikhmin-shirley"
rs = 0.02
rd = 0.9
nu = 1000.0
nv = 1000.0
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
"#;

/// Lobe-only sampling of a diffuse-dominated surface (rd = 0.9 under a narrow, weak lobe)
/// never draws most of the directions its diffuse term lives in; light sampling of the
/// environment cannot make up for it, least where the view grazes the sphere and the
/// lobe's few samples all leave near the horizon. At equal cost the lobe strategy is far
/// behind the mixture. Asserted: mixture efficiency > 5× lobe's (measured when written: 18.6×).
#[test]
fn lobe_sampling_fails_on_diffuse_surfaces_near_grazing() {
    let r = reference(GRAZING_DIFFUSE);
    let (mis, lobe) = (efficiency(GRAZING_DIFFUSE, "mis", 64, &r), efficiency(GRAZING_DIFFUSE, "lobe", 64, &r));
    eprintln!("diffuse sphere: mis / lobe efficiency = {:.1}", mis / lobe);
    assert!(mis > 5.0 * lobe, "mis {mis:.3e} vs lobe {lobe:.3e}");
}

/// On every stored reference the mixture is within 0.8× of the better single strategy's
/// efficiency and is never the worst (64 spp against the 4096-spp references) where the two
/// single strategies differ by more than the estimate's noise. One render's efficiency
/// scatters from seed to seed by 9–14 % (standard deviation over seeds 3–8 on fig4, where
/// the nu = 5 lobe is nearly the cosine: mis 1.71–2.19e-3, lobe 1.57–2.21e-3, cosine
/// 1.69–2.22e-3), so a ratio of two by ~17 %: single strategies within `TIE` of each other are
/// a tie (fig4, 1.08–1.16), where "worst" is the noise's pick. The others differ by 1.7× at least.
const TIE: f64 = 1.5;

#[test]
fn the_mixture_is_never_far_behind_and_never_worst() {
    for r in lobe::figures::REFERENCES {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reference").join(format!("{}.exr", r.name));
        let reference = lobe::output::read_image(&path).unwrap().rgb;
        let eff = |sampling: &str| {
            let sampling = lobe::brdf::Sampling::from_name(sampling);
            let scene = r.load(lobe::scene::Overrides { sampling, ..r.overrides(64, 3) }).unwrap();
            let film = render_film(&scene, 2);
            1.0 / (errors(&film.mean(), &reference).rel_mse * film.rays as f64)
        };
        let (mis, lobe, cosine) = (eff("mis"), eff("lobe"), eff("cosine"));
        eprintln!(
            "{}: mis / best single = {:.2}, mis / worst = {:.1} (mis {mis:.4e} lobe {lobe:.4e} cosine {cosine:.4e})",
            r.name,
            mis / lobe.max(cosine),
            mis / lobe.min(cosine)
        );
        assert!(mis >= 0.8 * lobe.max(cosine), "{}: mis {mis:.3e}, lobe {lobe:.3e}, cosine {cosine:.3e}", r.name);
        if lobe.max(cosine) > TIE * lobe.min(cosine) {
            assert!(mis > lobe.min(cosine), "{}: mis {mis:.3e} is the worst", r.name);
        }
    }
}

const EXTREME: &str = r#"
[camera]
position = [0.0, 0.05, 6.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 30.0
[film]
width = 32
height = 24
[environment]
radiance = 0.1
[materials.needle]
type = "ashikhmin-shirley"
rs = 0.9
rd = 0.1
nu = 1e5
nv = 1.0
[materials.wide]
type = "ashikhmin-shirley"
rs = 0.5
rd = 0.5
nu = 0.0
nv = 0.0
[[shapes]]
type = "quad"                  # a near-mirror floor seen at ~89.5°
corner = [-30.0, 0.0, 30.0]
edge1 = [60.0, 0.0, 0.0]
edge2 = [0.0, 0.0, -60.0]
material = "needle"
[[shapes]]
type = "sphere"
center = [0.0, 0.8, 0.0]
radius = 0.8
material = "wide"
[[lights]]
type = "quad"                  # low behind the scene, facing the camera: its mirror image grazes the floor
corner = [-2.0, 0.02, -20.0]
edge1 = [4.0, 0.0, 0.0]
edge2 = [0.0, 1.0, 0.0]
radiance = 50.0
"#;

/// Extreme inputs: nu = 1e5 with nv = 1, exponents 0, views at ~89.5° and a light seen in a
/// near-mirror configuration at grazing. No NaN or Inf; every pixel bounded by the light's
/// radiance (a pixel can't exceed what it sees reflected, Rs ≤ 1, plus the diffuse share);
/// and unbiased: each strategy's image mean within 5 standard errors of a 2048-spp mixture
/// render's (the standard error from the pixels' own variances).
#[test]
fn extreme_inputs_stay_finite_bounded_and_unbiased() {
    let reference = render_film(&with(EXTREME, "mis", 2048, 99), 2);
    for sampling in ["mis", "lobe", "cosine"] {
        let film = render_film(&with(EXTREME, sampling, 256, 7), 2);
        assert_eq!(film.nonfinite, 0, "{sampling}");
        let pixels = film.mean();
        assert!(pixels.iter().all(|p| p.is_finite()), "{sampling}");
        let max = pixels.iter().map(|p| p.max_element()).fold(0.0, f32::max);
        assert!(max <= 50.0, "{sampling}: max pixel {max}");
        let (m, r) = (red_mean(&film), red_mean(&reference));
        let allowed = 5.0 * (red_mean_se(&film).powi(2) + red_mean_se(&reference).powi(2)).sqrt();
        assert!((m - r).abs() <= allowed, "{sampling}: mean {m} vs {r} (allowed {allowed})");
    }
}

/// Lobes far narrower than f32 resolves a direction (~1e-7 rad: E ≳ 1e14) are the mirror
/// that E = 1e10 already is, isotropic or along one axis only, up to `MAX_EXPONENT`. A lobe
/// sample used to be evaluated at the half vector recomputed from wo + wi, which falls
/// outside such a lobe: nu = nv = 1e18 lost a third of this image's mean, nu = 1e25 with
/// nv = 10 half. Asserted: no sample dropped as non-finite, and each image's mean within 5
/// standard errors of its E = 1e10 counterpart's (measured when written: |z| < 0.01).
#[test]
fn lobes_narrower_than_f32_directions_stay_mirrors() {
    let sharp = |nu: &str, nv: &str| {
        SHARP_METAL.replace("nu = 1e4", &format!("nu = {nu}")).replace("nv = 2e4", &format!("nv = {nv}"))
    };
    for ((nu, nv), (nu_limit, nv_limit)) in
        [(("1e20", "1e20"), ("1e10", "1e10")), (("1e30", "1e30"), ("1e10", "1e10")), (("1e25", "10"), ("1e10", "10"))]
    {
        let limit = render_film(&with(&sharp(nu_limit, nv_limit), "mis", 256, 5), 2);
        let film = render_film(&with(&sharp(nu, nv), "mis", 256, 6), 2);
        assert_eq!((limit.nonfinite, film.nonfinite), (0, 0), "nu = {nu}, nv = {nv}");
        let allowed = 5.0 * (red_mean_se(&limit).powi(2) + red_mean_se(&film).powi(2)).sqrt();
        assert!(
            (red_mean(&film) - red_mean(&limit)).abs() <= allowed,
            "nu = {nu}, nv = {nv}: mean {} against {} (allowed {allowed})",
            red_mean(&film),
            red_mean(&limit)
        );
    }
}

/// The default scene's shapes (sphere, tube, a mesh triangle, floor, light) moved by `offset`
/// and scaled by `scale` about the file's origin, camera included: rendered, its film.
/// `name` keeps the scratch directories of tests running at once apart.
fn placed(name: &str, offset: [f64; 3], scale: f64) -> lobe::film::Film {
    let dir = super::temp_dir(name);
    std::fs::write(dir.join("tri.obj"), "v -0.5 0 0\nv 0.5 0 0\nv 0 0.8 0\nf 1 2 3\n").unwrap();
    let p = |x: f64, y: f64, z: f64| {
        format!("[{:?}, {:?}, {:?}]", x * scale + offset[0], y * scale + offset[1], z * scale + offset[2])
    };
    let v = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x * scale, y * scale, z * scale);
    let text = format!(
        r#"
[camera]
position = {}
look_at = {}
fov_y = 30.0
[film]
width = 32
height = 24
[render]
spp = 16
[environment]
radiance = 0.1
[materials.polished]
type = "ashikhmin-shirley"
rs = 0.05
rd = [0.8, 0.1, 0.1]
nu = 400.0
nv = 400.0
[materials.floor]
type = "lambert"
rd = 0.5
[[shapes]]
type = "sphere"
center = {}
radius = {:?}
material = "polished"
[[shapes]]
type = "cylinder"
base = {}
axis = {}
radius = {:?}
material = "polished"
[[shapes]]
type = "mesh"
file = "tri.obj"
material = "floor"
translate = {}
scale = {:?}
[[shapes]]
type = "quad"
corner = {}
edge1 = {}
edge2 = {}
material = "floor"
[[lights]]
type = "quad"
corner = {}
edge1 = {}
edge2 = {}
radiance = 10.0
"#,
        p(0.0, 1.2, 6.0),
        p(0.0, 0.2, 0.0),
        p(-0.7, 0.0, 0.0),
        0.6 * scale,
        p(0.8, -0.6, 0.0),
        v(0.0, 1.4, 0.0),
        0.45 * scale,
        p(0.0, -0.6, 1.0),
        scale,
        p(-5.0, -0.6, 5.0),
        v(10.0, 0.0, 0.0),
        v(0.0, 0.0, -10.0),
        p(-1.5, 3.0, 1.0),
        v(3.0, 0.0, 0.0),
        v(0.0, 0.0, 1.5)
    );
    let s = lobe::scene::Scene::parse(&text, &dir.join("placed.toml"), &lobe::scene::Overrides::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    render_film(&s, 2)
}

/// Mean over the pixels of |a − b| summed over channels, against a's image mean.
fn mean_abs_difference(a: &lobe::film::Film, b: &lobe::film::Film) -> (f64, f64) {
    let (a, b) = (a.mean(), b.mean());
    let mean = a.iter().map(|p| p.element_sum() as f64).sum::<f64>() / a.len() as f64;
    (a.iter().zip(&b).map(|(x, y)| (*x - *y).abs().element_sum() as f64).sum::<f64>() / a.len() as f64, mean)
}

/// A scene 1e5 units from the file's origin renders as it does at the origin, because it
/// is rendered with the camera at the origin (points read in f64 and made relative to the
/// camera before they are rounded to f32). Rendered where they are, f32 keeps ~0.008 of
/// such coordinates: the sphere and the tube come out faceted and the image mean moved by
/// 2.6 % (`lobe compare`: mean bias z = −21 at 256 spp). Asserted: the two renders, same
/// seed, differ on average by less than 1e-5 of the image mean (measured when written:
/// bit-identical, and so at 1e6).
#[test]
fn a_scene_far_from_the_origin_renders_as_at_the_origin() {
    let (diff, mean) = mean_abs_difference(&placed("far-0", [0.0; 3], 1.0), &placed("far-1e5", [1e5, 1e5, -1e5], 1.0));
    assert!(diff < 1e-5 * mean, "mean |difference| {diff} against an image mean {mean}");
}

/// The largest scene `MAX_EXTENT` admits renders as the same scene at unit size: scaled by
/// 2¹⁹ (its floor's edges 5.2e6, against the bound of 1e7), so that f32 arithmetic scales
/// exactly. Asserted as above: the mean |difference| below 1e-5 of the image mean (measured
/// when written: bit-identical). At 2²⁰ the floor is refused; the bound leaves a margin of
/// 40 below where this scene first renders wrong (~1e9, `MAX_EXTENT`'s comment).
#[test]
fn the_largest_scene_admitted_renders_as_at_unit_size() {
    let scale = (1u32 << 19) as f64;
    let (diff, mean) = mean_abs_difference(&placed("scaled-1", [0.0; 3], 1.0), &placed("scaled-2^19", [0.0; 3], scale));
    assert!(diff < 1e-5 * mean, "mean |difference| {diff} against an image mean {mean}");
}
