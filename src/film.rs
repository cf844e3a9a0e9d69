//! The film: per-pixel sums over samples (box filter: every sample of a pixel lands in
//! that pixel with weight 1), from which the mean and the per-sample variance follow, and
//! first-hit albedo, normal and depth for the optional EXR layers.

use glam::{DVec3, Vec3};

/// Bytes the film holds per pixel (used to refuse films that cannot fit).
pub const BYTES_PER_PIXEL: usize = 2 * 24 + 3 * 12 + 4;

/// What one tile contributed over a pass of samples.
#[derive(Clone, Debug, Default)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
    pub sum: Vec<DVec3>,
    pub sum2: Vec<DVec3>,
    pub albedo: Vec<DVec3>,
    pub normal: Vec<DVec3>,
    pub depth: Vec<f64>,
    pub rays: u64,
    pub nonfinite: u64,
}

impl Tile {
    pub fn new(x0: u32, y0: u32, width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Self {
            x0,
            y0,
            width,
            height,
            sum: vec![DVec3::ZERO; n],
            sum2: vec![DVec3::ZERO; n],
            albedo: vec![DVec3::ZERO; n],
            normal: vec![DVec3::ZERO; n],
            depth: vec![0.0; n],
            rays: 0,
            nonfinite: 0,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel accumulated so far (every pixel has the same count).
    pub spp: u32,
    sum: Vec<DVec3>,
    sum2: Vec<DVec3>,
    albedo: Vec<DVec3>,
    normal: Vec<DVec3>,
    depth: Vec<f64>,
    pub rays: u64,
    pub nonfinite: u64,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            spp: 0,
            sum: vec![DVec3::ZERO; n],
            sum2: vec![DVec3::ZERO; n],
            albedo: vec![DVec3::ZERO; n],
            normal: vec![DVec3::ZERO; n],
            depth: vec![0.0; n],
            rays: 0,
            nonfinite: 0,
        }
    }

    /// Adds a pass's tiles; the pass must cover every pixel with `pass_spp` samples.
    pub fn add_pass(&mut self, tiles: &[Tile], pass_spp: u32) {
        for t in tiles {
            for y in 0..t.height {
                for x in 0..t.width {
                    let (i, j) = (((t.y0 + y) * self.width + t.x0 + x) as usize, (y * t.width + x) as usize);
                    self.sum[i] += t.sum[j];
                    self.sum2[i] += t.sum2[j];
                    self.albedo[i] += t.albedo[j];
                    self.normal[i] += t.normal[j];
                    self.depth[i] += t.depth[j];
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
        self.per_sample(&self.sum)
    }

    /// The unbiased per-sample variance of each pixel (the variance of the pixel mean is
    /// this over spp); zero with fewer than two samples.
    pub fn variance(&self) -> Vec<Vec3> {
        let n = self.spp as f64;
        self.sum
            .iter()
            .zip(&self.sum2)
            .map(|(s, s2)| if n < 2.0 { Vec3::ZERO } else { ((*s2 - *s * *s / n) / (n - 1.0)).max(DVec3::ZERO).as_vec3() })
            .collect()
    }

    pub fn albedo(&self) -> Vec<Vec3> {
        self.per_sample(&self.albedo)
    }

    pub fn normal(&self) -> Vec<Vec3> {
        self.per_sample(&self.normal)
    }

    pub fn depth(&self) -> Vec<f32> {
        let n = self.spp.max(1) as f64;
        self.depth.iter().map(|d| (d / n) as f32).collect()
    }
}
