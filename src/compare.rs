//! Comparing a render against a reference by statistics, as Mitsuba 3's render tests do.
//!
//! With the reference's per-sample variance, each pixel and channel gets the two-sample
//! z = (a − b) / sqrt(var_a / spp_a + var_b / spp_b + floor²), where var_b is the reference's
//! per-sample variance, var_a the larger of var_b and the test image's own (when it has a
//! variance layer: a rare event such as a caustic's firefly, caught in the test image but
//! missed by the reference's estimate, then reports itself), and the floor is
//! `Z_FLOOR_ABS + Z_FLOOR_REL · |b|` (a pixel that never saw a rare event reports zero
//! variance). The per-value level is Šidák-corrected so the whole image wrongly fails with
//! probability 0.01; the image passes when at least 99.75 % of its pixels pass and the
//! mean-bias z-score of each channel, Σ(a − b) / sqrt(Σ se²), is within the level
//! Šidák-corrected over the three channels.

use crate::image::{Image, rel_mse};
use glam::{DVec3, Vec3};
use statrs::distribution::{ContinuousCDF, Normal};

pub const Z_FLOOR_ABS: f64 = 1e-4;
pub const Z_FLOOR_REL: f64 = 1e-3;
pub const PIXEL_PASS_FRACTION: f64 = 0.9975;
const ALPHA: f64 = 0.01;

#[derive(Clone, Debug)]
pub struct ZTest {
    pub spp: u32,
    pub threshold: f64,
    pub pixels: usize,
    pub pixels_passed: usize,
    pub bias_z: DVec3,
    pub bias_threshold: f64,
}

impl ZTest {
    pub fn fraction_passed(&self) -> f64 {
        self.pixels_passed as f64 / self.pixels as f64
    }
    pub fn passed(&self) -> bool {
        self.fraction_passed() >= PIXEL_PASS_FRACTION && self.bias_z.abs().max_element() <= self.bias_threshold
    }
}

#[derive(Clone, Debug)]
pub struct Comparison {
    pub mean_a: DVec3,
    pub mean_b: DVec3,
    pub rmse: DVec3,
    /// `image::rel_mse`.
    pub rel_mse: DVec3,
    pub max_error: f64,
    pub nonfinite_a: usize,
    pub nonfinite_b: usize,
    pub z: Option<ZTest>,
}

impl Comparison {
    /// Without a variance image only finiteness can fail the comparison.
    pub fn passed(&self) -> bool {
        self.nonfinite_a == 0 && self.nonfinite_b == 0 && self.z.as_ref().is_none_or(ZTest::passed)
    }
}

/// The two-sided normal quantile for a Šidák-corrected level α over `tests` tests.
pub fn sidak_z(alpha: f64, tests: usize) -> f64 {
    let per_test = 1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64);
    Normal::standard().inverse_cdf(1.0 - per_test / 2.0)
}

/// The noise model of a comparison: the reference's per-sample variance and sample count,
/// the test image's sample count and, when it has one, its own per-sample variance.
#[derive(Clone, Copy, Debug)]
pub struct Noise<'a> {
    pub reference_variance: &'a [Vec3],
    pub reference_spp: Option<u32>,
    pub test_variance: Option<&'a [Vec3]>,
    pub test_spp: u32,
}

impl Noise<'_> {
    /// The variance of (a − b) at pixel `i`, without the floor.
    fn variance(&self, i: usize) -> DVec3 {
        let vb = self.reference_variance[i].as_dvec3();
        let va = self.test_variance.map_or(vb, |v| v[i].as_dvec3().max(vb));
        va / self.test_spp as f64 + self.reference_spp.map_or(DVec3::ZERO, |n| vb / n as f64)
    }
}

fn floor(b: Vec3) -> DVec3 {
    DVec3::splat(Z_FLOOR_ABS) + Z_FLOOR_REL * b.abs().as_dvec3()
}

