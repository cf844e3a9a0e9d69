//! Directional albedo a(wo) = ∫ f(wo, wi) cos θi dωi by deterministic quadrature.
//!
//! The specular part is a plain cubature over incident directions, wi = (θi, φi) with dωi =
//! sin θi dθi dφi, so it shares nothing with the half-vector sampler that it is the reference
//! for. An adaptive rule only refines what its nodes see, so the coordinates and the starting
//! cells follow the lobe (see [`specular_albedo`]): θi is cut at the mirror direction's θo and
//! at geometric distances from it, and the azimuth is stretched about φo + π by the lobe's width
//! across the plane of incidence, which at grazing views is a sliver of 2 cos θo times its width
//! in half vectors. The integrand is smooth but for kinks at θi = θo (the max of eq. 4) and at
//! the horizon, both on cell edges. `tests/brdf/albedo.rs` checks it against an independent
//! Monte Carlo in f64 to 1e-4 up to θo = 89.9°.
//! The diffuse part of eq. 5 is a polynomial of degree 6 in cos θi, integrated exactly by
//! 8-point Gauss–Legendre.

use crate::brdf::{AshikhminShirley, Material};
use crate::quadrature::{Estimate, gauss_legendre_8, integrate_2d};
use glam::{DVec2, DVec3, Vec3};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The error estimate `directional_albedo` aims at, and the cost cap of every quadrature.
pub const TOLERANCE: f64 = 1e-6;
const MAX_CELLS: usize = 20_000;

/// The directional albedo of `material` for the view direction `wo` (local frame, z up).
pub fn directional_albedo(material: &Material, wo: Vec3) -> Estimate {
    match material {
        Material::AshikhminShirley(m) => {
            let specular = specular_albedo(m, wo, TOLERANCE);
            Estimate { value: specular.value + diffuse_albedo(m, wo), error: specular.error }
        }
        Material::Lambert(m) => Estimate { value: integrate_over_cos_theta(|wi| m.f(wo, wi)), error: 0.0 },
    }
}

/// ∫ rho_s cos θi dωi over incident directions (see the module docs), to an error estimate
/// of `tolerance` where 20,000 cells reach it.
pub fn specular_albedo(m: &AshikhminShirley, wo: Vec3, tolerance: f64) -> Estimate {
    if wo.z <= 0.0 {
        return Estimate { value: DVec3::ZERO, error: 0.0 };
    }
    let wo64 = wo.as_dvec3();
    let theta_o = wo64.z.clamp(-1.0, 1.0).acos();
    let phi_r = wo64.y.atan2(wo64.x) + PI;
    // The lobe's width in half vectors is about w = 1/√(n + 1). Across the plane of incidence
    // reflection about h maps it onto wi as 2 (k·h) w, an azimuth width of s(θ) = 2 (k·h) w /
    // sin θ, where k·h = cos((θo + θ)/2) on that plane: a wedge that narrows to 2 cos θo w at
    // the mirror direction, a sliver at grazing views. So the azimuth is φ − φr = s sinh(t a)
    // with a = asinh(π/s) and t in [−1, 1]: the wedge is a band of constant width in t.
    let width = 1.0 / (m.nu().max(m.nv()) as f64 + 1.0).sqrt();
    let azimuth_scale = |theta: f64| 2.0 * (0.5 * (theta_o + theta)).cos() * width / (theta.sin() + width);
    let integrand = |p: DVec2| {
        let s = azimuth_scale(p.x);
        let a = (PI / s).asinh();
        let dphi_dt = s * a * (p.y * a).cosh();
        let (sin_t, cos_t) = p.x.sin_cos();
        let (sin_p, cos_p) = (s * (p.y * a).sinh() + phi_r).sin_cos();
        let wi = DVec3::new(sin_t * cos_p, sin_t * sin_p, cos_t);
        m.rho_s(wo, wi.as_vec3()).as_dvec3() * (cos_t * sin_t * dphi_dt)
    };
    // In θ the lobe spans 2w about θo, and k·h, which eq. 4 divides by, varies over 2 cos θo.
    let thetas = cuts_around(theta_o, width.min(wo64.z), 0.0, FRAC_PI_2);
    let ts: Vec<f64> = (0..=8).map(|i| -1.0 + 0.25 * i as f64).collect();
    let cells: Vec<(DVec2, DVec2)> = thetas
        .windows(2)
        .flat_map(|t| ts.windows(2).map(move |p| (DVec2::new(t[0], p[0]), DVec2::new(t[1], p[1]))))
        .collect();
    integrate_2d(integrand, &cells, tolerance, MAX_CELLS)
}

/// Cut points of [lo, hi] at `centre` and at centre ± width·2^k, k = 0, 1, …, sorted.
fn cuts_around(centre: f64, width: f64, lo: f64, hi: f64) -> Vec<f64> {
    let mut cuts = vec![lo, centre.clamp(lo, hi), hi];
    let mut d = width;
    while centre - d > lo || centre + d < hi {
        cuts.extend([centre - d, centre + d].into_iter().filter(|&x| x > lo && x < hi));
        d *= 2.0;
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// ∫ rho_d cos θi dωi (eq. 5), exact up to rounding.
pub fn diffuse_albedo(m: &AshikhminShirley, wo: Vec3) -> DVec3 {
    integrate_over_cos_theta(|wi| m.rho_d(wo, wi))
}

/// ∫ f cos θi dωi for an f that depends on wi only through cos θi.
fn integrate_over_cos_theta(f: impl Fn(Vec3) -> Vec3) -> DVec3 {
    gauss_legendre_8(0.0, 1.0, |c| {
        let wi = Vec3::new((1.0 - c * c).sqrt() as f32, 0.0, c as f32);
        f(wi).as_dvec3() * (TAU * c)
    })
}

/// The unit view direction at polar angle `theta_deg` from n and azimuth `phi_deg` from u.
pub fn direction_from_degrees(theta_deg: f64, phi_deg: f64) -> Vec3 {
    let (st, ct) = theta_deg.to_radians().sin_cos();
    let (sp, cp) = phi_deg.to_radians().sin_cos();
    DVec3::new(st * cp, st * sp, ct).as_vec3()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::Lambert;

    #[test]
    fn lambert_albedo_is_its_reflectance() {
        let m = Material::Lambert(Lambert::new(Vec3::new(0.2, 0.5, 1.0)).unwrap());
        let a = directional_albedo(&m, direction_from_degrees(40.0, 0.0)).value;
        assert!((a - DVec3::new(0.2, 0.5, 1.0)).abs().max_element() < 1e-6, "{a}");
    }
}
