//! float32 against float64: the f32 BRDF agrees with a plain f64 transcription of eqs. 2, 3
//! and 5 (trigonometric exponent, `powf`) to 1e-3 relative across the lobe, for exponents up
//! to 1e6 — where `powf(n·h, E)` in f32 would round n·h to 1 and lose the lobe entirely.

use super::{rng, uniform_hemisphere};
use glam::{DVec3, Vec2, Vec3};
use lobe::brdf::AshikhminShirley;
use lobe::sampling::reflect;
use rand::Rng;
use std::f64::consts::PI;

/// Eqs. 2 (with E = nu cos²φ + nv sin²φ), 3 and 5 in f64, from the same f32 inputs.
fn reference(rs: f32, rd: f32, nu: f32, nv: f32, wo: Vec3, wi: Vec3) -> f64 {
    let (rs, rd, nu, nv) = (rs as f64, rd as f64, nu as f64, nv as f64);
    let (k2, k1) = (wo.as_dvec3(), wi.as_dvec3());
    let h: DVec3 = (k1 + k2).normalize();
    let phi = h.y.atan2(h.x);
    let e = nu * phi.cos().powi(2) + nv * phi.sin().powi(2);
    let kh = k1.dot(h);
    let fresnel = rs + (1.0 - rs) * (1.0 - kh).powi(5);
    let specular = ((nu + 1.0) * (nv + 1.0)).sqrt() / (8.0 * PI) * h.z.powf(e) / (kh * k1.z.max(k2.z)) * fresnel;
    let diffuse =
        28.0 * rd / (23.0 * PI) * (1.0 - rs) * (1.0 - (1.0 - k1.z / 2.0).powi(5)) * (1.0 - (1.0 - k2.z / 2.0).powi(5));
    specular + diffuse
}

/// Pairs near the lobe: wi reflected about a half vector drawn from the lobe itself, kept
/// when the specular value is within 1e-4 of the lobe's peak for that wo (about 4.3 lobe
/// widths), since "across the lobe" is where a render spends its samples.
///
/// Excluded: pairs with k·h < 0.05 (both directions within ~3° of the horizon, facing each
/// other). There k·h = sqrt((1 + k1·k2) / 2) has condition number ~1 / (k·h)² in the inputs,
/// so the 6e-8 rounding of any f32 direction alone moves it by more than 1e-3 below
/// k·h ≈ 0.01: no f32 evaluation can meet the bound, and the f64 one is no more right.
#[test]
fn f32_matches_f64_across_the_lobe() {
    let mut rng = rng(11);
    let mut checked = 0;
    let mut worst = 0.0f64;
    for (nu, nv) in [(100.0, 100.0), (1e4, 1e4), (1e6, 1e6), (1e6, 10.0), (10.0, 1e6), (1e5, 1e3)] {
        let (rs, rd) = (0.05, 0.5);
        let m = AshikhminShirley::new(Vec3::splat(rs), Vec3::splat(rd), nu, nv).unwrap();
        for _ in 0..20_000 {
            let wo = uniform_hemisphere(&mut rng);
            let h = m.sample_half_vector(Vec2::new(rng.random(), rng.random()));
            let wi = reflect(wo, h).normalize();
            if wi.z <= 0.0 || 0.5 * (wo + wi).length() < 0.05 {
                continue;
            }
            let peak = reference(rs, 0.0, nu, nv, wo, reflect(wo, Vec3::Z));
            let truth = reference(rs, rd, nu, nv, wo, wi);
            if reference(rs, 0.0, nu, nv, wo, wi) < 1e-4 * peak {
                continue;
            }
            let got = m.f(wo, wi).x as f64;
            assert!((got / truth - 1.0).abs() < 1e-3, "f32 {got} vs f64 {truth} at nu={nu} nv={nv} wo={wo} wi={wi}");
            checked += 1;
            worst = worst.max((got / truth - 1.0).abs());
        }
    }
    assert!(checked > 100_000, "only {checked} pairs were near a lobe");
    println!("worst relative error {worst:.2e} over {checked} pairs");
}

/// Past E ~ 1e14 the lobe is narrower than f32 resolves a direction, so evaluating a sample
/// at the half vector recomputed from wo + wi would miss it. Sampled, such a lobe is still
/// the mirror it tends to: every lobe sample is kept (pdf > 0, finite weight) and the mean
/// weight is the mirror's albedo, Schlick's F at the view's cosine (the mirror direction
/// is above the horizon), to 1e-3. A mirror's weights are all that value to within the
/// lobe's width, so the bound is on bias, not noise (measured when written: < 1e-5). The
/// one-axis case (nu = 1e25, nv = 10) is in tests/render/stability.rs.
#[test]
fn lobes_narrower_than_f32_directions_sample_as_mirrors() {
    use lobe::brdf::{MAX_EXPONENT, Sampling};
    let mut rng = rng(17);
    for n in [1e16, 1e20, MAX_EXPONENT] {
        let m = super::ashikhmin_shirley(0.9, 0.0, n, n);
        for theta in [0.0, 30.0, 60.0, 80.0] {
            let wo = super::view(theta, 20.0);
            let mut sum = 0.0f64;
            for _ in 0..4096 {
                let s = m
                    .with_sampling(Sampling::Lobe)
                    .sample(wo, Vec2::new(rng.random(), rng.random()))
                    .unwrap_or_else(|| panic!("E = {n}, θo = {theta}: sample dropped"));
                assert!(s.pdf > 0.0 && s.weight().is_finite(), "{s:?}");
                sum += s.weight().x as f64;
            }
            let mirror = 0.9 + 0.1 * (1.0 - wo.z as f64).powi(5);
            assert!(
                (sum / 4096.0 - mirror).abs() < 1e-3,
                "E = {n}, θo = {theta}: mean weight {} against {mirror}",
                sum / 4096.0
            );
        }
    }
}
