//! The film: per-pixel sums over samples (box filter: every sample of a pixel lands in
//! that pixel with weight 1), from which the mean and the per-sample variance follow, and,
//! when a render asks for them, first-hit albedo, normal and depth for the optional EXR
//! layers.
//!
//! The sums are exact ([`ExactSum`]): adding samples in any grouping gives the same bits, so
//! renders of sample ranges merge into exactly the image one render makes (`lobe merge`), and
//! the thread count and tile order cannot change a bit either.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// A sum of sample values in fixed point: an i128 counting 2⁻⁶⁴ units. Each value is
/// truncated onto that grid once (f32 samples lose nothing above 5.4e-20), and integer sums
/// are associative, where float sums, f64 included, round differently for each grouping.
/// Range: ±9.2e18 a pixel. Past it a sum saturates; every saturating sum here is of values of
/// one sign (radiance and its square are ≥ 0; the AOVs' sums cannot come near it), for which
/// saturation is associative too.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactSum(pub i128);

impl ExactSum {
    const ONE: f64 = 18_446_744_073_709_551_616.0; // 2^64

    /// `x` on the grid: `(x · 2^64) as i128` (NaN is 0; the cast saturates), from `x`'s bits.
    /// The cast is a call into compiler-builtins (`__fixdfti`, ~33 instructions, out of line
    /// and so baseline code under every render loop's instruction set); six a sample were 2–4 %
    /// of a render's instructions. `tests::exact_sums_convert_as_the_cast_does` checks the two
    /// agree.
    #[inline(always)]
    pub fn of(x: f64) -> Self {
        if x.is_nan() {
            return Self(0);
        }
        let bits = x.to_bits();
        // |x| · 2^64 = mantissa · 2^shift for a normal x; a subnormal one, whose shift is far
        // below −64 either way, is 0 on the grid.
        let mantissa = bits & ((1 << 52) - 1) | 1 << 52;
        let shift = (bits >> 52 & 0x7ff) as i32 - (1075 - 64);
        let magnitude = if shift >= 75 {
            // At least 2^127 (±∞ included): the cast saturates.
            return Self(if x > 0.0 { i128::MAX } else { i128::MIN });
        } else if shift >= 0 {
            (mantissa as i128) << shift
        } else if shift > -64 {
            // Truncated toward zero, as the cast is.
            (mantissa >> -shift) as i128
        } else {
            0
        };
        Self(if bits >> 63 != 0 { -magnitude } else { magnitude })
    }

    pub fn value(self) -> f64 {
        self.0 as f64 / Self::ONE
    }
}

impl std::ops::AddAssign for ExactSum {
    fn add_assign(&mut self, o: Self) {
        self.0 = self.0.saturating_add(o.0);
    }
}

// Inlined, as every callee of the render loop is, so that each instruction-set copy of the
// loop has its own (`crate::isa`): out of line it ran as SSE2 code, 3.9 % of a bunny-ground
// render's instructions.
#[inline(always)]
fn exact3(v: DVec3) -> [ExactSum; 3] {
    [ExactSum::of(v.x), ExactSum::of(v.y), ExactSum::of(v.z)]
}

fn value3(s: &[ExactSum; 3]) -> DVec3 {
    DVec3::new(s[0].value(), s[1].value(), s[2].value())
}

fn add3(a: &mut [ExactSum; 3], b: [ExactSum; 3]) {
    for (a, b) in a.iter_mut().zip(b) {
        *a += b;
    }
}

/// Bytes a render may hold per pixel, AOVs included: the film's sums and one pass's (used to
/// refuse films that cannot fit).
pub const BYTES_PER_PIXEL: usize = 2 * (std::mem::size_of::<PixelSums>() + std::mem::size_of::<AovSums>());

/// One pixel's sums over samples of radiance and its square, per channel (96 bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelSums {
    pub radiance: [ExactSum; 3],
    pub radiance2: [ExactSum; 3],
}

