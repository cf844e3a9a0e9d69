//! Samples agree with `f` and `pdf`; all three strategies are unbiased estimators of the
//! albedo; nothing ever returns NaN or Inf.

use super::{ashikhmin_shirley, lambert, rng, view};
use glam::{DVec3, Vec2, Vec3};
use lobe::albedo::directional_albedo;
use lobe::brdf::{Lobe, Material, Sampling};
use rand::Rng;

const STRATEGIES: [Sampling; 6] =
    [Sampling::Mis, Sampling::MisHalf, Sampling::MisFresnel, Sampling::MisAlbedo, Sampling::Lobe, Sampling::Cosine];

/// A sample's value and pdf are `f` and `pdf` at its direction, its weight is f·cos/pdf, and
/// its lobe is the one the mixture picked.
///
/// "At its direction" to f32 rounding: a lobe sample is evaluated at the half vector it was
/// drawn with, `eval` at the one it recomputes from wo + wi, which rounding moves by δθ ≈
/// ε / (k·h). The lobe's value moves by E θ δθ relative, and θ ≲ 8 / √E wherever a sample
/// lands, so the bound is 1e-5 + 8 √E ε / (k·h) (measured when written: up to 3e-5 at
/// k·h ≥ 0.2 with E = 1000, a fifth of the bound there).
#[test]
fn samples_agree_with_f_and_pdf() {
    let mut rng = rng(3);
    let materials =
        [ashikhmin_shirley(0.05, 0.8, 400.0, 400.0), ashikhmin_shirley(0.5, 0.3, 10.0, 1000.0), lambert(0.5)];
    for m in materials {
        let e_max = if let Material::AshikhminShirley(a) = m { a.nu().max(a.nv()) } else { 0.0 };
        for sampling in STRATEGIES {
            let mut drawn = [0usize; 2];
            for _ in 0..100_000 {
                let wo = super::uniform_hemisphere(&mut rng);
                let Some(s) = m.with_sampling(sampling).sample(wo, Vec2::new(rng.random(), rng.random())) else {
                    continue;
                };
                let e = m.with_sampling(sampling).eval(wo, s.wi);
                let tol = 1e-5 + 8.0 * e_max.sqrt() * f32::EPSILON / (0.5 * (wo + s.wi).length());
                let close = |a: f32, b: f32| (a - b).abs() <= tol * a.abs().max(b.abs());
                assert!((s.f - e.f).abs().max_element() <= tol * e.f.max_element(), "{s:?} vs {e:?}");
                assert!(close(s.pdf, e.pdf) && close(s.pdf, m.with_sampling(sampling).pdf(wo, s.wi)), "{s:?} vs {e:?}");
                assert!((s.f - m.f(wo, s.wi)).abs().max_element() <= tol * e.f.max_element());
                assert_eq!(s.weight(), s.f * (s.wi.z / s.pdf));
                assert!((s.wi.length() - 1.0).abs() < 1e-5 && s.wi.z > 0.0);
                drawn[(s.lobe == Lobe::Diffuse) as usize] += 1;
            }
            let expect_specular = matches!(m, Material::AshikhminShirley(_)) && sampling != Sampling::Cosine;
            // Cosine samples wherever the strategy's w < 1: always for Lambert, and on a diffuse
            // substrate under every strategy (the lobe's keeps a defensive share).
            let expect_diffuse = match m {
                Material::AshikhminShirley(a) => a.rd() != Vec3::ZERO || sampling == Sampling::Cosine,
                Material::Lambert(_) => true,
            };
            assert_eq!(
                (drawn[0] > 0, drawn[1] > 0),
                (expect_specular, expect_diffuse),
                "{m:?} {sampling:?}: {drawn:?}"
            );
        }
    }
}

/// The mean weight of 10⁶ samples estimates the directional albedo, which the quadrature
/// gives independently. Allowed: 5 standard errors of the mean (estimated from the samples'
/// own variance) plus the quadrature's error estimate. Every strategy on every material: the
/// lobe strategy, on the polished dielectric's diffuse substrate under its nu = 400 lobe, gave
/// 0.39 of the albedo at 75° before it kept a defensive share of cosine samples (its density
/// had underflowed to 0 where the diffuse term's directions are).
#[test]
fn every_strategy_is_an_unbiased_estimator_of_the_albedo() {
    let polished = ashikhmin_shirley(0.05, 0.8, 400.0, 400.0);
    let cases: [(Material, f64); 7] = [
        (polished, 0.0),
        (polished, 75.0),
        (ashikhmin_shirley(0.5, 0.5, 1.0, 3.0), 45.0),
        (ashikhmin_shirley(0.9, 0.0, 10.0, 100.0), 85.0),
        (ashikhmin_shirley(0.9, 0.0, 1e4, 10.0), 30.0),
        (ashikhmin_shirley(0.2, 1.0, 0.0, 0.0), 30.0),
        (lambert(0.6), 50.0),
    ];
    for (k, (m, theta)) in cases.into_iter().enumerate() {
        let wo = view(theta, 20.0);
        let truth = directional_albedo(&m, wo);
        for (j, (_, sampling)) in Sampling::ALL.into_iter().enumerate() {
            // Cosine samples of a lobe of 10^4 are too rare to converge in 10^6 (fig. 1's failure).
            if sampling == Sampling::Cosine && k == 4 {
                continue;
            }
            let (mean, std_error) = mean_weight(&m, wo, sampling, 1000 + 10 * k as u64 + j as u64);
            let allowed = 5.0 * std_error + DVec3::splat(truth.error + 1e-6);
            assert!(
                (mean - truth.value).abs().cmple(allowed).all(),
                "{m:?} θo={theta} {sampling:?}: MC {mean} vs {truth:?} (allowed {allowed})"
            );
        }
    }
}

