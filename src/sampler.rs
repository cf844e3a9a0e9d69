//! The random numbers of one sample of one pixel: independent (PCG) or Owen-scrambled Sobol.
//!
//! Both are seeded from (seed, pixel, sample index) alone, so an image does not depend on
//! threads or tile order. Each `get1`/`get2` call is the next dimension of the sample.
//!
//! The Sobol sampler is Burley's "shuffled, scrambled Sobol" (Practical Hash-based Owen
//! Scrambling, JCGT 2020) padded in 2D: every dimension pair takes the first two Sobol
//! dimensions, with the sample index shuffled and both coordinates Owen-scrambled by hashes of
//! (seed, pixel, dimension). Each point is uniform on its own (so estimates stay unbiased),
//! the points of a pixel are stratified in every pair, and pairs are decorrelated from one
//! another by the independent shuffles.

use glam::Vec2;
use rand::Rng;
use rand_pcg::Pcg32;

/// Which numbers a render draws; `render.sampler` in a scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    Independent,
    Sobol,
}

impl SamplerKind {
    pub const ALL: [(&'static str, SamplerKind); 2] = [("sobol", SamplerKind::Sobol), ("independent", SamplerKind::Independent)];

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|&(_, k)| k)
    }

    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, k)| *k == self).map_or("", |&(n, _)| n)
    }

    pub fn names() -> impl Iterator<Item = &'static str> + Clone {
        Self::ALL.iter().map(|(n, _)| *n)
    }
}

/// Calls (dimensions) drawn from Sobol before the rest come from PCG: the film position, the
/// first three interactions' light and BRDF samples (one 2D number each) and the fourth's
/// light sample, where stratification pays; past them its cost (hashes, scrambles) bought no
/// measurable error (docs/performance.md; all 64 from Sobol left the bench bunny's error where
/// it was).
const SOBOL_DIMENSIONS: u64 = 8;

pub struct Sampler {
    kind: SamplerKind,
    rng: Pcg32,
    /// Hash of (seed, pixel), and the sample index bit-reversed, for the Sobol sampler.
    pixel_hash: u64,
    index_reversed: u32,
    dimension: u64,
}

impl Sampler {
    /// The whole triple is hashed into PCG's state. (Using the sample index as PCG's stream
    /// instead is a trap: streams started from one state differ by a small increment, so their
    /// first outputs are nearly equal — every sample of a pixel then landed on almost the same
    /// film position, which the furnace test caught at the sphere's silhouette.)
    pub fn new(kind: SamplerKind, seed: u64, pixel: u64, sample: u64) -> Self {
        let state = splitmix64(seed ^ splitmix64(pixel ^ splitmix64(sample)));
        let rng = Pcg32::new(state, 0xa02b_dbf7_bb3c_0a7);
        let pixel_hash = splitmix64(seed ^ splitmix64(pixel));
        Sampler { kind, rng, pixel_hash, index_reversed: (sample as u32).reverse_bits(), dimension: 0 }
    }

    #[inline]
    pub fn get1(&mut self) -> f32 {
        if self.kind == SamplerKind::Independent || self.dimension >= SOBOL_DIMENSIONS {
            return self.rng.random();
        }
        let [shuffle, sx, _] = self.next_seeds();
        to_unit(laine_karras(self.shuffled_index(shuffle), sx).reverse_bits())
    }

    #[inline]
    pub fn get2(&mut self) -> Vec2 {
        if self.kind == SamplerKind::Independent || self.dimension >= SOBOL_DIMENSIONS {
            return Vec2::new(self.rng.random(), self.rng.random());
        }
        let [shuffle, sx, sy] = self.next_seeds();
        let i = self.shuffled_index(shuffle);
        // Owen scrambling is reverse ∘ Laine–Karras ∘ reverse; the first dimension is the
        // reversed index, so its inner reversal cancels, and the second's tables are stored
        // reversed.
        let x = laine_karras(i, sx).reverse_bits();
        let y = laine_karras(sobol_second_dimension_reversed(i), sy).reverse_bits();
        Vec2::new(to_unit(x), to_unit(y))
    }

    /// The sample index, Owen-scrambled as a fraction: a permutation within every aligned
    /// power-of-two block of indices, so the first 2^m samples stay a whole Sobol block.
    #[inline]
    fn shuffled_index(&self, seed: u32) -> u32 {
        laine_karras(self.index_reversed, seed).reverse_bits()
    }