impl PixelSums {
    /// One sample's: its square is exact in f64 (24 × 2 bits of a product of two f32).
    #[inline(always)]
    pub fn of(r: Vec3) -> Self {
        let r = r.as_dvec3();
        Self { radiance: exact3(r), radiance2: exact3(r * r) }
    }
}

impl std::ops::AddAssign for PixelSums {
    fn add_assign(&mut self, o: Self) {
        add3(&mut self.radiance, o.radiance);
        add3(&mut self.radiance2, o.radiance2);
    }
}

/// One pixel's sums of what its samples' first hits saw, kept only when a render is asked
/// for them (a render without AOV layers stored and summed them for nothing: 56 bytes a
/// pixel, twice, and ~2 % of the bunny's render time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AovSums {
    pub albedo: [ExactSum; 3],
    pub normal: [ExactSum; 3],
    pub depth: ExactSum,
}

impl AovSums {
    #[inline(always)]
    pub fn of(albedo: Vec3, normal: Vec3, depth: f32) -> Self {
        Self { albedo: exact3(albedo.as_dvec3()), normal: exact3(normal.as_dvec3()), depth: ExactSum::of(depth as f64) }
    }
}

impl std::ops::AddAssign for AovSums {
    fn add_assign(&mut self, o: Self) {
        add3(&mut self.albedo, o.albedo);
        add3(&mut self.normal, o.normal);
        self.depth += o.depth;
    }
}

/// What one tile contributed over a pass of samples.
#[derive(Clone, Debug, Default)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
    /// Row-major over the tile.
    pub sums: Vec<PixelSums>,
    /// Row-major over the tile, or empty when the render keeps no AOVs.
    pub aovs: Vec<AovSums>,
    pub rays: u64,
    pub nonfinite: u64,
}

impl Tile {
    pub fn new(x0: u32, y0: u32, width: u32, height: u32, aovs: bool) -> Self {
        let n = (width * height) as usize;
        Self {
            x0,
            y0,
            width,
            height,
            sums: vec![PixelSums::default(); n],
            aovs: vec![AovSums::default(); if aovs { n } else { 0 }],
            rays: 0,
            nonfinite: 0,
        }
    }

    /// Zeroes the sums and counts, to take another pass.
    pub fn clear(&mut self) {
        self.sums.fill(PixelSums::default());
        self.aovs.fill(AovSums::default());
        (self.rays, self.nonfinite) = (0, 0);
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// The first sample index the film holds: it holds samples `first..first + spp` of every
    /// pixel (0 but for a render of a sample range).
    pub first: u32,
    /// Samples per pixel accumulated so far (every pixel has the same count).
    pub spp: u32,
    /// Row-major from the top-left.
    sums: Vec<PixelSums>,
    /// Row-major from the top-left, or empty when the render keeps no AOVs.
    aovs: Vec<AovSums>,
    pub rays: u64,
    pub nonfinite: u64,
}

impl Film {
    /// A film of `width` × `height` pixels, keeping first-hit AOVs if `aovs`.
    pub fn new(width: u32, height: u32, aovs: bool) -> Self {
        Self::starting_at(width, height, 0, aovs)
    }

