//! The reference albedo (`lobe::albedo`, a cubature over incident directions) against an
//! independent Monte Carlo estimate, written here in f64 from the paper's equations alone:
//! half vectors drawn by eqs. 9–10, each weighted by eq. 4's rho_s cos θi over its density.

use super::view;
use glam::{DVec3, Vec3};
use lobe::albedo::{TOLERANCE, specular_albedo};
use lobe::brdf::AshikhminShirley;
use rand::Rng;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::f64::consts::{FRAC_PI_2, PI};

/// One (material, view) pair: Rs, nu, nv, θo and φo in degrees.
struct Pair {
    rs: f64,
    nu: f64,
    nv: f64,
    theta: f64,
    phi: f64,
}

/// One sample of ∫ rho_s cos θi dωi: h by eqs. 9–10 from (u1, u2), wi = reflect(wo, h).
/// Over the density p(wi) = p_h / (4 wo·h) of eq. 8, rho_s cos θi / p(wi) reduces to
/// F(wo·h) cos θi / max(cos θi, cos θo), a number in [0, 1].
fn weight(p: &Pair, wo: DVec3, u1: f64, u2: f64) -> f64 {
    // Eq. 9 on the first quarter of the circle, mirrored onto the other three.
    let quarter = (4.0 * u1).floor().min(3.0);
    let t = 4.0 * u1 - quarter;
    let phi0 = (((p.nu + 1.0) / (p.nv + 1.0)).sqrt() * (FRAC_PI_2 * t).tan()).atan();
    let phi = match quarter as u8 {
        0 => phi0,
        1 => PI - phi0,
        2 => PI + phi0,
        _ => 2.0 * PI - phi0,
    };
    // Eq. 10.
    let e = p.nu * phi.cos().powi(2) + p.nv * phi.sin().powi(2);
    let cos_h = (1.0 - u2).powf(1.0 / (e + 1.0));
    let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
    let h = DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
    let k_dot_h = wo.dot(h);
    let wi = 2.0 * k_dot_h * h - wo;
    if wi.z <= 0.0 || k_dot_h <= 0.0 {
        return 0.0;
    }
    let fresnel = p.rs + (1.0 - p.rs) * (1.0 - k_dot_h).powi(5); // eq. 3
    fresnel * wi.z / wi.z.max(wo.z)
}

/// The view direction in f64, where `view` gives lobe's f32 one.
fn exact_view(theta_deg: f64, phi_deg: f64) -> DVec3 {
    let (st, ct) = theta_deg.to_radians().sin_cos();
    let (sp, cp) = phi_deg.to_radians().sin_cos();
    DVec3::new(st * cp, st * sp, ct)
}

/// The estimate and its standard error, from `replicates` independent jittered grids of
/// side `side` over (u1, u2): stratified for a small error, replicated for an honest one.
struct Replicated {
    mean: f64,
    std_error: f64,
}

fn monte_carlo(p: &Pair, wo: DVec3, replicates: usize, side: usize, seed: u64) -> Replicated {
    let mut rng = super::rng(seed);
    let estimates: Vec<f64> = (0..replicates)
        .map(|_| {
            let mut sum = 0.0;
            for i in 0..side {
                for j in 0..side {
                    let u1 = (i as f64 + rng.random::<f64>()) / side as f64;
                    let u2 = (j as f64 + rng.random::<f64>()) / side as f64;
                    sum += weight(p, wo, u1, u2);
                }
            }
            sum / (side * side) as f64
        })
        .collect();
    let r = replicates as f64;
    let mean = estimates.iter().sum::<f64>() / r;
    let var = estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (r - 1.0);
    Replicated { mean, std_error: (var / r).sqrt() }
}

#[test]
fn the_reference_albedo_matches_an_independent_monte_carlo_to_grazing_views() {
    let materials = [
        (0.9, 10.0, 100.0), // figure 2's brushed metal
        (1.0, 1.0, 1.0),
        (0.05, 100.0, 100.0),
        (1.0, 1e4, 1e4),
        (0.9, 1e4, 10.0),
        (0.3, 1e3, 50.0),
    ];
    let views = [(0.0, 0.0), (60.0, 30.0), (88.0, 0.0), (89.5, 45.0), (89.9, 0.0), (89.9, 90.0)];
    let pairs: Vec<Pair> = materials
        .iter()
        .flat_map(|&(rs, nu, nv)| views.iter().map(move |&(theta, phi)| Pair { rs, nu, nv, theta, phi }))
        .collect();
    // Šidák over the pairs at α = 0.01. The standard error comes from 32 replicates, so the
    // statistic is Student's t with 31 degrees of freedom, not a normal z.
    const REPLICATES: usize = 32;
    const ACCURACY: f64 = 1e-4;
    let alpha = 1.0 - 0.99f64.powf(1.0 / pairs.len() as f64);
    let t_max = StudentsT::new(0.0, 1.0, REPLICATES as f64 - 1.0).unwrap().inverse_cdf(1.0 - alpha / 2.0);
    let mut report = String::new();
    let mut failed = 0;
    let mut underpowered = 0;
    for (seed, p) in pairs.iter().enumerate() {
        let wo = view(p.theta, p.phi);
        let m = AshikhminShirley::new(Vec3::splat(p.rs as f32), Vec3::ZERO, p.nu as f32, p.nv as f32).unwrap();
        let reference = specular_albedo(&m, wo, TOLERANCE);
        let mc = monte_carlo(p, exact_view(p.theta, p.phi), REPLICATES, 300, seed as u64);
        let sigma = mc.std_error.hypot(reference.error);
        let t = (reference.value.x - mc.mean) / sigma;
        report += &format!(
            "Rs {} nu {} nv {} at ({}°, {}°): cubature {:.6} ± {:.0e}, MC {:.6} ± {:.1e}, t {t:.2}\n",
            p.rs, p.nu, p.nv, p.theta, p.phi, reference.value.x, reference.error, mc.mean, mc.std_error
        );
        // The reference integrates lobe's f32 BRDF, the Monte Carlo eq. 4 in f64. At nu = 1e4
        // and 89.9° they differ by 5e-5 (t ≈ 5): there the integral is that sensitive to
        // rounding (in f64 alone, rounding wo to f32, |wo| − 1 = −2.7e-8, moves it by 4e-4).
        // So the claim tested is the issue's, 1e-4 absolute.
        failed += usize::from((reference.value.x - mc.mean).abs() > ACCURACY + t_max * sigma);
        // The comparison must have the power to see an error of 1e-4.
        underpowered += usize::from(t_max * sigma >= ACCURACY);
    }
    eprint!("{report}");
    assert_eq!(failed, 0, "{failed} pairs off by more than {ACCURACY} + {t_max:.2} σ:\n{report}");
    assert_eq!(underpowered, 0, "{underpowered} pairs too noisy to check {ACCURACY}:\n{report}");
}