    /// Three 32-bit seeds for the next dimension: index shuffle and the two scrambles.
    #[inline]
    fn next_seeds(&mut self) -> [u32; 3] {
        let h = splitmix64(self.pixel_hash ^ self.dimension.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        self.dimension += 1;
        [h as u32, (h >> 32) as u32, (h.wrapping_mul(0xd6e8_feb8_6659_fd93) >> 32) as u32]
    }
}

pub(crate) fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The second Sobol dimension of index `i` as a 32-bit fraction, bit-reversed: the XOR of
/// the generator matrix's (reversed) columns picked by the bits of `i`, a byte at a time.
#[inline]
fn sobol_second_dimension_reversed(i: u32) -> u32 {
    let t = &SOBOL_1;
    t[0][(i & 0xff) as usize] ^ t[1][((i >> 8) & 0xff) as usize] ^ t[2][((i >> 16) & 0xff) as usize] ^ t[3][(i >> 24) as usize]
}

/// Per byte of the index, the XOR of the (reversed) columns its bits select. The matrix is
/// Pascal's triangle mod 2: column k is v_k = v_(k−1) ^ (v_(k−1) >> 1), from v_0 = 2³¹.
static SOBOL_1: [[u32; 256]; 4] = sobol_1_tables();

const fn sobol_1_tables() -> [[u32; 256]; 4] {
    let mut columns = [0u32; 32];
    let mut v = 1u32 << 31;
    let mut k = 0;
    while k < 32 {
        columns[k] = v.reverse_bits();
        v ^= v >> 1;
        k += 1;
    }
    let mut tables = [[0u32; 256]; 4];
    let mut byte = 0;
    while byte < 4 {
        let mut b = 0;
        while b < 256 {
            let mut y = 0u32;
            let mut bit = 0;
            while bit < 8 {
                if b & (1 << bit) != 0 {
                    y ^= columns[8 * byte + bit];
                }
                bit += 1;
            }
            tables[byte][b] = y;
            b += 1;
        }
        byte += 1;
    }
    tables
}

/// The Laine–Karras permutation: each bit is flipped by a hash of the bits below it. On a
/// bit-reversed fraction that is nested uniform (Owen) scrambling (Burley 2020, with the
/// constants of pbrt-v4's FastOwenScrambler).
#[inline]
fn laine_karras(mut v: u32, seed: u32) -> u32 {
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v
}

/// A 32-bit fraction to [0, 1): its top 24 bits, exactly representable.
#[inline]
fn to_unit(v: u32) -> f32 {
    (v >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel_points(pixel: u64, n: u32, skip_dimensions: u32) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let mut s = Sampler::new(SamplerKind::Sobol, 7, pixel, k as u64);
                for _ in 0..skip_dimensions {
                    s.get2();
                }
                s.get2()
            })
            .collect()
    }

    /// 2^m points of one pixel put exactly one point in each of the 2^m cells of every
    /// elementary interval shape (2^a × 2^(m−a) grids): the (0, m, 2) net property, which
    /// Owen scrambling and shuffling preserve. Checked for a later dimension pair too.
    #[test]
    fn sobol_points_of_a_pixel_form_a_0_m_2_net_in_every_dimension_pair() {
        for (pixel, dims) in [(3, 0), (11, 1), (12345, 5)] {
            for m in [4u32, 6, 8] {
                let points = pixel_points(pixel, 1 << m, dims);
                for a in 0..=m {
                    let (nx, ny) = (1u32 << a, 1u32 << (m - a));
                    let mut cells = vec![0u32; (nx * ny) as usize];
                    for p in &points {
                        let (x, y) = ((p.x * nx as f32) as u32, (p.y * ny as f32) as u32);
                        cells[(y * nx + x) as usize] += 1;
                    }
                    assert!(cells.iter().all(|&c| c == 1), "pixel {pixel}, dims {dims}, m {m}, {nx}×{ny}: {cells:?}");
                }
            }
        }
    }

    /// Over many pixels each coordinate is uniform (what unbiasedness needs): the mean of
    /// u, u² and of u·v across pairs match 1/2, 1/3 and 1/4 within 5 standard errors.
    /// The tables against the matrix applied bit by bit.
    #[test]
    fn second_dimension_tables_match_the_generator_matrix() {
        let mut state = 1u64;
        for _ in 0..10_000 {
            state = splitmix64(state);
            let i = state as u32;
            let (mut v, mut y, mut bits) = (1u32 << 31, 0u32, i);
            while bits != 0 {
                if bits & 1 != 0 {
                    y ^= v;
                }
                bits >>= 1;
                v ^= v >> 1;
            }
            assert_eq!(sobol_second_dimension_reversed(i).reverse_bits(), y, "index {i}");
        }
        // The first points of the sequence: 1/2, 1/4 and 3/4, 1/8...
        assert_eq!([1, 2, 3].map(|i| sobol_second_dimension_reversed(i).reverse_bits()), [1 << 31, 3 << 30, 1 << 30]);
    }

    #[test]
    fn sobol_numbers_are_uniform_and_pairs_are_uncorrelated_across_pixels() {
        let n = 200_000u64;
        let (mut m1, mut m2, mut cross) = (0.0f64, 0.0f64, 0.0f64);
        for pixel in 0..n {
            let mut s = Sampler::new(SamplerKind::Sobol, 1, pixel, pixel % 16);
            let (a, b) = (s.get2(), s.get1());
            m1 += a.x as f64 + a.y as f64 + b as f64;
            m2 += (a.x * a.x) as f64 + (a.y * a.y) as f64 + (b * b) as f64;
            cross += (a.x * b) as f64;
        }
        let count = 3.0 * n as f64;
        // Standard errors: u has variance 1/12, u² has 4/45, u·v has 7/144.
        assert!((m1 / count - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / count).sqrt());
        assert!((m2 / count - 1.0 / 3.0).abs() < 5.0 * (4.0f64 / 45.0 / count).sqrt());
        assert!((cross / n as f64 - 0.25).abs() < 5.0 * (7.0f64 / 144.0 / n as f64).sqrt());
    }
}
