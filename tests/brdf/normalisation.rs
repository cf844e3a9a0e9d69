//! p_h integrates to 1 (eq. 6); the reflected-direction density (eq. 8) integrates to
//! 1 minus the below-horizon loss; that loss is measured three ways and shrinks as the
//! exponents grow.

use super::{EXPONENTS, ashikhmin_shirley, rng, view};
use glam::{DVec2, DVec3, Vec2, Vec3};
use lobe::brdf::{AshikhminShirley, Material, Sampling};
use lobe::quadrature::integrate_2d;
use rand::Rng;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, TAU};

fn params(nu: f32, nv: f32) -> AshikhminShirley {
    match ashikhmin_shirley(1.0, 0.0, nu, nv) {
        Material::AshikhminShirley(m) => m,
        Material::Lambert(_) => unreachable!(),
    }
}

/// Rectangles splitting [0, 2π) in φ evenly and [0, π/2] in θ at the given breaks.
fn cells(phi_cells: usize, theta_breaks: &[f64]) -> Vec<(DVec2, DVec2)> {
    let mut out = Vec::new();
    for i in 0..phi_cells {
        let (p0, p1) = (TAU * i as f64 / phi_cells as f64, TAU * (i + 1) as f64 / phi_cells as f64);
        for t in theta_breaks.windows(2) {
            out.push((DVec2::new(p0, t[0]), DVec2::new(p1, t[1])));
        }
    }
    out
}

fn direction(phi: f64, theta: f64) -> Vec3 {
    DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()).as_vec3()
}

/// Breaks in t = sqrt(cos θh) halving the distance to t = 1 down to a fraction of the
/// narrowest lobe's width there, 1 / (2 (E + 1)).
fn lobe_breaks(nu: f32, nv: f32) -> Vec<f64> {
    let mut breaks = vec![1.0];
    let mut gap = 0.125 / (nu.max(nv) as f64 + 1.0);
    while gap < 1.0 {
        breaks.push(1.0 - gap);
        gap *= 2.0;
    }
    breaks.push(0.0);
    breaks.reverse();
    breaks
}

/// p_h integrates to 1 over the hemisphere, for every exponent pair of the grid. The
/// integral is taken over (φ, t) with cos θ = t², dω = 2t dt dφ (independent of the
/// sampler's map; the square root tames the cos^E θ endpoint of small E at the horizon) to
/// an error estimate of 1e-7. Allowed: 1e-5 (f32 rounding of p_h) plus the estimate.
#[test]
fn half_vector_density_integrates_to_one() {
    for nu in EXPONENTS {
        for nv in EXPONENTS {
            let m = params(nu, nv);
            let e = integrate_2d(
                |p| {
                    let (phi, t) = (p.x, p.y);
                    let s = (1.0 - t.powi(4)).max(0.0).sqrt();
                    let h = DVec3::new(s * phi.cos(), s * phi.sin(), t * t).as_vec3();
                    DVec3::splat(m.half_vector_pdf(h) as f64 * 2.0 * t)
                },
                &cells(64, &lobe_breaks(nu, nv)),
                1e-7,
                40_000,
            );
            assert!((e.value.x - 1.0).abs() < 1e-5 + e.error, "∫p_h = {} ± {} for nu={nu} nv={nv}", e.value.x, e.error);
        }
    }
}

/// The below-horizon loss in closed form per azimuth: with h at (θ, φ) and wo at θo in
/// the plane φ = φo, n·k2 = R cos(2θ - δ) where tan δ = sin θo cos(φ - φo) / cos θo, so
/// k2 is below the horizon exactly when θ > θ* = π/4 + δ/2, and ∫_θ*^{π/2} p_h sin θ dθ =
/// sqrt((nu+1)(nv+1)) cos^(E+1) θ* / (2π (E+1)). The φ integral is done adaptively.
fn horizon_loss(nu: f32, nv: f32, theta_o: f64, phi_o: f64) -> f64 {
    let (nu, nv) = (nu as f64, nv as f64);
    let (theta_o, phi_o) = (theta_o.to_radians(), phi_o.to_radians());
    let norm = ((nu + 1.0) * (nv + 1.0)).sqrt() / TAU;
    let e = integrate_2d(
        |p| {
            let e = nu * p.x.cos().powi(2) + nv * p.x.sin().powi(2);
            let delta = (theta_o.sin() * (p.x - phi_o).cos()).atan2(theta_o.cos());
            let theta_star = FRAC_PI_4 + 0.5 * delta;
            DVec3::splat(norm * theta_star.cos().powf(e + 1.0) / (e + 1.0))
        },
        &cells(64, &[0.0, 1.0]),
        1e-10,
        20_000,
    );
    e.value.x
}

