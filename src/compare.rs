//! Comparing a render against a reference by statistics, as Mitsuba 3's render tests do, with
//! rules that also see a bias confined to part of the image.
//!
//! With the reference's per-sample variance, each pixel and channel gets the two-sample
//! z = (a − b) / sqrt(var_a / spp_a + var_b / spp_b + floor²), where var_b is the reference's
//! per-sample variance, var_a the larger of var_b and the test image's own (when it has a
//! variance layer: a rare event such as a caustic's firefly, caught in the test image but
//! missed by the reference's estimate, then reports itself), and the floor is
//! `Z_FLOOR_ABS + Z_FLOOR_REL · |b|` (a pixel that never saw a rare event reports zero
//! variance). The image passes when all three hold, each at level α = 0.01:
//!
//! - **Count**: the pixels with a channel past the per-pixel level (Šidák over the three
//!   channels, so a correct pixel fails with probability 0.01) are no more than the 99th
//!   percentile of Binomial(pixels, 0.01). A bias spread over many pixels shows here.
//! - **Blocks**: at every scale of 2, 4, 8, … pixels up to the image's size, the image is cut
//!   into square blocks, and each block's summed difference is z-tested against its summed
//!   variance, Šidák-corrected over every block and channel of every scale. A bias confined to
//!   a patch (a pole, a seam, a silhouette) shows at the scale of the patch; a single pixel
//!   wrong by more than about twice the Šidák level shows at the smallest.
//! - **Bias**: the mean difference of each channel over the whole image, Šidák over three.
//!
//! The earlier rule (≥ 99.75 % of pixels within the per-pixel Šidák level) let 0.25 % of the
//! pixels be arbitrarily wrong: 160 pixels of the fig2 reference shifted by +4.5σ passed.

use crate::image::{Image, rel_mse};
use glam::{DVec3, Vec3};
use statrs::distribution::{ContinuousCDF, Normal};

pub const Z_FLOOR_ABS: f64 = 1e-4;
pub const Z_FLOOR_REL: f64 = 1e-3;
/// The level of each of the three rules.
const ALPHA: f64 = 0.01;
/// The smallest block side of the block rule.
const BLOCK_MIN: usize = 2;

/// A square block of pixels: its top-left pixel and its side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Block {
    pub x: usize,
    pub y: usize,
    pub side: usize,
}

#[derive(Clone, Debug)]
pub struct ZTest {
    pub spp: u32,
    pub pixels: usize,
    /// The per-pixel level of the count rule, and how many pixels passed it.
    pub pixel_threshold: f64,
    pub pixels_passed: usize,
    /// The count rule's allowance: the most pixels that may fail `pixel_threshold`.
    pub pixels_allowed_to_fail: usize,
    /// The block rule: the largest |z| of any block, which block it was, and the level.
    pub block_z: f64,
    pub worst_block: Block,
    pub block_threshold: f64,
    pub bias_z: DVec3,
    pub bias_threshold: f64,
}

