//! The random numbers of one sample of one pixel: independent (PCG), Owen-scrambled Sobol, or
//! correlated multi-jittered.
//!
//! All are seeded from (seed, pixel, sample index) alone, so an image does not depend on
//! threads or tile order. Each `get1`/`get2` call is the next dimension of the sample.
//!
//! The Sobol sampler is Burley's "shuffled, scrambled Sobol" (Practical Hash-based Owen
//! Scrambling, JCGT 2020) padded in 2D: every dimension pair takes the first two Sobol
//! dimensions, with the sample index shuffled and both coordinates Owen-scrambled by hashes of
//! (seed, pixel, dimension). Each point is uniform on its own (so estimates stay unbiased),
//! the points of a pixel are stratified in every pair, and pairs are decorrelated from one
//! another by the independent shuffles. Its first 2^m samples are a net whatever the total.
//!
//! The multijitter sampler is Kensler's correlated multi-jittered sampling (Pixar Technical
//! Memo 13-01, 2013; Mitsuba 3's `multijitter`), padded in 2D the same way: a pixel's `count`
//! samples take distinct cells of an m × n grid (m a power of two near √count, m·n ≥ count:
//! one sample a cell when they are equal, as for every power-of-two count), jittered within
//! their cell and, across the grid, one to each of the m·n columns and rows of the fine grid.
//! It needs the sample count in advance; at the bench scenes' 64 it leaves 4–14 % less error
//! than Sobol, whose shuffle pairs one dimension pair's points with another's by a
//! tree-structured permutation (docs/accuracy.md).

use crate::sampling::ONE_MINUS_EPSILON;
use glam::Vec2;

/// Which numbers a render draws; `render.sampler` in a scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    Independent,
    Sobol,
    Multijitter,
}

