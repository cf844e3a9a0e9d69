//! The film: per-pixel sums over samples (box filter: every sample of a pixel lands in
//! that pixel with weight 1), from which the mean and the per-sample variance follow, and,
//! when a render asks for them, first-hit albedo, normal and depth for the optional EXR
//! layers.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// Bytes a render may hold per pixel, AOVs included: the film's sums and one pass's (used to
/// refuse films that cannot fit).
pub const BYTES_PER_PIXEL: usize = 2 * (std::mem::size_of::<PixelSums>() + std::mem::size_of::<AovSums>());

/// One pixel's sums over samples of radiance and its square (48 bytes: a sample touches one
/// cache line or two).
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelSums {
    pub radiance: DVec3,
    pub radiance2: DVec3,
}

impl std::ops::AddAssign for PixelSums {
    fn add_assign(&mut self, o: Self) {
        self.radiance += o.radiance;
        self.radiance2 += o.radiance2;
    }
}

/// One pixel's sums of what its samples' first hits saw, kept only when a render is asked
/// for them (a render without AOV layers stored and summed them for nothing: 56 bytes a
/// pixel, twice, and ~2 % of the bunny's render time).
#[derive(Clone, Copy, Debug, Default)]
pub struct AovSums {
    pub albedo: DVec3,
    pub normal: DVec3,
    pub depth: f64,
}

impl std::ops::AddAssign for AovSums {
    fn add_assign(&mut self, o: Self) {
        self.albedo += o.albedo;
        self.normal += o.normal;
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
        let n = width as usize * height as usize;
        Self {
            width,
            height,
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

    fn per_sample<T>(&self, sums: &[T], v: impl Fn(&T) -> DVec3) -> Vec<Vec3> {
        let n = self.spp.max(1) as f64;
        sums.iter().map(|s| (v(s) / n).as_vec3()).collect()
    }

    /// The pixel estimates (means over samples), row-major from the top-left.
    pub fn mean(&self) -> Vec<Vec3> {
        self.per_sample(&self.sums, |s| s.radiance)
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
                    ((p.radiance2 - p.radiance * p.radiance / n) / (n - 1.0)).max(DVec3::ZERO).as_vec3()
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
        self.per_sample(&self.aovs, |s| s.albedo)
    }

    pub fn normal(&self) -> Vec<Vec3> {
        self.per_sample(&self.aovs, |s| s.normal)
    }

    pub fn depth(&self) -> Vec<f32> {
        let n = self.spp.max(1) as f64;
        self.aovs.iter().map(|s| (s.depth / n) as f32).collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The film's per-sample variance, from its running sums over passes, against the direct
    /// two-pass computation Σ(x − x̄)² / (n − 1) over the same samples; and its mean.
    #[test]
    fn variance_and_mean_match_a_direct_computation() {
        let (width, height) = (3, 2);
        let value = |pixel: usize, k: usize| {
            let x = ((pixel * 7 + k * 13) % 11) as f64 * 0.37 + pixel as f64;
            DVec3::new(x, 2.0 * x * x, 1e3 + (k % 3) as f64)
        };
        let mut film = Film::new(width, height, false);
        let mut k = 0;
        for pass in [1, 2, 4, 3] {
            let mut tile = Tile::new(0, 0, width, height, false);
            for _ in 0..pass {
                for (pixel, sums) in tile.sums.iter_mut().enumerate() {
                    let r = value(pixel, k);
                    *sums += PixelSums { radiance: r, radiance2: r * r };
                }
                k += 1;
            }
            film.add_pass(&[tile], pass);
        }
        assert_eq!(film.spp as usize, k);
        let (mean, variance) = (film.mean(), film.variance());
        for pixel in 0..(width * height) as usize {
            let samples: Vec<DVec3> = (0..k).map(|k| value(pixel, k)).collect();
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

    /// The smallest counts: one sample has no variance (not 0/0), two have (a − b)² / 2.
    #[test]
    fn one_sample_has_no_variance_and_two_have_their_spread() {
        let mut film = Film::new(1, 1, false);
        for (r, spp, expected) in [(1.0, 1, 0.0), (3.0, 2, 2.0)] {
            let mut tile = Tile::new(0, 0, 1, 1, false);
            tile.sums[0] += PixelSums { radiance: DVec3::splat(r), radiance2: DVec3::splat(r * r) };
            film.add_pass(&[tile], 1);
            assert_eq!((film.spp, film.variance()[0]), (spp, Vec3::splat(expected)));
        }
    }
}