/// ∫ p(k2) dωi over the upper hemisphere of wi, in spherical coordinates of wi.
fn reflected_mass(m: &AshikhminShirley, wo: Vec3) -> (f64, f64) {
    let breaks: Vec<f64> = (0..=32).map(|i| FRAC_PI_2 * i as f64 / 32.0).collect();
    let e = integrate_2d(
        |p| DVec3::splat(m.lobe_pdf(wo, direction(p.x, p.y)) as f64 * p.y.sin()),
        &cells(64, &breaks),
        1e-7,
        40_000,
    );
    (e.value.x, e.error)
}

/// The reflected density integrates to 1 - loss, with the loss from the closed form above:
/// two integrals over different domains (wi and h) meeting only through eq. 8's Jacobian.
/// Allowed: 2e-5, the f32 rounding of the density plus both error estimates.
#[test]
fn reflected_density_integrates_to_one_minus_the_loss() {
    for (nu, nv) in [(1.0, 1.0), (10.0, 10.0), (10.0, 100.0), (100.0, 10.0), (1000.0, 1000.0)] {
        for (theta, phi) in [(0.0, 0.0), (45.0, 0.0), (45.0, 60.0), (80.0, 90.0), (89.0, 0.0)] {
            let m = params(nu, nv);
            let (mass, error) = reflected_mass(&m, view(theta, phi));
            let loss = horizon_loss(nu, nv, theta, phi);
            assert!(
                (mass + loss - 1.0).abs() < 2e-5 + error,
                "∫p = {mass} ± {error}, loss {loss} for nu={nu} nv={nv} θo={theta} φo={phi}"
            );
        }
    }
}

/// The sampler drops exactly the loss: over 10⁶ draws the fraction of `None` is a binomial
/// proportion, allowed 5 standard deviations from the closed form (a false alarm about
/// once in 1.7 million runs).
#[test]
fn the_sampler_loses_exactly_the_horizon_loss() {
    const N: usize = 1_000_000;
    let mut rng = rng(7);
    for (nu, nv, theta, phi) in [(1.0, 1.0, 0.0, 0.0), (10.0, 100.0, 60.0, 0.0), (100.0, 10.0, 85.0, 30.0)] {
        let m = Material::AshikhminShirley(params(nu, nv));
        let wo = view(theta, phi);
        let lost = (0..N)
            .filter(|_| m.with_sampling(Sampling::Lobe).sample(wo, Vec2::new(rng.random(), rng.random())).is_none())
            .count();
        let loss = horizon_loss(nu, nv, theta, phi);
        let sigma = (loss * (1.0 - loss) / N as f64).sqrt();
        let fraction = lost as f64 / N as f64;
        assert!((fraction - loss).abs() < 5.0 * sigma, "lost {fraction}, expected {loss} ± {sigma}");
    }
}

/// The model's main energy loss shrinks as the lobe narrows, at every incidence: strictly
/// decreasing along n = 1, 10, ..., 1e5, and below 1 % by n = 1e4 up to 80°.
#[test]
fn the_loss_shrinks_as_the_exponents_grow() {
    for theta in [0.0, 45.0, 80.0, 89.0] {
        let losses: Vec<f64> = EXPONENTS[1..].iter().map(|&n| horizon_loss(n, n, theta, 0.0)).collect();
        // Strictly decreasing until it underflows f64 (2^-5000 at normal incidence).
        assert!(losses.windows(2).all(|w| w[1] < w[0] || w[0] == 0.0), "θo={theta}: {losses:?}");
        if theta <= 80.0 {
            assert!(losses[4] < 0.01, "θo={theta}: {losses:?}");
        }
    }
    // At normal incidence the loss is P(θh > 45°) = cos^(n+1)(45°) = 2^(-(n+1)/2).
    assert!((horizon_loss(10.0, 10.0, 0.0, 0.0) - 0.5f64.powf(5.5)).abs() < 1e-9);
}