impl SamplerKind {
    pub const ALL: [(&'static str, SamplerKind); 3] = [
        ("multijitter", SamplerKind::Multijitter),
        ("sobol", SamplerKind::Sobol),
        ("independent", SamplerKind::Independent),
    ];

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

/// Calls (dimensions) drawn stratified before the rest come from PCG. A path draws the film
/// position, then at each interaction a light sample and a BRDF sample (one 2D number each),
/// and after the BRDF sample of every interaction from the `rr_depth`-th on a roulette number
/// (1D). With the default `rr_depth` = 3 the eight are the film position, the first three
/// interactions' light and BRDF samples and the third's roulette number; with roulette off,
/// the fourth's light sample instead. Past them stratification's cost (hashes, scrambles)
/// bought no measurable error (docs/steps.md; all 64 from Sobol, or from multijitter, left
/// the bench bunny's error where it was).
const STRATIFIED_DIMENSIONS: u64 = 8;

/// The multijitter sampler's pattern has at most this many cells (4096²); a pixel's samples
/// past it start on the pattern again, with new jitter. f32 coordinates could not tell finer
/// cells apart.
const MULTIJITTER_CELLS: u32 = 1 << 24;

/// Samplers whose multijitter hashes `Sampler::get2_each` takes together: eight 64-bit lanes
/// fill an AVX-512 register, sixteen 32-bit ones too.
pub(crate) const LANES: usize = 8;

pub struct Sampler {
    kind: SamplerKind,
    rng: Pcg,
    /// Hash of (seed, pixel), for the stratified samplers' per-dimension seeds.
    pixel_hash: u64,
    /// The sample index bit-reversed, for the Sobol sampler.
    index_reversed: u32,
    /// The multijitter pattern in 1D, by the length its permutation takes: its strata (the
    /// sample count), and this sample's place in them (the index modulo their number).
    strata: Domain,
    in_count: u32,
    grid: Grid,
    dimension: u64,
}

/// The multijitter pattern in 2D, by the lengths its permutations take: its cells, m = 2^log2_m
/// columns by n rows (m·n ≥ count), and the n rows and m columns, over which a cell's fine
/// column and fine row are permuted; then 1/(m·n), and this sample's place in the cells (the
/// index modulo their number). The same for every pixel's sample of one index and count.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Grid {
    cells: Domain,
    columns: Domain,
    rows: Domain,
    log2_m: u32,
    inv_cells: f32,
    in_grid: u32,
}

/// What the samplers of every pixel's sample `sample` share: all but their pixel's hashes.
/// `Sampler::new` is `SampleSamplers::new` then `at_each` of one pixel; a wave (`crate::wave`),
/// whose paths are one sample of many pixels, sets this up once and hashes its pixels a lane
/// each.
#[derive(Clone, Copy, Debug)]
pub struct SampleSamplers {
    kind: SamplerKind,
    seed: u64,
    /// splitmix64 of the sample index, which every pixel's state hash takes.
    sample_hash: u64,
    index_reversed: u32,
    strata: Domain,
    in_count: u32,
    grid: Grid,
}

impl SampleSamplers {
    /// Sample `sample` of `count`; `count` sizes the multijitter pattern and is not used by
    /// the other samplers.
    #[inline(always)]
    pub fn new(kind: SamplerKind, seed: u64, sample: u64, count: u32) -> Self {
        let sample_hash = splitmix64(sample);
        let count = count.clamp(1, MULTIJITTER_CELLS);
        // Kensler's grid for a square pixel has ⌊√count⌋ columns; a power of two instead makes
        // a cell's column and row a mask and a shift, and the grid exact for every power-of-two
        // count (8 × 8 at 64, 4 × 8 at 32).
        let log2_m = count.ilog2() / 2;
        // count.div_ceil(1 << log2_m) by a shift, where that compiled to a division.
        let n = (count + (1 << log2_m) - 1) >> log2_m;
        let cells = n << log2_m;
        let sample = sample as u32;
        // A render's sample indices are below its count; others wrap onto the pattern.
        let in_count = if sample < count { sample } else { sample % count };
        let in_grid = if sample < cells { sample } else { sample % cells };
        let inv_cells = 1.0 / cells as f32;
        // Bit reversal is some twenty instructions without a native one: only Sobol needs it.
        let index_reversed = if kind == SamplerKind::Sobol { sample.reverse_bits() } else { 0 };
        SampleSamplers {
            kind,
            seed,
            sample_hash,
            index_reversed,
            strata: Domain::new(count),
            in_count,
            grid: Grid {
                cells: Domain::new(cells),
                columns: Domain::new(1 << log2_m),
                rows: Domain::new(n),
                log2_m,
                inv_cells,
                in_grid,
            },
        }
    }

    /// The samplers of `L` pixels, their hashes taken a lane each.
    ///
    /// The whole triple (seed, pixel, sample) is hashed into PCG's state. (Using the sample
    /// index as PCG's stream instead is a trap: streams started from one state differ by a
    /// small increment, so their first outputs are nearly equal — every sample of a pixel then
    /// landed on almost the same film position, which the furnace test caught at the sphere's
    /// silhouette.)
    #[inline(always)]
    pub fn at_each<const L: usize>(&self, pixels: [u64; L]) -> [Sampler; L] {
        let (mut state, mut pixel_hash) = ([0; L], [0; L]);
        for l in 0..L {
            state[l] = splitmix64(self.seed ^ splitmix64(pixels[l] ^ self.sample_hash));
            pixel_hash[l] = splitmix64(self.seed ^ splitmix64(pixels[l]));
        }
        std::array::from_fn(|l| Sampler {
            kind: self.kind,
            rng: Pcg::new(state[l]),
            pixel_hash: pixel_hash[l],
            index_reversed: self.index_reversed,
            strata: self.strata,
            in_count: self.in_count,
            grid: self.grid,
            dimension: 0,
        })
    }
}

impl Sampler {
    /// Sample `sample` of `count` in pixel `pixel`; `count` sizes the multijitter pattern and
    /// is not used by the other samplers.
    // Always inline: where the codegen partition put it apart from the render loop, the call
    // cost 0.7 % of a render's instructions, and `#[inline]` alone did not keep it there once
    // it set up the permutations' domains.
    #[inline(always)]
    pub fn new(kind: SamplerKind, seed: u64, pixel: u64, sample: u64, count: u32) -> Self {
        let [sampler] = SampleSamplers::new(kind, seed, sample, count).at_each([pixel]);
        sampler
    }

