//! Every sampler is unbiased, at every sample count a render may take, in every dimension it
//! stratifies: the mean over 10⁵ pixels of each pixel's estimate of a known integral, by a
//! z-test against the exact value.
//!
//! A path draws its stratified numbers as 7 two-dimensional calls and one one-dimensional call
//! (the film position; the first three interactions' light and BRDF samples; the third's
//! roulette number: `sampler::STRATIFIED_DIMENSIONS`). Each sample of each pixel draws the same
//! 8 calls here, and each 2D call integrates indicator boxes (the thin stripes where a
//! stratified pattern's cells can be miscounted, and a box of other sides), a diagonal half
//! plane and a smooth function; the 1D call a stripe and a square.
//!
//! The statistic: pixels are independent (their numbers are hashed from the pixel), so the
//! mean of N pixel estimates has standard error s/√N, s the pixel estimates' sample standard
//! deviation. z = (mean − exact)/se, with se floored at 1e-7 for estimates that stratification
//! makes exact (a stripe of whole strata), where f32 rounding alone moves the mean. Šidák's
//! correction over all (sampler, spp, call, function) tests holds the chance that a correct
//! sampler fails anywhere to 1 %. At 10⁵ pixels a bias of 0.05 % of a stripe's 0.2 is
//! z ≈ 1–3 for the stratified samplers' small spread; multijitter's −1.35 % at 9 spp, which
//! this test was written to catch, was z ≈ −37.

use glam::Vec2;
use lobe::compare::sidak_z;
use lobe::sampler::{Sampler, SamplerKind};
use rayon::prelude::*;

const PIXELS: u64 = 100_000;
const MAX_SPP: u32 = 64;
const SEED: u64 = 11;
const CALLS_2D: usize = 7;

/// A function over a call's numbers, with its exact integral over the unit square or interval.
struct Integrand<T> {
    name: &'static str,
    f: fn(T) -> f32,
    exact: f64,
}

fn indicator(inside: bool) -> f32 {
    inside as u8 as f32
}

const STRIPE: std::ops::Range<f32> = 0.6..0.8;

const FUNCTIONS_2D: [Integrand<Vec2>; 5] = [
    Integrand { name: "x in [0.6, 0.8)", f: |u| indicator(STRIPE.contains(&u.x)), exact: 0.2 },
    Integrand { name: "y in [0.6, 0.8)", f: |u| indicator(STRIPE.contains(&u.y)), exact: 0.2 },
    Integrand {
        name: "[0.1, 0.45) x [0.3, 0.85)",
        f: |u| indicator((0.1..0.45).contains(&u.x) && (0.3..0.85).contains(&u.y)),
        exact: 0.35 * 0.55,
    },
    Integrand { name: "x + y < 0.7", f: |u| indicator(u.x + u.y < 0.7), exact: 0.245 },
    Integrand { name: "x y", f: |u| u.x * u.y, exact: 0.25 },
];
const FUNCTIONS_1D: [Integrand<f32>; 2] = [
    Integrand { name: "u in [0.6, 0.8)", f: |u| indicator(STRIPE.contains(&u)), exact: 0.2 },
    Integrand { name: "u^2", f: |u| u * u, exact: 1.0 / 3.0 },
];
const TESTS: usize = CALLS_2D * FUNCTIONS_2D.len() + FUNCTIONS_1D.len();

/// Sums over pixels of each test's pixel estimate and of its square.
#[derive(Clone)]
struct Moments {
    sum: Vec<f64>,
    sum2: Vec<f64>,
}

impl Moments {
    fn zero() -> Self {
        Moments { sum: vec![0.0; TESTS], sum2: vec![0.0; TESTS] }
    }
    fn add(mut self, o: Moments) -> Self {
        for k in 0..TESTS {
            self.sum[k] += o.sum[k];
            self.sum2[k] += o.sum2[k];
        }
        self
    }
}

fn moments(kind: SamplerKind, spp: u32) -> Moments {
    (0..PIXELS)
        .into_par_iter()
        .fold(Moments::zero, |mut m, pixel| {
            let mut estimate = [0.0f32; TESTS];
            for k in 0..spp {
                let mut s = Sampler::new(kind, SEED, pixel, k as u64, spp);
                for call in 0..CALLS_2D {
                    let u = s.get2();
                    for (j, g) in FUNCTIONS_2D.iter().enumerate() {
                        estimate[call * FUNCTIONS_2D.len() + j] += (g.f)(u);
                    }
                }
                let u = s.get1();
                for (j, g) in FUNCTIONS_1D.iter().enumerate() {
                    estimate[CALLS_2D * FUNCTIONS_2D.len() + j] += (g.f)(u);
                }
            }
            for (k, e) in estimate.iter().enumerate() {
                let e = *e as f64 / spp as f64;
                m.sum[k] += e;
                m.sum2[k] += e * e;
            }
            m
        })
        .reduce(Moments::zero, Moments::add)
}

fn test_name(k: usize) -> String {
    if k < CALLS_2D * FUNCTIONS_2D.len() {
        format!("call {} (2D): {}", k / FUNCTIONS_2D.len(), FUNCTIONS_2D[k % FUNCTIONS_2D.len()].name)
    } else {
        format!("call {} (1D): {}", CALLS_2D, FUNCTIONS_1D[k - CALLS_2D * FUNCTIONS_2D.len()].name)
    }
}

fn exact(k: usize) -> f64 {
    if k < CALLS_2D * FUNCTIONS_2D.len() {
        FUNCTIONS_2D[k % FUNCTIONS_2D.len()].exact
    } else {
        FUNCTIONS_1D[k - CALLS_2D * FUNCTIONS_2D.len()].exact
    }
}

/// The largest |z| of a sampler's tests at one spp, and which test it was.
fn worst(kind: SamplerKind, spp: u32) -> (f64, String) {
    let m = moments(kind, spp);
    let n = PIXELS as f64;
    (0..TESTS)
        .map(|k| {
            let mean = m.sum[k] / n;
            let var = ((m.sum2[k] - m.sum[k] * m.sum[k] / n) / (n - 1.0)).max(0.0);
            let se = (var / n + 1e-14).sqrt();
            let z = (mean - exact(k)) / se;
            (z, format!("{}: mean {mean:.6} against {:.6}", test_name(k), exact(k)))
        })
        .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()))
        .unwrap()
}

#[test]
fn every_sampler_is_unbiased_at_every_spp_in_every_stratified_dimension() {
    let tests = SamplerKind::ALL.len() * MAX_SPP as usize * TESTS;
    let threshold = sidak_z(0.01, tests);
    let mut failures = Vec::new();
    for (name, kind) in SamplerKind::ALL {
        for spp in 1..=MAX_SPP {
            let (z, what) = worst(kind, spp);
            if z.is_nan() || z.abs() > threshold {
                failures.push(format!("{name} at {spp} spp, {what}: z = {z:.1}"));
            }
        }
    }
    assert!(failures.is_empty(), "|z| > {threshold:.2}:\n{}", failures.join("\n"));
}