/// The sample mean of the weight over 10⁶ samples (a failed sample weighs 0), and its
/// standard error.
fn mean_weight(m: &Material, wo: Vec3, sampling: Sampling, seed: u64) -> (DVec3, DVec3) {
    const N: usize = 1_000_000;
    let mut rng = rng(seed);
    let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
    for _ in 0..N {
        let w = m
            .with_sampling(sampling)
            .sample(wo, Vec2::new(rng.random(), rng.random()))
            .map_or(DVec3::ZERO, |s| s.weight().as_dvec3());
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / N as f64;
    (mean, ((sum2 / N as f64 - mean * mean).max(DVec3::ZERO) / N as f64).map(f64::sqrt))
}

/// No NaN or Inf from f, pdf, sample or weight over exponents 0..1e6, cosines down to 1e-7
/// and random numbers at 0 and just below 1.
#[test]
fn nothing_is_ever_non_finite() {
    let exponents = [0.0, 1.0, 1e6];
    let cosines = [1.0, 0.5, 1e-3, 1e-5, 1e-7];
    let azimuths = [0.0f32, 1.0, 2.5, 4.0];
    let xis = [0.0, 0.5, 1.0 - f32::EPSILON / 2.0];
    let dir = |c: f32, phi: f32| {
        let s = (1.0 - c * c).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), c)
    };
    let mut checked = 0;
    for nu in exponents {
        for nv in exponents {
            for (rs, rd) in [(0.0, 0.0), (1.0, 0.0), (0.05, 1.0), (0.0, 1.0)] {
                let m = ashikhmin_shirley(rs, rd, nu, nv);
                for co in cosines {
                    for po in azimuths {
                        let wo = dir(co, po);
                        for ci in cosines {
                            for pi in azimuths {
                                let wi = dir(ci, pi);
                                for sampling in STRATEGIES {
                                    let e = m.with_sampling(sampling).eval(wo, wi);
                                    assert!(e.f.is_finite() && e.f.cmpge(Vec3::ZERO).all(), "{m:?} {wo} {wi}: {e:?}");
                                    assert!(e.pdf.is_finite() && e.pdf >= 0.0, "{m:?} {wo} {wi}: {e:?}");
                                }
                            }
                        }
                        for u0 in xis {
                            for u1 in xis {
                                for sampling in STRATEGIES {
                                    if let Some(s) = m.with_sampling(sampling).sample(wo, Vec2::new(u0, u1)) {
                                        assert!(s.pdf.is_finite() && s.pdf > 0.0, "{s:?}");
                                        assert!(s.weight().is_finite(), "{m:?} wo={wo}: {s:?}");
                                        checked += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}

/// One 2D number both picks the mixture's strategy and places the direction, so a pixel's
/// stratified points stay stratified within each strategy. 256 Sobol points estimate a
/// polished dielectric's albedo (Rs 0.05, Rd 0.8, n = 1000, seen at 30°; the half-and-half
/// mixture) with 0.086× the RMS error of 256 independent numbers (over 200 point sets, when
/// written; multijitter points 0.090×); picking with a number of its own gave 1.0×, each
/// strategy's half a random subset of the points. Asserted < 0.3× for both stratified
/// samplers: each RMS, over 200 sets, is good to ~5 % (1/√400).
#[test]
fn stratified_numbers_stay_stratified_through_the_mixture() {
    use lobe::sampler::{Sampler, SamplerKind};
    let m = ashikhmin_shirley(0.05, 0.8, 1000.0, 1000.0);
    let wo = view(30.0, 20.0);
    let exact = directional_albedo(&m, wo).value.x;
    let rms = |kind: SamplerKind| {
        let mut sum2 = 0.0;
        for pixel in 0..200 {
            let mut estimate = 0.0;
            for k in 0..256 {
                let mut sampler = Sampler::new(kind, 9, pixel, k, 256);
                if let Some(s) = m.with_sampling(Sampling::MisHalf).sample(wo, sampler.get2()) {
                    estimate += s.weight().x as f64 / 256.0;
                }
            }
            sum2 += (estimate - exact) * (estimate - exact);
        }
        (sum2 / 200.0).sqrt()
    };
    let independent = rms(SamplerKind::Independent);
    for kind in [SamplerKind::Sobol, SamplerKind::Multijitter] {
        let stratified = rms(kind);
        eprintln!(
            "albedo {exact:.4}: RMS error of 256 samples, {kind:?} {stratified:.2e}, independent {independent:.2e}"
        );
        assert!(stratified < 0.3 * independent, "{kind:?} {stratified:.3e} against independent {independent:.3e}");
    }
}