    #[inline]
    pub fn get1(&mut self) -> f32 {
        if self.kind == SamplerKind::Independent || self.dimension >= STRATIFIED_DIMENSIONS {
            return self.rng.next_f32();
        }
        let keys = self.next_keys();
        let (shuffle, sx) = (keys.shuffle(), keys.sx());
        if self.kind == SamplerKind::Multijitter {
            // One sample in each of `count` strata.
            let [stratum] = self.strata.kensler_permute([self.in_count], [shuffle], [keys.rotations()[0]]);
            return ((stratum as f32 + self.rng.next_f32()) / self.strata.len as f32).min(ONE_MINUS_EPSILON);
        }
        to_unit(laine_karras(self.shuffled_index(shuffle), sx).reverse_bits())
    }

    #[inline(always)]
    pub fn get2(&mut self) -> Vec2 {
        if self.kind == SamplerKind::Independent || self.dimension >= STRATIFIED_DIMENSIONS {
            return Vec2::new(self.rng.next_f32(), self.rng.next_f32());
        }
        let keys = self.next_keys();
        if self.kind == SamplerKind::Multijitter {
            return self.multijitter(keys);
        }
        let (shuffle, sx, sy) = (keys.shuffle(), keys.sx(), keys.sy());
        let i = self.shuffled_index(shuffle);
        // Owen scrambling is reverse ∘ Laine–Karras ∘ reverse; the first dimension is the
        // reversed index, so its inner reversal cancels, and the second's tables are stored
        // reversed.
        let x = laine_karras(i, sx).reverse_bits();
        let y = laine_karras(sobol_second_dimension_reversed(i), sy).reverse_bits();
        Vec2::new(to_unit(x), to_unit(y))
    }

    /// Kensler's `cmj` (`Grid::fine_cells`), then jitter, from PCG (Mitsuba's too), which is
    /// cheaper than Kensler's hash of the index.
    #[inline(always)]
    fn multijitter(&mut self, keys: Keys) -> Vec2 {
        let [fine] = self.grid.fine_cells([keys]);
        let jitter = [self.rng.next_f32(), self.rng.next_f32()];
        self.grid.jitter(fine, jitter)
    }

    /// `get2` of the samplers `samplers[i]` for each i in `which`, in order, into `out`
    /// (cleared first), for samplers of one sample index and count at one dimension: a
    /// wave's (`crate::wave`), whose paths are one sample of many pixels and draw in step.
    /// The numbers are `get2`'s; but `LANES` samplers at a time take their hashes and their
    /// PCG steps together, one a lane, which each instruction set's copy of the render loop
    /// (`isa`) compiles to its vectors.
    #[inline(always)]
    pub(crate) fn get2_each(samplers: &mut [Sampler], which: &[u32], out: &mut Vec<Vec2>) {
        out.clear();
        let Some(&first) = which.first() else { return };
        let first = &samplers[first as usize];
        let (kind, dimension, grid) = (first.kind, first.dimension, first.grid);
        debug_assert!(which.iter().all(|&i| {
            let s = &samplers[i as usize];
            (s.kind, s.dimension, s.grid) == (kind, dimension, grid)
        }));
        let stratified = kind != SamplerKind::Independent && dimension < STRATIFIED_DIMENSIONS;
        if stratified && kind == SamplerKind::Sobol {
            for &i in which {
                out.push(samplers[i as usize].get2());
            }
            return;
        }
        let mut chunks = which.chunks_exact(LANES);
        for chunk in &mut chunks {
            let mut rngs = [Pcg { state: 0 }; LANES];
            for (rng, &i) in rngs.iter_mut().zip(chunk) {
                *rng = samplers[i as usize].rng;
            }
            let jitter = Pcg::next_f32_pairs(&mut rngs);
            if stratified {
                let mut keys = [Keys(0); LANES];
                for (key, &i) in keys.iter_mut().zip(chunk) {
                    *key = Keys::of(samplers[i as usize].pixel_hash, dimension);
                }
                let fine = grid.fine_cells(keys);
                // Gathered, then added at once: pushed lane by lane, each push checked the
                // vector's room (1.4 % of a bunny-ground render's instructions).
                let mut points = [Vec2::ZERO; LANES];
                for l in 0..LANES {
                    points[l] = grid.jitter(fine[l], jitter[l]);
                }
                out.extend_from_slice(&points);
            } else {
                out.extend_from_slice(&jitter.map(|[x, y]| Vec2::new(x, y)));
            }
            for (rng, &i) in rngs.into_iter().zip(chunk) {
                let sampler = &mut samplers[i as usize];
                sampler.rng = rng;
                sampler.dimension += 1;
            }
        }
        for &i in chunks.remainder() {
            out.push(samplers[i as usize].get2());
        }
    }

