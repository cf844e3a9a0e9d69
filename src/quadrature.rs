//! Deterministic adaptive cubature, for measuring the BRDF without Monte Carlo noise.
//!
//! Global adaptive Gauss–Legendre: each cell is integrated by a 4×4 product rule and by the
//! same rule on its four quarters; the difference is the cell's error estimate, and the cell
//! with the largest estimate is split next until the total estimate is below the tolerance
//! or the budget of splits is spent. The reported error is that a-posteriori estimate (the
//! standard one of adaptive quadrature), not a proof; the tests check it against integrals
//! with known values.

use glam::{DVec2, DVec3};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// An integral and the estimate of its absolute error (largest over the three channels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub value: DVec3,
    pub error: f64,
}

/// Gauss–Legendre nodes and weights on [0, 1], 4 points: exact for degree 7.
const GL4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Integrates a function of one variable on [a, b] by 8-point Gauss–Legendre: exact for
/// polynomials of degree <= 15 (the diffuse term of eq. 5 is one of degree 6 in cos θ).
pub fn gauss_legendre_8(a: f64, b: f64, mut f: impl FnMut(f64) -> DVec3) -> DVec3 {
    const X: [f64; 4] =
        [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
    const W: [f64; 4] =
        [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut sum = DVec3::ZERO;
    for (x, w) in X.iter().zip(W) {
        sum += w * (f(mid - half * x) + f(mid + half * x));
    }
    half * sum
}

struct Cell {
    lo: DVec2,
    hi: DVec2,
    /// The value from the cell's quarters, and how far it is from the cell's own rule.
    value: DVec3,
    error: f64,
}

impl PartialEq for Cell {
    fn eq(&self, other: &Self) -> bool {
        self.error == other.error
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Cell {
    fn cmp(&self, other: &Self) -> Ordering {
        self.error.total_cmp(&other.error)
    }
}

fn product_rule(f: &mut impl FnMut(DVec2) -> DVec3, lo: DVec2, hi: DVec2) -> DVec3 {
    let size = hi - lo;
    let mut sum = DVec3::ZERO;
    for (x, wx) in GL4 {
        for (y, wy) in GL4 {
            sum += (wx * wy) * f(lo + size * DVec2::new(x, y));
        }
    }
    sum * (size.x * size.y)
}

fn quarters(lo: DVec2, hi: DVec2) -> [(DVec2, DVec2); 4] {
    let mid = 0.5 * (lo + hi);
    [
        (lo, mid),
        (DVec2::new(mid.x, lo.y), DVec2::new(hi.x, mid.y)),
        (DVec2::new(lo.x, mid.y), DVec2::new(mid.x, hi.y)),
        (mid, hi),
    ]
}

fn refine(f: &mut impl FnMut(DVec2) -> DVec3, lo: DVec2, hi: DVec2, coarse: DVec3) -> Cell {
    let value = quarters(lo, hi).into_iter().map(|(a, b)| product_rule(f, a, b)).sum::<DVec3>();
    Cell { lo, hi, value, error: (value - coarse).abs().max_element() }
}

/// Integrates `f` over the union of `cells` (rectangles), to an absolute error estimate of
/// `tolerance` or until there are `max_cells` cells (each costs 80 evaluations of `f`).
/// Like any adaptive rule it only refines what its nodes see: the starting cells must
/// resolve the integrand's features (the callers choose coordinates where they do).
pub fn integrate_2d(
    mut f: impl FnMut(DVec2) -> DVec3,
    cells: &[(DVec2, DVec2)],
    tolerance: f64,
    max_cells: usize,
) -> Estimate {
    let mut heap: BinaryHeap<Cell> = cells
        .iter()
        .map(|&(lo, hi)| {
            let coarse = product_rule(&mut f, lo, hi);
            refine(&mut f, lo, hi, coarse)
        })
        .collect();
    while heap.len() < max_cells && heap.iter().map(|c| c.error).sum::<f64>() > tolerance {
        // Split the worst cell and the next ones with it, so the sum above is taken rarely.
        for _ in 0..heap.len().div_ceil(8) {
            let Some(worst) = heap.pop() else { break };
            for (lo, hi) in quarters(worst.lo, worst.hi) {
                let coarse = product_rule(&mut f, lo, hi);
                heap.push(refine(&mut f, lo, hi, coarse));
            }
        }
    }
    Estimate { value: heap.iter().map(|c| c.value).sum(), error: heap.iter().map(|c| c.error).sum() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_8_is_exact_for_degree_15() {
        let v = gauss_legendre_8(0.0, 2.0, |x| DVec3::splat(x.powi(15)));
        assert!((v.x - 2f64.powi(16) / 16.0).abs() < 1e-9 * v.x);
    }

    #[test]
    fn cubature_converges_on_a_kink_and_its_error_estimate_covers_the_truth() {
        // ∫∫ max(x + y - 1, 0) over the unit square = 1/6, with a kink along x + y = 1.
        let e = integrate_2d(|p| DVec3::splat((p.x + p.y - 1.0).max(0.0)), &[(DVec2::ZERO, DVec2::ONE)], 1e-9, 4000);
        let truth = 1.0 / 6.0;
        assert!((e.value.x - truth).abs() <= e.error.max(1e-12), "{e:?}");
        assert!(e.error < 1e-8, "{e:?}");
    }

    #[test]
    fn cubature_refines_a_narrow_peak_its_starting_cells_see() {
        // A Gaussian of width 0.02 integrates to 2π σ²; the starting nodes are ~0.03 apart.
        let s = 0.02;
        let e = integrate_2d(
            |p| DVec3::splat((-(p - DVec2::new(0.3, 0.6)).length_squared() / (2.0 * s * s)).exp()),
            &[(DVec2::ZERO, DVec2::ONE)],
            1e-12,
            4000,
        );
        let truth = 2.0 * std::f64::consts::PI * s * s;
        assert!((e.value.x / truth - 1.0).abs() < 1e-6, "{e:?}");
    }
}