impl ZTest {
    pub fn fraction_passed(&self) -> f64 {
        self.pixels_passed as f64 / self.pixels as f64
    }
    pub fn count_passed(&self) -> bool {
        self.pixels - self.pixels_passed <= self.pixels_allowed_to_fail
    }
    pub fn blocks_passed(&self) -> bool {
        self.block_z <= self.block_threshold
    }
    pub fn bias_passed(&self) -> bool {
        self.bias_z.abs().max_element() <= self.bias_threshold
    }
    pub fn passed(&self) -> bool {
        self.count_passed() && self.blocks_passed() && self.bias_passed()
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

/// The 99th percentile of Binomial(n, p): the count rule's allowance.
fn binomial_quantile(n: usize, p: f64) -> usize {
    use statrs::distribution::{Binomial, DiscreteCDF};
    Binomial::new(p, n as u64).map_or(n, |b| b.inverse_cdf(1.0 - ALPHA) as usize)
}

fn z_test(a: &Image, b: &Image, noise: Noise) -> ZTest {
    let pixel_threshold = sidak_z(ALPHA, 3);
    let n = a.rgb.len();
    // Per pixel: the difference and its variance, floored; a non-finite test value fails its
    // pixel and adds nothing to the sums.
    let mut diff = vec![DVec3::ZERO; n];
    let mut var = vec![DVec3::ZERO; n];
    let mut passed = 0;
    for (i, (pa, pb)) in a.rgb.iter().zip(&b.rgb).enumerate() {
        let f = floor(*pb);
        var[i] = noise.variance(i) + f * f;
        let d = (*pa - *pb).as_dvec3();
        let z = d / var[i].map(f64::sqrt);
        passed += (z.is_finite() && z.abs().max_element() <= pixel_threshold) as usize;
        if pa.is_finite() {
            diff[i] = d;
        } else {
            var[i] = DVec3::ZERO;
        }
    }
    let (bias, bias_var) = (diff.iter().sum::<DVec3>(), var.iter().sum::<DVec3>());
    let blocks =
        block_sides(a.width, a.height).map(|side| a.width.div_ceil(side) * a.height.div_ceil(side)).sum::<usize>();
    let block_threshold = sidak_z(ALPHA, 3 * blocks.max(1));
    let (mut block_z, mut worst_block) = (0.0f64, Block::default());
    for side in block_sides(a.width, a.height) {
        for by in (0..a.height).step_by(side) {
            for bx in (0..a.width).step_by(side) {
                let (mut d, mut v) = (DVec3::ZERO, DVec3::ZERO);
                for y in by..(by + side).min(a.height) {
                    for x in bx..(bx + side).min(a.width) {
                        d += diff[y * a.width + x];
                        v += var[y * a.width + x];
                    }
                }
                let z = (d / v.map(f64::sqrt)).abs().max_element();
                if z > block_z || z.is_nan() {
                    block_z = if z.is_nan() { f64::INFINITY } else { z };
                    worst_block = Block { x: bx, y: by, side };
                }
            }
        }
    }
    ZTest {
        spp: noise.test_spp,
        pixels: n,
        pixel_threshold,
        pixels_passed: passed,
        pixels_allowed_to_fail: binomial_quantile(n, ALPHA),
        block_z,
        worst_block,
        block_threshold,
        bias_z: bias / bias_var.map(f64::sqrt),
        bias_threshold: sidak_z(ALPHA, 3),
    }
}

/// The block rule's sides: 2, 4, 8, … while a block fits in the image's smaller side.
fn block_sides(width: usize, height: usize) -> impl Iterator<Item = usize> {
    std::iter::successors(Some(BLOCK_MIN), |s| Some(2 * s)).take_while(move |&s| s <= width.min(height))
}

/// A false-colour picture of the error: |z| / threshold (with a variance) or the relative
/// error ×10 (without), 0 black, 1 red, ≥ 2 yellow-white. The threshold is the Šidák level
/// over every pixel and channel, not the count rule's per-pixel level: a pixel red here is
/// significant on its own, where 1 % of a correct image's pixels pass the per-pixel level and
/// would speckle the picture.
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

    /// Two independent renders of equal spp: their difference has the variance of both, and
    /// a rule that forgot the reference's share would call half their pixels failures.
    /// Gaussian noise of σ = 0.1 around 0.5 per pixel, from a fixed seed.
    #[test]
    fn two_renders_of_equal_spp_pass_with_both_variances_counted() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut noisy = || {
            let gauss = |rng: &mut rand_pcg::Pcg64| {
                let (u1, u2): (f64, f64) = (rng.random(), rng.random());
                ((-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
            };
            image((0..4096).map(|_| Vec3::new(gauss(&mut rng), gauss(&mut rng), gauss(&mut rng)) * 0.1 + 0.5).collect())
        };
        let (a, b) = (noisy(), noisy());
        // Variance layers give the per-sample variance; 16 samples of σ² = 0.16 make σ = 0.1.
        let var = vec![Vec3::splat(0.16); 4096];
        let noise =
            Noise { reference_variance: &var, reference_spp: Some(16), test_variance: Some(&var), test_spp: 16 };
        let c = compare(&a, &b, Some(noise)).unwrap();
        assert!(c.passed(), "{:?}", c.z);
        // Each pixel fails with probability 0.01 (Šidák over its three channels): 41 ± 6.4 of
        // 4096 are expected to; 0.98 and 1 are each 6σ of that away.
        let fraction = c.z.as_ref().unwrap().fraction_passed();
        assert!(fraction > 0.98 && fraction < 1.0, "{:?}", c.z);
    }

    #[test]
    fn a_variance_of_the_wrong_size_is_refused() {
        let b = image(vec![Vec3::splat(0.5); 10]);
        let short = vec![Vec3::splat(0.04); 9];
        let full = vec![Vec3::splat(0.04); 10];
        for (reference_variance, test_variance) in [(&short, None), (&full, Some(&short[..]))] {
            let noise = Noise { reference_variance, reference_spp: None, test_variance, test_spp: 16 };
            assert!(compare(&b, &b, Some(noise)).is_err());
        }
    }

    #[test]
    fn sidak_quantiles() {
        assert!((sidak_z(0.01, 1) - 2.5758).abs() < 1e-3);
        assert!(sidak_z(0.01, 10_000) > 4.8 && sidak_z(0.01, 10_000) < 5.0);
    }
}