    /// The sample index, Owen-scrambled as a fraction: a permutation within every aligned
    /// power-of-two block of indices, so the first 2^m samples stay a whole Sobol block.
    #[inline]
    fn shuffled_index(&self, seed: u32) -> u32 {
        laine_karras(self.index_reversed, seed).reverse_bits()
    }

    /// The next dimension's keys.
    #[inline]
    fn next_keys(&mut self) -> Keys {
        let keys = Keys::of(self.pixel_hash, self.dimension);
        self.dimension += 1;
        keys
    }
}

impl Grid {
    /// Kensler's `cmj` for `L` samples of this grid's index, each with its pixel's keys for
    /// the dimension, one a lane: each sample's cell (col, row) of the m × n grid, by a
    /// permutation of the pixel's samples over the cells; within it, the fine column is a
    /// permutation of the rows, the same for every column, and the fine row one of the
    /// columns, the same for every row ("correlated"), so that the pixel's points fall one to
    /// each fine column and fine row. The point's cell of the m·n × m·n fine grid.
    #[inline(always)]
    fn fine_cells<const L: usize>(&self, keys: [Keys; L]) -> [[u32; 2]; L] {
        let (m, n) = (self.columns.len, self.rows.len);
        let (mut shuffle, mut sx, mut sy) = ([0; L], [0; L], [0; L]);
        let (mut cell_rotation, mut row_rotation) = ([0; L], [0; L]);
        for l in 0..L {
            (shuffle[l], sx[l], sy[l]) = (keys[l].shuffle(), keys[l].sx(), keys[l].sy());
            [cell_rotation[l], row_rotation[l]] = keys[l].rotations();
        }
        let cell = self.cells.kensler_permute([self.in_grid; L], shuffle, cell_rotation);
        let (mut col, mut row) = ([0; L], [0; L]);
        for l in 0..L {
            (col[l], row[l]) = (cell[l] & (m - 1), cell[l] >> self.log2_m);
        }
        let fine_x = self.rows.fine_permute(row, sx, row_rotation);
        // m is a power of two, whose permutation takes no rotation.
        let fine_y = self.columns.fine_permute(col, sy, [0; L]);
        let mut fine = [[0; 2]; L];
        for l in 0..L {
            // (col + fine_x / n) / m, and likewise y, over the m·n fine columns and rows.
            fine[l] = [col[l] * n + fine_x[l], row[l] * m + fine_y[l]];
        }
        fine
    }

    /// The point `jitter` places within cell `fine` of the fine grid.
    #[inline(always)]
    fn jitter(&self, [fx, fy]: [u32; 2], [jx, jy]: [f32; 2]) -> Vec2 {
        let x = (fx as f32 + jx) * self.inv_cells;
        let y = (fy as f32 + jy) * self.inv_cells;
        Vec2::new(x.min(ONE_MINUS_EPSILON), y.min(ONE_MINUS_EPSILON))
    }
}

/// PCG32 (O'Neill's XSH RR output of a 64-bit LCG), number for number rand_pcg's `Pcg32`
/// with rand's f32 from its top 24 bits (`tests::pcg_draws_rand_pcgs_numbers`). Written out
/// so that a batch of samplers steps their states one a lane (`Sampler::get2_each`):
/// rand_pcg keeps its state private.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pcg {
    state: u64,
}