    /// An empty film whose samples will start at index `first`.
    pub fn starting_at(width: u32, height: u32, first: u32, aovs: bool) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            first,
            spp: 0,
            sums: vec![PixelSums::default(); n],
            aovs: vec![AovSums::default(); if aovs { n } else { 0 }],
            rays: 0,
            nonfinite: 0,
        }
    }

    /// Adds a pass's tiles, which must cover every pixel with `pass_spp` samples, laid out
    /// row by row with every row but the last as tall as the first (as `render::tiles` makes
    /// them), and keep AOVs if the film does.
    pub fn add_pass(&mut self, tiles: &[Tile], pass_spp: u32) {
        add_bands(&mut self.sums, self.width as usize, tiles, |t| &t.sums);
        if !self.aovs.is_empty() {
            add_bands(&mut self.aovs, self.width as usize, tiles, |t| &t.aovs);
        }
        for t in tiles {
            self.rays += t.rays;
            self.nonfinite += t.nonfinite;
        }
        self.spp += pass_spp;
    }

    /// A film of the `samples` whose sums these are, as a part's EXR holds them
    /// (`output::read_part`). Its ray and non-finite counts, which a file does not keep, are 0.
    pub fn from_sums(
        width: u32,
        height: u32,
        samples: std::ops::Range<u32>,
        sums: Vec<PixelSums>,
        aovs: Vec<AovSums>,
    ) -> Self {
        assert_eq!(sums.len(), width as usize * height as usize, "one sum a pixel");
        assert!(aovs.is_empty() || aovs.len() == sums.len(), "one AOV sum a pixel, or none");
        let (first, spp) = (samples.start, samples.len() as u32);
        Self { width, height, first, spp, sums, aovs, rays: 0, nonfinite: 0 }
    }

    /// The samples this film holds, `first..first + spp`.
    pub fn samples(&self) -> std::ops::Range<u32> {
        self.first..self.first + self.spp
    }

    pub fn sums(&self) -> &[PixelSums] {
        &self.sums
    }

    pub fn aov_sums(&self) -> &[AovSums] {
        &self.aovs
    }

    /// Adds `next`, which holds the samples that follow this film's, of the same pixels, with
    /// AOVs if this film has them: the sums are exact, so the result has the bits of one film
    /// that took all the samples.
    pub fn append(&mut self, next: &Film) {
        assert_eq!((next.width, next.height, next.first), (self.width, self.height, self.first + self.spp));
        assert_eq!(next.has_aovs(), self.has_aovs());
        for (a, b) in self.sums.iter_mut().zip(&next.sums) {
            *a += *b;
        }
        for (a, b) in self.aovs.iter_mut().zip(&next.aovs) {
            *a += *b;
        }
        self.spp += next.spp;
        self.rays += next.rays;
        self.nonfinite += next.nonfinite;
    }

    fn per_sample<T>(&self, sums: &[T], v: impl Fn(&T) -> DVec3) -> Vec<Vec3> {
        let n = self.spp.max(1) as f64;
        sums.iter().map(|s| (v(s) / n).as_vec3()).collect()
    }

    /// The pixel estimates (means over samples), row-major from the top-left.
    pub fn mean(&self) -> Vec<Vec3> {
        self.per_sample(&self.sums, |s| value3(&s.radiance))
    }

    /// The unbiased per-sample variance of each pixel (the variance of the pixel mean is
    /// this over spp); zero with fewer than two samples.
    pub fn variance(&self) -> Vec<Vec3> {
        let n = self.spp as f64;
        self.sums
            .iter()
            .map(|p| {
                if n < 2.0 {
                    Vec3::ZERO
                } else {
                    let (s, s2) = (value3(&p.radiance), value3(&p.radiance2));
                    ((s2 - s * s / n) / (n - 1.0)).max(DVec3::ZERO).as_vec3()
                }
            })
            .collect()
    }

    /// The image: the pixel estimates, their per-sample variance and the sample count.
    pub fn image(&self) -> crate::image::Image {
        let (width, height) = (self.width as usize, self.height as usize);
        crate::image::Image { width, height, rgb: self.mean(), variance: Some(self.variance()), spp: Some(self.spp) }
    }

    /// Whether the film keeps the first-hit AOVs (`albedo`, `normal` and `depth` are empty
    /// otherwise).
    pub fn has_aovs(&self) -> bool {
        !self.aovs.is_empty()
    }

    pub fn albedo(&self) -> Vec<Vec3> {
        self.per_sample(&self.aovs, |s| value3(&s.albedo))
    }

    pub fn normal(&self) -> Vec<Vec3> {
        self.per_sample(&self.aovs, |s| value3(&s.normal))
    }

    pub fn depth(&self) -> Vec<f32> {
        let n = self.spp.max(1) as f64;
        self.aovs.iter().map(|s| (s.depth.value() / n) as f32).collect()
    }
}

