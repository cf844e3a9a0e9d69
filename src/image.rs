//! An image in memory, the one type that writing, reading, comparing and charting renders
//! share: row-major linear RGB from the top-left, with the per-sample variance and the sample
//! count that lobe's EXRs carry.

use glam::{DVec3, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<Vec3>,
    /// The per-sample variance of each pixel (that of its mean is this over `spp`), when known.
    pub variance: Option<Vec<Vec3>>,
    /// Samples per pixel, when known.
    pub spp: Option<u32>,
}

impl Image {
    /// An image of `rgb` alone, which must hold `width` × `height` pixels.
    pub fn new(width: usize, height: usize, rgb: Vec<Vec3>) -> Self {
        assert_eq!(rgb.len(), width * height, "one value a pixel");
        Image { width, height, rgb, variance: None, spp: None }
    }
}

/// Relative MSE per channel, as pbrt and Mitsuba report it: the mean over pixels of
/// (a − b)² / (b² + 0.01), where the 0.01 keeps black pixels of the reference from dominating.
/// Pixels where either image is not finite add nothing (and still count in the mean).
pub fn rel_mse(a: &[Vec3], b: &[Vec3]) -> DVec3 {
    let sum: DVec3 = a
        .iter()
        .zip(b)
        .map(|(pa, pb)| (pa.as_dvec3(), pb.as_dvec3()))
        .filter(|(pa, pb)| pa.is_finite() && pb.is_finite())
        .map(|(pa, pb)| (pa - pb) * (pa - pb) / (pb * pb + DVec3::splat(1e-2)))
        .sum();
    sum / a.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rel_mse_weighs_each_error_by_the_reference() {
        let b = [Vec3::splat(1.0), Vec3::ZERO];
        let a = [Vec3::splat(1.1), Vec3::new(0.1, f32::NAN, 0.1)];
        let r = rel_mse(&a, &b);
        // Pixel 0: 0.01 / 1.01; pixel 1: 0.01 / 0.01 in x and z, and its NaN leaves out the whole pixel.
        let p0 = (0.1f64 * 0.1) / 1.01;
        assert!((r.x - p0 / 2.0).abs() < 1e-6, "{r}");
        assert_eq!(r.x, r.y);
    }
}