impl Pcg {
    const MULTIPLIER: u64 = 6_364_136_223_846_793_005;
    /// rand_pcg's `Pcg32::new(_, 0x0a02_bdbf_7bb3_c0a7)`'s stream, shifted and made odd.
    const INCREMENT: u64 = (0x0a02_bdbf_7bb3_c0a7 << 1) | 1;

    /// As `Pcg32::new(state, 0x0a02_bdbf_7bb3_c0a7)`: the state moved on by the increment,
    /// then one step.
    #[inline(always)]
    fn new(state: u64) -> Self {
        Pcg { state: state.wrapping_add(Self::INCREMENT).wrapping_mul(Self::MULTIPLIER).wrapping_add(Self::INCREMENT) }
    }

    #[inline(always)]
    fn next_u32(&mut self) -> u32 {
        let state = self.state;
        self.state = state.wrapping_mul(Self::MULTIPLIER).wrapping_add(Self::INCREMENT);
        let xsh = (((state >> 18) ^ state) >> 27) as u32;
        xsh.rotate_right((state >> 59) as u32)
    }

    /// A number in [0, 1) from the top 24 bits of the next.
    #[inline(always)]
    fn next_f32(&mut self) -> f32 {
        (1.0 / (1u32 << 24) as f32) * (self.next_u32() >> 8) as f32
    }

    /// Two numbers of each of `L` generators, one a lane.
    #[inline(always)]
    fn next_f32_pairs<const L: usize>(rngs: &mut [Pcg; L]) -> [[f32; 2]; L] {
        let mut out = [[0.0; 2]; L];
        for l in 0..L {
            out[l][0] = rngs[l].next_f32();
        }
        for l in 0..L {
            out[l][1] = rngs[l].next_f32();
        }
        out
    }
}

/// The hash of (seed, pixel, dimension) that keys one dimension's permutations and scrambles.
#[derive(Clone, Copy, Debug)]
struct Keys(u64);

impl Keys {
    /// The keys of `dimension` of the pixel whose hash is `pixel_hash`.
    #[inline(always)]
    fn of(pixel_hash: u64, dimension: u64) -> Self {
        Keys(splitmix64(pixel_hash ^ dimension.wrapping_mul(0x9e37_79b9_7f4a_7c15)))
    }

    /// The sample index's shuffle (Sobol) or the cells' and strata's permutation (multijitter).
    #[inline(always)]
    fn shuffle(self) -> u32 {
        self.0 as u32
    }
    /// The x scramble (Sobol) or the fine columns' permutation (multijitter).
    #[inline(always)]
    fn sx(self) -> u32 {
        (self.0 >> 32) as u32
    }
    /// The y scramble, or the fine rows' permutation.
    #[inline(always)]
    fn sy(self) -> u32 {
        (self.0.wrapping_mul(0xd6e8_feb8_6659_fd93) >> 32) as u32
    }
    /// The final rotations of multijitter's cell (or stratum) and fine-column permutations,
    /// from a second hash: what makes each sample's cell uniform is a rotation independent of
    /// the permutation it rotates. Taken from the permutation's own key, as Kensler's
    /// (i + seed) mod len and an earlier Lemire reduction of the seed's top bits were, it left
    /// some cells more often empty than others: 9 spp, 9 samples over 10 cells, put 1.5 % too
    /// few in one row of cells (tests/sampler.rs).
    #[inline(always)]
    fn rotations(self) -> [u32; 2] {
        let g = splitmix64(self.0);
        [g as u32, (g >> 32) as u32]
    }
}

/// A length the hashed permutations below take, with what they need of it worked out once a
/// sample instead of at every call: the mask of its bits and, for a power of two, half their
/// number.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Domain {
    len: u32,
    mask: u32,
    /// Zero where len is not a power of two.
    half_bits: u32,
}