/// Adds each tile's sums (`of`) into `film`, a row of tiles to its own band of the film in
/// parallel (in the caller's rayon pool): done serially, this was the one serial part of a
/// render (~10 ms a pass at 512²).
fn add_bands<T: Copy + Send + std::ops::AddAssign>(
    film: &mut [T],
    width: usize,
    tiles: &[Tile],
    of: impl Fn(&Tile) -> &[T] + Sync,
) {
    let band = width * tiles.first().map_or(1, |t| t.height) as usize;
    let rows: Vec<&[Tile]> = tiles.chunk_by(|a, b| a.y0 == b.y0).collect();
    film.par_chunks_mut(band).zip(rows).for_each(|(film, row)| {
        for t in row {
            let sums = of(t);
            for y in 0..t.height as usize {
                let (at, from) = (y * width + t.x0 as usize, y * t.width as usize);
                for (a, b) in film[at..at + t.width as usize].iter_mut().zip(&sums[from..from + t.width as usize]) {
                    *a += *b;
                }
            }
        }
    });
}

/// A range of sample indices as written `A..B` (samples A to B−1), with A < B: what
/// `--samples` takes and a part's `lobe.part` attribute holds.
pub fn parse_samples(s: &str) -> Result<std::ops::Range<u32>, String> {
    let (a, b) = s.split_once("..").ok_or_else(|| format!("{s:?}: expected A..B, e.g. 0..16"))?;
    let number = |x: &str| x.trim().parse::<u32>().map_err(|_| format!("{s:?}: {x:?} is not a sample index"));
    let (a, b) = (number(a)?, number(b)?);
    if a >= b {
        return Err(format!("{s:?}: expected A < B (samples A to B-1)"));
    }
    Ok(a..b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ExactSum::of` is `(x · 2^64) as i128` on every kind of f64: random bit patterns
    /// (every exponent, both signs, NaNs), the values a render sums, and the edges (zero,
    /// subnormals, where the value first exceeds the grid or reaches saturation, ±∞).
    #[test]
    fn exact_sums_convert_as_the_cast_does() {
        let cast = |x: f64| (x * ExactSum::ONE) as i128;
        let mut state = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            state = crate::sampler::splitmix64(state);
            state
        };
        let mut values = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            2f64.powi(-64),
            2f64.powi(-65),
            -2f64.powi(-64),
            2f64.powi(-11) * 3.0,
            2f64.powi(63),
            2f64.powi(63) * (1.0 - f64::EPSILON),
            -2f64.powi(63),
            -2f64.powi(63) * (1.0 + f64::EPSILON),
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for _ in 0..200_000 {
            values.push(f64::from_bits(next()));
            // The render's range: f32 radiance, its square, AOVs.
            let v = f32::from_bits(next() as u32 & 0x7fff_ffff) as f64;
            values.extend([v, v * v, -v]);
        }
        for x in values {
            assert_eq!(ExactSum::of(x).0, cast(x), "{x:e} ({:#x})", x.to_bits());
        }
    }

    /// `--samples` and a part's `lobe.part` attribute read ranges by this one parser.
    #[test]
    fn sample_ranges_parse_and_bad_ones_say_why() {
        assert_eq!(parse_samples("0..16"), Ok(0..16));
        assert_eq!(parse_samples(" 8 .. 9"), Ok(8..9));
        let error = |s: &str| parse_samples(s).unwrap_err();
        assert!(error("16..8").contains("expected A < B"), "{}", error("16..8"));
        assert!(error("4..4").contains("expected A < B"), "{}", error("4..4"));
        assert!(error("16").contains("expected A..B"), "{}", error("16"));
        assert!(error("a..4").contains("\"a\" is not a sample index"), "{}", error("a..4"));
        assert!(error("0..-1").contains("is not a sample index"), "{}", error("0..-1"));
    }

    /// The film's per-sample variance, from its running sums over passes, against the direct
    /// two-pass computation Σ(x − x̄)² / (n − 1) over the same samples; and its mean.
    #[test]
    fn variance_and_mean_match_a_direct_computation() {
        let (width, height) = (3, 2);
        let value = |pixel: usize, k: usize| {
            let x = ((pixel * 7 + k * 13) % 11) as f32 * 0.37 + pixel as f32;
            Vec3::new(x, 2.0 * x * x, 1e3 + (k % 3) as f32)
        };
        let mut film = Film::new(width, height, false);
        let mut k = 0;
        for pass in [1, 2, 4, 3] {
            let mut tile = Tile::new(0, 0, width, height, false);
            for _ in 0..pass {
                for (pixel, sums) in tile.sums.iter_mut().enumerate() {
                    *sums += PixelSums::of(value(pixel, k));
                }
                k += 1;
            }
            film.add_pass(&[tile], pass);
        }
        assert_eq!(film.spp as usize, k);
        let (mean, variance) = (film.mean(), film.variance());
        for pixel in 0..(width * height) as usize {
            let samples: Vec<DVec3> = (0..k).map(|k| value(pixel, k).as_dvec3()).collect();
            let m = samples.iter().sum::<DVec3>() / k as f64;
            let v = samples.iter().map(|x| (*x - m) * (*x - m)).sum::<DVec3>() / (k - 1) as f64;
            assert!(
                (mean[pixel].as_dvec3() - m).abs().cmple(m.abs() * 1e-6).all(),
                "{pixel}: {} against {m}",
                mean[pixel]
            );
            // The third channel's spread (1e3 ± 1) is what the sums' cancellation costs most.
            assert!(
                (variance[pixel].as_dvec3() - v).abs().cmple(v.abs() * 1e-5 + DVec3::splat(1e-6)).all(),
                "{pixel}: {} against {v}",
                variance[pixel]
            );
        }
    }

    /// Samples of a wide range summed in two groupings: the same bits, where f64 sums of the
    /// same f32 values differ; and each value kept to 2⁻⁶⁴.
    #[test]
    fn exact_sums_do_not_depend_on_the_grouping() {
        let values: Vec<f32> = (0..1000).map(|i| 10f32.powi(i % 13 - 6) * (1.0 + (i % 7) as f32 / 7.0)).collect();
        let sum = |chunk: usize| {
            let (mut exact, mut float) = (PixelSums::default(), 0f64);
            for c in values.chunks(chunk) {
                let mut part = PixelSums::default();
                for &v in c {
                    part += PixelSums::of(Vec3::splat(v));
                }
                exact += part;
                float += c.iter().map(|&v| v as f64 * v as f64).sum::<f64>();
            }
            (exact, float)
        };
        let ((a, fa), (b, fb)) = (sum(1), sum(37));
        assert_eq!(a, b);
        assert_ne!(fa, fb, "f64 sums of squares round by grouping: the reason for ExactSum");
        for x in [0.0, 1e-19, 0.3, 1.5e9, 4e18] {
            assert!((ExactSum::of(x).value() - x).abs() <= 6e-20 + x * 1e-15, "{x}");
        }
        // Past the range, sums saturate rather than wrap.
        let mut big = ExactSum::of(9e18);
        big += ExactSum::of(9e18);
        assert_eq!(big, ExactSum(i128::MAX));
    }

    /// The smallest counts: one sample has no variance (not 0/0), two have (a − b)² / 2.
    #[test]
    fn one_sample_has_no_variance_and_two_have_their_spread() {
        let mut film = Film::new(1, 1, false);
        for (r, spp, expected) in [(1.0, 1, 0.0), (3.0, 2, 2.0)] {
            let mut tile = Tile::new(0, 0, 1, 1, false);
            tile.sums[0] += PixelSums::of(Vec3::splat(r));
            film.add_pass(&[tile], 1);
            assert_eq!((film.spp, film.variance()[0]), (spp, Vec3::splat(expected)));
        }
    }
}