/// Compares `a` (the test render) with `b` (the reference); with `noise`, also by z-test.
pub fn compare(a: &Image, b: &Image, noise: Option<Noise>) -> Result<Comparison, String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!("the images differ in size: {}×{} against {}×{}", a.width, a.height, b.width, b.height));
    }
    if let Some(n) = noise
        && (n.reference_variance.len() != b.rgb.len() || n.test_variance.is_some_and(|v| v.len() != a.rgb.len()))
    {
        return Err("a variance image differs in size from the images".into());
    }
    let n = a.rgb.len() as f64;
    let (mut sum_a, mut sum_b, mut se, mut max_error) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 0f64);
    for (pa, pb) in a.rgb.iter().zip(&b.rgb) {
        let (pa, pb) = (pa.as_dvec3(), pb.as_dvec3());
        if !pa.is_finite() || !pb.is_finite() {
            continue;
        }
        let d = pa - pb;
        sum_a += pa;
        sum_b += pb;
        se += d * d;
        max_error = max_error.max(d.abs().max_element());
    }
    let nonfinite = |img: &Image| img.rgb.iter().filter(|p| !p.is_finite()).count();
    let z = noise.map(|n| z_test(a, b, n));
    Ok(Comparison {
        mean_a: sum_a / n,
        mean_b: sum_b / n,
        rmse: (se / n).map(f64::sqrt),
        rel_mse: rel_mse(&a.rgb, &b.rgb),
        max_error,
        nonfinite_a: nonfinite(a),
        nonfinite_b: nonfinite(b),
        z,
    })
}

fn z_test(a: &Image, b: &Image, noise: Noise) -> ZTest {
    let threshold = sidak_z(ALPHA, 3 * a.rgb.len());
    let (mut passed, mut bias, mut bias_var) = (0, DVec3::ZERO, DVec3::ZERO);
    for (i, (pa, pb)) in a.rgb.iter().zip(&b.rgb).enumerate() {
        let f = floor(*pb);
        let var = noise.variance(i) + f * f;
        let d = (*pa - *pb).as_dvec3();
        let z = d / var.map(f64::sqrt);
        passed += (z.is_finite() && z.abs().max_element() <= threshold) as usize;
        if pa.is_finite() {
            bias += d;
            bias_var += var;
        }
    }
    ZTest {
        spp: noise.test_spp,
        threshold,
        pixels: a.rgb.len(),
        pixels_passed: passed,
        bias_z: bias / bias_var.map(f64::sqrt),
        bias_threshold: sidak_z(ALPHA, 3),
    }
}

/// A false-colour picture of the error: |z| / threshold (with a variance) or the relative
/// error ×10 (without), 0 black, 1 red, ≥ 2 yellow-white.
pub fn error_colours(a: &Image, b: &Image, noise: Option<Noise>) -> Image {
    let threshold = sidak_z(ALPHA, 3 * a.rgb.len());
    let rgb = a
        .rgb
        .iter()
        .zip(&b.rgb)
        .enumerate()
        .map(|(i, (pa, pb))| {
            let d = (*pa - *pb).abs().as_dvec3();
            let e = match noise {
                Some(n) => {
                    let f = floor(*pb);
                    (d / (n.variance(i) + f * f).map(f64::sqrt)).max_element() / threshold
                }
                None => 10.0 * (d / (pb.abs().as_dvec3() + DVec3::splat(1e-2))).max_element(),
            };
            let e = if e.is_finite() { e as f32 } else { 2.0 };
            Vec3::new(e.min(1.0), (e - 1.0).clamp(0.0, 1.0), (e - 1.5).clamp(0.0, 0.5) * 2.0)
        })
        .collect();
    Image::new(a.width, a.height, rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(v: Vec<Vec3>) -> Image {
        Image::new(v.len(), 1, v)
    }

    #[test]
    fn identical_images_pass_and_a_shifted_one_fails() {
        let b = image(vec![Vec3::splat(0.5); 1000]);
        let var = vec![Vec3::splat(0.04); 1000];
        let noise = Some(Noise { reference_variance: &var, reference_spp: None, test_variance: None, test_spp: 16 });
        let same = compare(&b, &b, noise).unwrap();
        assert!(same.passed() && same.rmse == DVec3::ZERO);
        // A 2 % bias: per pixel z = 0.01 / 0.05 = 0.2, but over 1000 pixels the bias z is ~6.
        let a = image(vec![Vec3::splat(0.51); 1000]);
        let c = compare(&a, &b, noise).unwrap();
        assert_eq!(c.z.as_ref().unwrap().pixels_passed, 1000);
        assert!(!c.passed(), "{c:?}");
        assert!((c.rmse.x - 0.01).abs() < 1e-6);
    }

    #[test]
    fn sidak_quantiles() {
        assert!((sidak_z(0.01, 1) - 2.5758).abs() < 1e-3);
        assert!(sidak_z(0.01, 10_000) > 4.8 && sidak_z(0.01, 10_000) < 5.0);
    }
}