impl Domain {
    /// For len ≥ 1.
    fn new(len: u32) -> Self {
        let mask = u32::MAX.checked_shr((len - 1).leading_zeros()).unwrap_or(0);
        // `trailing_zeros` (one instruction) where `mask.count_ones()`, its equal, is fifteen:
        // baseline x86-64 has no popcount.
        let half_bits = if len.is_power_of_two() { len.trailing_zeros() / 2 + 1 } else { 0 };
        Domain { len, mask, half_bits }
    }

    /// Kensler's hashed permutation of 0..len, keyed by `seed`: a bijection on the next power
    /// of two, repeated (cycle walking) until the value falls below len, then rotated by a
    /// number in 0..len drawn from `rotation`, which must be independent of `seed`. For `L`
    /// indices and keys at once, one a lane: a lane that has fallen below len keeps its
    /// value while the others walk on.
    #[inline(always)]
    fn kensler_permute<const L: usize>(&self, mut i: [u32; L], seed: [u32; L], rotation: [u32; L]) -> [u32; L] {
        let (len, w) = (self.len, self.mask);
        let mut out = [0; L];
        let mut done = [false; L];
        loop {
            let mut all = true;
            for l in 0..L {
                let (mut v, seed) = (i[l], seed[l]);
                v ^= seed;
                v = v.wrapping_mul(0xe170_893d);
                v ^= seed >> 16;
                v ^= (v & w) >> 4;
                v ^= seed >> 8;
                v = v.wrapping_mul(0x0929_eb3f);
                v ^= seed >> 23;
                v ^= (v & w) >> 1;
                v = v.wrapping_mul(1 | seed >> 27);
                v = v.wrapping_mul(0x6935_fa69);
                v ^= (v & w) >> 11;
                v = v.wrapping_mul(0x74dc_b303);
                v ^= (v & w) >> 2;
                v = v.wrapping_mul(0x9e50_1cc3);
                v ^= (v & w) >> 2;
                v = v.wrapping_mul(0xc860_a3df);
                v &= w;
                v ^= v >> 5;
                i[l] = v;
                // The rotation by a multiply and shift (Lemire's reduction): no division.
                let r = ((rotation[l] as u64 * len as u64) >> 32) as u32;
                let rotated = if v + r >= len { v + r - len } else { v + r };
                let fits = v < len;
                out[l] = if fits && !done[l] { rotated } else { out[l] };
                done[l] |= fits;
                all &= done[l];
            }
            if all {
                return out;
            }
        }
    }

    /// A hashed permutation of 0..len for the fine columns and rows, where a power-of-two len
    /// is the usual case: xors with the seed, multiplications by odd numbers and xor-shifts,
    /// each a bijection on the index's bits, in place of Kensler's nine multiplications; other
    /// lens take his. Its two multiplications cost a third of his, and with it the bench
    /// scenes' error at 64 spp fell by 1.5–9 % on seven of eight, rising 0.6 % on the eighth
    /// (docs/steps.md, by `bash bench/peers/run.sh --equal-error`). The
    /// cells' shuffle keeps Kensler's hash: it pairs one dimension pair's points with
    /// another's, and a cheaper hash there lowered one bench scene's error and raised
    /// another's. One a lane, as `kensler_permute`.
    #[inline(always)]
    fn fine_permute<const L: usize>(&self, i: [u32; L], seed: [u32; L], rotation: [u32; L]) -> [u32; L] {
        if self.half_bits == 0 {
            return self.kensler_permute(i, seed, rotation);
        }
        let w = self.mask;
        let mut out = [0; L];
        for l in 0..L {
            let seed = seed[l];
            let mut p = (i[l] ^ seed) & w;
            p = p.wrapping_mul(seed >> 16 | 1) & w;
            p ^= p >> self.half_bits;
            p = (p.wrapping_mul(0x2c1b_3c6d) ^ (seed >> 8)) & w;
            p ^= p >> 1;
            out[l] = p.wrapping_mul(0x297a_2d39) & w;
        }
        out
    }
}

