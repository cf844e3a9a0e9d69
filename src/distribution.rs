//! Piecewise-constant distributions for importance sampling (lights by power, environment
//! texels by radiance), each sampler beside its pdf.

/// The bin a number fell in, and where in it, in [0, 1): what `sample_discrete` returns, the
/// position being a fresh uniform number for whatever the bin's choice leads to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    pub index: usize,
    pub u: f32,
}

/// A point of [0, 1) drawn by `Distribution1D::sample_continuous`, and its bin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point1 {
    pub x: f32,
    pub bin: usize,
}

/// A point of the unit square drawn by `Distribution2D::sample`, with its density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointSample {
    pub p: glam::Vec2,
    pub pdf: f32,
}

/// A piecewise-constant density on [0, 1) with `n` equal bins.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    func: Vec<f32>,
    /// cdf[i] = ∫ of the normalised density over [0, i/n); cdf[n] = 1.
    cdf: Vec<f32>,
    /// ∫ func over [0, 1) before normalisation.
    pub integral: f32,
}

impl Distribution1D {
    /// `func` must be non-negative; an all-zero `func` gives the uniform density.
    pub fn new(func: Vec<f32>) -> Self {
        let n = func.len();
        let mut cdf = vec![0.0f32; n + 1];
        let mut sum = 0.0f64;
        for (i, &f) in func.iter().enumerate() {
            sum += f as f64 / n as f64;
            cdf[i + 1] = sum as f32;
        }
        let integral = sum as f32;
        if integral > 0.0 {
            for c in &mut cdf[1..] {
                *c /= integral;
            }
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n as f32;
            }
        }
        cdf[n] = 1.0;
        Self { func, cdf, integral }
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }

    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// The bin holding `u` and `u`'s position within it.
    pub fn sample_discrete(&self, u: f32) -> Bin {
        if self.len() == 1 {
            // One bin, [0, 1): the search and the division by its width 1 change nothing.
            return Bin { index: 0, u: u.clamp(0.0, crate::sampling::ONE_MINUS_EPSILON) };
        }
        let i = self.cdf.partition_point(|&c| c <= u).saturating_sub(1).min(self.len() - 1);
        let width = self.cdf[i + 1] - self.cdf[i];
        let remapped =
            if width > 0.0 { ((u - self.cdf[i]) / width).clamp(0.0, crate::sampling::ONE_MINUS_EPSILON) } else { 0.5 };
        Bin { index: i, u: remapped }
    }

    /// The probability of bin `i`.
    pub fn discrete_pdf(&self, i: usize) -> f32 {
        self.cdf[i + 1] - self.cdf[i]
    }

    /// A point of [0, 1) with density `pdf`, and its bin.
    pub fn sample_continuous(&self, u: f32) -> Point1 {
        let Bin { index, u } = self.sample_discrete(u);
        Point1 { x: (index as f32 + u) / self.len() as f32, bin: index }
    }

    /// The density of `sample_continuous` at a point in bin `i`.
    pub fn pdf(&self, i: usize) -> f32 {
        self.discrete_pdf(i) * self.len() as f32
    }
}

/// A piecewise-constant density on [0, 1)²: a marginal over rows, a conditional per row.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// `func` in row-major order, `width` values per row.
    pub fn new(func: &[f32], width: usize) -> Self {
        let rows: Vec<Distribution1D> = func.chunks(width).map(|r| Distribution1D::new(r.to_vec())).collect();
        let marginal = Distribution1D::new(rows.iter().map(|r| r.integral).collect());
        Self { rows, marginal }
    }

    /// A point (x, y) of the unit square and its density.
    pub fn sample(&self, u: glam::Vec2) -> PointSample {
        let Point1 { x: y, bin: row } = self.marginal.sample_continuous(u.y);
        let Point1 { x, bin: col } = self.rows[row].sample_continuous(u.x);
        PointSample { p: glam::Vec2::new(x, y), pdf: self.marginal.pdf(row) * self.rows[row].pdf(col) }
    }

    pub fn pdf(&self, p: glam::Vec2) -> f32 {
        let row = ((p.y * self.rows.len() as f32) as usize).min(self.rows.len() - 1);
        let r = &self.rows[row];
        let col = ((p.x * r.len() as f32) as usize).min(r.len() - 1);
        self.marginal.pdf(row) * r.pdf(col)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discrete_probabilities_follow_the_weights_and_samples_invert_the_cdf() {
        let d = Distribution1D::new(vec![1.0, 0.0, 3.0]);
        assert!((d.discrete_pdf(0) - 0.25).abs() < 1e-6 && d.discrete_pdf(1) == 0.0);
        assert_eq!(d.sample_discrete(0.1).index, 0);
        assert_eq!(d.sample_discrete(0.3).index, 2);
        assert_eq!(d.sample_discrete(1.0 - f32::EPSILON).index, 2);
        let Point1 { x, bin: i } = d.sample_continuous(0.625);
        assert_eq!(i, 2);
        assert!((x - (2.0 + 0.5) / 3.0).abs() < 1e-6);
        assert!((d.pdf(2) - 2.25).abs() < 1e-6);
    }

    /// One bin (a scene's one light) hands its number on as it came, as the search and the
    /// division by the bin's width 1 would: the scenes of one light keep their bits.
    #[test]
    fn one_bin_hands_its_number_on() {
        for weight in [0.0, 1.0, 3.7e-3, 2.5e8] {
            let d = Distribution1D::new(vec![weight]);
            assert_eq!(d.discrete_pdf(0), 1.0, "{weight}");
            for k in 0..=1024 {
                let u = (k as f32 / 1024.0).min(crate::sampling::ONE_MINUS_EPSILON);
                assert_eq!(d.sample_discrete(u), Bin { index: 0, u }, "{weight}, {u}");
            }
        }
    }

    #[test]
    fn the_2d_density_integrates_to_one_and_matches_its_samples() {
        let func: Vec<f32> = (0..12).map(|i| (i % 5) as f32).collect();
        let d = Distribution2D::new(&func, 4);
        let mut total = 0.0;
        for j in 0..3 {
            for i in 0..4 {
                total += d.pdf(glam::Vec2::new((i as f32 + 0.5) / 4.0, (j as f32 + 0.5) / 3.0)) / 12.0;
            }
        }
        assert!((total - 1.0).abs() < 1e-5);
        let PointSample { p, pdf } = d.sample(glam::Vec2::new(0.3, 0.8));
        assert!((pdf - d.pdf(p)).abs() < 1e-5 && pdf > 0.0);
    }
}
