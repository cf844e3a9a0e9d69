//! Warps from the unit square to directions, each beside its pdf (solid-angle measure).

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_4};
use std::ops::{Add, Mul, Sub};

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

/// sin a and cos a for |a| ≤ π/4, by the minimax polynomials of Cephes' `sinf` and `cosf`
/// (Moshier; within about an ulp there), inline where libm's `sincosf` reduces any argument
/// and is a call: that call was 1.8 % of a bunny render's time (docs/steps.md). Generic over
/// the number type so that the lanes of `crate::lanes::F8` evaluate the same polynomials,
/// operation for operation.
#[inline(always)]
pub(crate) fn sin_cos_quarter<T>(a: T) -> (T, T)
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<Output = T> + From<f32>,
{
    let k = T::from;
    let z = a * a;
    let s = ((k(-1.951_529_6e-4) * z + k(8.332_161e-3)) * z - k(1.666_665_5e-1)) * z * a + a;
    let c = ((k(2.443_315_7e-5) * z - k(1.388_731_6e-3)) * z + k(4.166_664_6e-2)) * z * z - k(0.5) * z + k(1.0);
    (s, c)
}

/// Cosine-weighted direction about +z (Malley's method); density `cosine_hemisphere_pdf`.
#[inline(always)]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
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

    /// Within 2 ulp of 1 (2.4e-7) of the true sine and cosine over the whole quarter range,
    /// and exact at 0.
    #[test]
    fn sin_cos_quarter_matches_f64_trigonometry() {
        let n = 100_000;
        let mut worst = 0.0f64;
        for k in -n..=n {
            let a = FRAC_PI_4 * k as f32 / n as f32;
            let (s, c) = sin_cos_quarter(a);
            let (s64, c64) = (a as f64).sin_cos();
            worst = worst.max((s as f64 - s64).abs()).max((c as f64 - c64).abs());
        }
        assert!(worst < 2.4e-7, "{worst:e}");
        assert_eq!(sin_cos_quarter(0.0), (0.0, 1.0));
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