#[inline(always)]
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
    t[0][(i & 0xff) as usize]
        ^ t[1][((i >> 8) & 0xff) as usize]
        ^ t[2][((i >> 16) & 0xff) as usize]
        ^ t[3][(i >> 24) as usize]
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

    fn pixel_points(kind: SamplerKind, pixel: u64, n: u32, skip_dimensions: u32) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let mut s = Sampler::new(kind, 7, pixel, k as u64, n);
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
                let points = pixel_points(SamplerKind::Sobol, pixel, 1 << m, dims);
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

    /// `count` multijitter points of one pixel fall in distinct cells of its m × n grid (in all
    /// of them when m·n = count), and in distinct columns and rows of the fine (m·n)² grid, in
    /// every dimension pair: for power-of-two counts, square and not, and counts that leave
    /// cells empty (50 of 4 × 13; 7 of 2 × 4; 1).
    #[test]
    fn multijitter_points_of_a_pixel_take_distinct_cells_columns_and_rows() {
        for (count, m, n) in
            [(64u32, 8u32, 8u32), (32, 4, 8), (256, 16, 16), (48, 4, 12), (50, 4, 13), (7, 2, 4), (1, 1, 1)]
        {
            for (pixel, dims) in [(3, 0), (11, 1), (12345, 5)] {
                let points = pixel_points(SamplerKind::Multijitter, pixel, count, dims);
                let cells = m * n;
                let index = |u: f32, k: u32| (u * k as f32) as u32;
                let distinct = |mut v: Vec<u32>| {
                    v.sort_unstable();
                    v.windows(2).all(|w| w[0] != w[1])
                };
                let cell: Vec<u32> = points.iter().map(|p| index(p.y, n) * m + index(p.x, m)).collect();
                assert!(
                    cell.iter().all(|&c| c < cells) && distinct(cell),
                    "count {count}, pixel {pixel}, dims {dims}: cells"
                );
                assert!(
                    distinct(points.iter().map(|p| index(p.x, cells)).collect()),
                    "count {count}, dims {dims}: columns"
                );
                assert!(
                    distinct(points.iter().map(|p| index(p.y, cells)).collect()),
                    "count {count}, dims {dims}: rows"
                );
                assert!(points.iter().all(|p| (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y)));
            }
        }
    }

    /// In 1D, `count` multijitter numbers of a pixel take one each of `count` strata.
    #[test]
    fn multijitter_numbers_of_a_pixel_are_stratified_in_1d() {
        for count in [1u32, 7, 64, 100] {
            let mut strata: Vec<u32> = (0..count)
                .map(|k| {
                    let mut s = Sampler::new(SamplerKind::Multijitter, 3, 99, k as u64, count);
                    s.get2();
                    (s.get1() * count as f32) as u32
                })
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..count).collect::<Vec<_>>(), "count {count}");
        }
    }

    /// Kensler's permutation is a bijection of 0..len for every len, whatever the seed.
    #[test]
    fn kensler_permute_is_a_permutation() {
        for len in 1..=300u32 {
            assert_permutes(
                |i, len, seed| Domain::new(len).kensler_permute([i], [seed], [seed.rotate_left(13)])[0],
                len,
            );
        }
    }

    /// Every power of two up to the pattern's largest side (2^12 of 4096²), and others.
    #[test]
    fn fine_permute_is_a_permutation() {
        for len in (0..=12).map(|k| 1u32 << k).chain([3, 5, 48, 100]) {
            assert_permutes(|i, len, seed| Domain::new(len).fine_permute([i], [seed], [seed.rotate_left(13)])[0], len);
        }
    }

    fn assert_permutes(permute: fn(u32, u32, u32) -> u32, len: u32) {
        for seed in [0u32, 1, 0x9e37_79b9, 0x0001_0000, u32::MAX] {
            let mut seen = vec![false; len as usize];
            for i in 0..len {
                let j = permute(i, len, seed) as usize;
                assert!(j < len as usize && !seen[j], "len {len}, seed {seed:#x}, i {i}");
                seen[j] = true;
            }
        }
    }

    /// The second dimension's tables against the matrix applied bit by bit.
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

    /// Over many pixels each coordinate is uniform (what unbiasedness needs): the mean of
    /// u, u² and of u·v across pairs match 1/2, 1/3 and 1/4 within 5 standard errors. For
    /// both stratified samplers, and for a multijitter count (13) whose grid (2 × 7) has a cell
    /// no sample takes: which one must vary from pixel to pixel.
    #[test]
    fn stratified_numbers_are_uniform_and_pairs_are_uncorrelated_across_pixels() {
        for (kind, samples) in
            [(SamplerKind::Sobol, 16), (SamplerKind::Multijitter, 16), (SamplerKind::Multijitter, 13)]
        {
            let n = 200_000u64;
            let (mut m1, mut m2, mut cross) = (0.0f64, 0.0f64, 0.0f64);
            for pixel in 0..n {
                let mut s = Sampler::new(kind, 1, pixel, pixel % samples as u64, samples);
                let (a, b) = (s.get2(), s.get1());
                m1 += a.x as f64 + a.y as f64 + b as f64;
                m2 += (a.x * a.x) as f64 + (a.y * a.y) as f64 + (b * b) as f64;
                cross += (a.x * b) as f64;
            }
            let count = 3.0 * n as f64;
            // Standard errors: u has variance 1/12, u² has 4/45, u·v has 7/144.
            assert!((m1 / count - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / count).sqrt(), "{kind:?} {samples}: mean");
            assert!(
                (m2 / count - 1.0 / 3.0).abs() < 5.0 * (4.0f64 / 45.0 / count).sqrt(),
                "{kind:?} {samples}: second moment"
            );
            assert!(
                (cross / n as f64 - 0.25).abs() < 5.0 * (7.0f64 / 144.0 / n as f64).sqrt(),
                "{kind:?} {samples}: correlation"
            );
        }
    }

    /// `Pcg` draws rand_pcg's `Pcg32` numbers, and rand's f32 of them, from the same seeds.
    #[test]
    fn pcg_draws_rand_pcgs_numbers() {
        use rand::Rng;
        for seed in [0u64, 1, 0xdead_beef, u64::MAX, splitmix64(42)] {
            let (mut ours, mut theirs) = (Pcg::new(seed), rand_pcg::Pcg32::new(seed, 0x0a02_bdbf_7bb3_c0a7));
            for _ in 0..1000 {
                assert_eq!(ours.next_u32(), theirs.random::<u32>());
                assert_eq!(ours.next_f32().to_bits(), theirs.random::<f32>().to_bits());
            }
        }
    }

    /// `get2_each` draws what `get2` draws, sampler by sampler, at every dimension (the
    /// stratified ones and those past them), for every kind, for counts of samplers that do
    /// and do not fill whole batches of lanes, and for sample counts whose multijitter grid
    /// is a power of two (64) or is not (9: cycle walking).
    #[test]
    fn get2_each_draws_what_get2_draws() {
        for kind in [SamplerKind::Multijitter, SamplerKind::Sobol, SamplerKind::Independent] {
            for (spp, k) in [(64u32, 5u64), (9, 7), (1, 0)] {
                for n in [1usize, 7, 8, 29] {
                    let make =
                        || -> Vec<Sampler> { (0..n).map(|p| Sampler::new(kind, 3, 100 + p as u64, k, spp)).collect() };
                    let (mut each, mut one) = (make(), make());
                    // Every other sampler, in an order not their own, as a wave's live list.
                    let which: Vec<u32> = (0..n as u32).rev().step_by(2).collect();
                    let mut out = Vec::new();
                    for dimension in 0..12 {
                        Sampler::get2_each(&mut each, &which, &mut out);
                        let expected: Vec<Vec2> = which.iter().map(|&i| one[i as usize].get2()).collect();
                        assert_eq!(out, expected, "{kind:?} spp {spp} n {n} dimension {dimension}");
                    }
                }
            }
        }
    }
}
