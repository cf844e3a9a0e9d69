//! Directional albedo a(wo) = ∫ f(wo, wi) cos θi dωi by deterministic quadrature.
//!
//! The specular part is integrated over half vectors, where the lobe is well resolved at any
//! exponent: with dωi = 4 (wo·h) dωh (eq. 8) and the substitution h = h(ξ) of eqs. 9–10,
//! whose Jacobian is 1/p_h, ∫ rho_s cos θi dωi = ∫∫ rho_s cos θi 4 (wo·h) / p_h dξ1 dξ2 over
//! the unit square: a θh grid scaled to the lobe width in every azimuth. The integrand is
//! F(wo·h) cos θi / max(cos θo, cos θi) <= 1, smooth but for a kink at cos θi = cos θo and
//! at the horizon; [`integrate_2d`] refines there. The diffuse part of eq. 5 is a polynomial
//! of degree 6 in cos θi, integrated exactly by 8-point Gauss–Legendre.

use crate::brdf::{AshikhminShirley, Material};
use crate::quadrature::{Estimate, gauss_legendre_8, integrate_2d};
use crate::sampling::reflect;
use glam::{DVec2, DVec3, Vec3};
use std::f64::consts::TAU;

/// The error estimate `directional_albedo` aims at, and the cost cap of every quadrature.
pub const TOLERANCE: f64 = 1e-6;
const MAX_CELLS: usize = 6000;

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

/// ∫ rho_s cos θi dωi in half-vector space (see the module docs), to an error estimate of
/// `tolerance` where 6000 cells reach it.
pub fn specular_albedo(m: &AshikhminShirley, wo: Vec3, tolerance: f64) -> Estimate {
    if wo.z <= 0.0 {
        return Estimate { value: DVec3::ZERO, error: 0.0 };
    }
    let integrand = |xi: DVec2| {
        let h = m.sample_half_vector(xi.as_vec2());
        let wi = reflect(wo, h).normalize();
        let p_h = m.half_vector_pdf(h) as f64;
        if wi.z <= 0.0 || p_h <= 0.0 {
            return DVec3::ZERO;
        }
        m.rho_s(wo, wi).as_dvec3() * (wi.z as f64 * 4.0 * wo.dot(h) as f64 / p_h)
    };
    // Start from the four azimuth quarters of eq. 9, each split once in ξ2.
    let cells: Vec<(DVec2, DVec2)> = (0..8)
        .map(|i| {
            let lo = DVec2::new((i / 2) as f64 * 0.25, (i % 2) as f64 * 0.5);
            (lo, lo + DVec2::new(0.25, 0.5))
        })
        .collect();
    integrate_2d(integrand, &cells, tolerance, MAX_CELLS)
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
