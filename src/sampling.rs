//! Warps from the unit square to directions, each beside its pdf (solid-angle measure).

use crate::elementary::sin_cos_quarter;
use crate::lanes::{F8, V8};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_4};

/// The largest f32 below 1: a number rescaled into [0, 1) that rounds up to 1 is kept at it.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// Shirley–Chiu concentric map from [0,1)² to the unit disk: area-preserving and
/// continuous, so stratified inputs stay stratified.
#[inline(always)]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    // θ = a, or π/2 − a in the other wedge (where cos θ = sin a and sin θ = cos a), with
    // |a| ≤ π/4: the range `sin_cos_quarter` covers.
    if o.x.abs() > o.y.abs() {
        let (s, c) = sin_cos_quarter(FRAC_PI_4 * (o.y / o.x));
        o.x * Vec2::new(c, s)
    } else {
        let (s, c) = sin_cos_quarter(FRAC_PI_4 * (o.x / o.y));
        o.y * Vec2::new(s, c)
    }
}

/// Cosine-weighted direction about +z (Malley's method); density `cosine_hemisphere_pdf`.
#[inline(always)]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// `sample_cosine_hemisphere` of eight numbers, a lane each: the concentric map's two wedges
/// as a select.
#[inline(always)]
pub fn sample_cosine_hemisphere8([ux, uy]: [F8; 2]) -> V8 {
    let (zero, one, two) = (F8::splat(0.0), F8::splat(1.0), F8::splat(2.0));
    let (ox, oy) = (two * ux - one, two * uy - one);
    let wide = ox.abs().gt(oy.abs());
    let (s, c) = sin_cos_quarter(F8::splat(FRAC_PI_4) * (F8::select(wide, oy, ox) / F8::select(wide, ox, oy)));
    let r = F8::select(wide, ox, oy);
    let centre = ox.eq(zero) & oy.eq(zero);
    let x = F8::select(centre, zero, r * F8::select(wide, c, s));
    let y = F8::select(centre, zero, r * F8::select(wide, s, c));
    let z = (one - (x * x + y * y)).max(zero).sqrt();
    V8 { x, y, z }
}

/// Density of `sample_cosine_hemisphere`: cos θ / π.
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// Mirror `wo` about `h` (eq. 7: k2 = -k1 + 2 (k1·h) h).
pub fn reflect(wo: Vec3, h: Vec3) -> Vec3 {
    2.0 * wo.dot(h) * h - wo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concentric_disk_stays_in_the_disk_and_hits_its_rim() {
        for i in 0..=64 {
            for j in 0..=64 {
                let u = Vec2::new(i as f32, j as f32) / 64.0;
                assert!(sample_concentric_disk(u).length() <= 1.0 + 1e-6, "{u}");
            }
        }
        let rim = sample_concentric_disk(Vec2::new(1.0, 0.5));
        assert!((rim.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn reflection_keeps_the_angle_to_h() {
        let wo = Vec3::new(0.3, -0.2, 0.9).normalize();
        let h = Vec3::new(-0.1, 0.25, 0.95).normalize();
        let wi = reflect(wo, h);
        assert!((wi.length() - 1.0).abs() < 1e-6);
        assert!((wi.dot(h) - wo.dot(h)).abs() < 1e-6);
        assert!(((wo + wi).normalize() - h).length() < 1e-6);
    }
}
