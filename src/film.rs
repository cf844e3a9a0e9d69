//! The film: per-pixel sums over samples (box filter: every sample of a pixel lands in
//! that pixel with weight 1), from which the mean and the per-sample variance follow, and
//! first-hit albedo, normal and depth for the optional EXR layers.

use glam::{DVec3, Vec3};

/// Bytes the film holds per pixel (used to refuse films that cannot fit).
pub const BYTES_PER_PIXEL: usize = 2 * 24 + 3 * 12 + 4;

/// Per-pixel sums over samples: radiance, its square, and the first-hit AOVs.
#[derive(Clone, Debug, Default)]
pub struct Sums {
    pub sum: Vec<DVec3>,
    pub sum2: Vec<DVec3>,
    pub albedo: Vec<DVec3>,
    pub normal: Vec<DVec3>,
    pub depth: Vec<f64>,
}

impl Sums {
    fn new(n: usize) -> Self {
        Self { sum: vec![DVec3::ZERO; n], sum2: vec![DVec3::ZERO; n], albedo: vec![DVec3::ZERO; n], normal: vec![DVec3::ZERO; n], depth: vec![0.0; n] }
    }
}

/// What one tile contributed over a pass of samples.
#[derive(Clone, Debug, Default)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
    pub sums: Sums,
    pub rays: u64,
    pub nonfinite: u64,
}

impl Tile {
    pub fn new(x0: u32, y0: u32, width: u32, height: u32) -> Self {
        Self { x0, y0, width, height, sums: Sums::new((width * height) as usize), rays: 0, nonfinite: 0 }
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel accumulated so far (every pixel has the same count).
    pub spp: u32,
    sums: Sums,
    pub rays: u64,
    pub nonfinite: u64,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, spp: 0, sums: Sums::new(width as usize * height as usize), rays: 0, nonfinite: 0 }
    }

    /// Adds a pass's tiles; the pass must cover every pixel with `pass_spp` samples.
    pub fn add_pass(&mut self, tiles: &[Tile], pass_spp: u32) {
        for t in tiles {
            for y in 0..t.height {
                for x in 0..t.width {
                    let (i, j) = (((t.y0 + y) * self.width + t.x0 + x) as usize, (y * t.width + x) as usize);
                    let (a, b) = (&mut self.sums, &t.sums);
                    a.sum[i] += b.sum[j];
                    a.sum2[i] += b.sum2[j];
                    a.albedo[i] += b.albedo[j];
                    a.normal[i] += b.normal[j];
                    a.depth[i] += b.depth[j];
                }
            }
            self.rays += t.rays;
            self.nonfinite += t.nonfinite;
        }
        self.spp += pass_spp;
    }

    fn per_sample(&self, v: &[DVec3]) -> Vec<Vec3> {
        let n = self.spp.max(1) as f64;
        v.iter().map(|s| (*s / n).as_vec3()).collect()
    }

    /// The pixel estimates (means over samples), row-major from the top-left.
    pub fn mean(&self) -> Vec<Vec3> {
        self.per_sample(&self.sums.sum)
    }

    /// The unbiased per-sample variance of each pixel (the variance of the pixel mean is
    /// this over spp); zero with fewer than two samples.
    pub fn variance(&self) -> Vec<Vec3> {
        let n = self.spp as f64;
        self.sums
            .sum
            .iter()
            .zip(&self.sums.sum2)
            .map(|(s, s2)| if n < 2.0 { Vec3::ZERO } else { ((*s2 - *s * *s / n) / (n - 1.0)).max(DVec3::ZERO).as_vec3() })
            .collect()
    }

    pub fn albedo(&self) -> Vec<Vec3> {
        self.per_sample(&self.sums.albedo)
    }

    pub fn normal(&self) -> Vec<Vec3> {
        self.per_sample(&self.sums.normal)
    }

    pub fn depth(&self) -> Vec<f32> {
        let n = self.spp.max(1) as f64;
        self.sums.depth.iter().map(|d| (d / n) as f32).collect()
    }
}
