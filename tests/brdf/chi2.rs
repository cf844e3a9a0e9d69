//! χ² goodness of fit of every sampler against its own pdf, in the manner of Mitsuba 3's
//! `chi2.py` and pbrt-v4's tests: 10⁶ independent samples are binned on a grid, each cell's
//! expected count is the pdf integrated over it (Gauss–Legendre, 32×32 nodes per cell), cells
//! expecting fewer than 5 are pooled into one, and the fit is rejected when the χ² p-value
//! falls below a Šidák-corrected α: with TESTS tests in this file, α' = 1 - (1 - 0.01)^(1/TESTS),
//! so that the whole suite wrongly rejects a correct sampler with probability 0.01.
//!
//! Two domains: directions, on (cos θ, φ) cells of equal solid angle; and, for lobes too
//! sharp for a direction histogram, half vectors in the lobe-scaled plane
//! (a, b) = (h·u sqrt(nu + 1), h·v sqrt(nv + 1)), where every lobe is about a unit Gaussian.
//!
//! Each harness is shown to fail on a deliberately broken sampler: the two bugs known in
//! other implementations of this model (quadrants 2 and 4 with a shifted instead of a
//! mirrored azimuth; a pdf reported as D while the sampler draws D·cos θh).

use super::{ashikhmin_shirley, lambert, rng, view};
use glam::{DVec2, Vec2, Vec3};
use lobe::brdf::{AshikhminShirley, Material, Sampling};
use rand::Rng;
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::TAU;

const SAMPLES: usize = 1_000_000;
/// Every χ² test below, passing and failing: 9 + 6 + 2 + 5 + 2 + 2, for the Šidák correction.
const TESTS: usize = 24;
const MIN_EXPECTED: f64 = 5.0;

fn significance() -> f64 {
    1.0 - (1.0 - 0.01f64).powf(1.0 / TESTS as f64)
}

/// A grid over a rectangle of some 2-D parameterisation of the samples.
struct Grid {
    lo: DVec2,
    hi: DVec2,
    res: (usize, usize),
}

impl Grid {
    fn cell_of(&self, p: DVec2) -> Option<usize> {
        let t = (p - self.lo) / (self.hi - self.lo);
        if t.x < 0.0 || t.y < 0.0 || t.x >= 1.0 || t.y >= 1.0 {
            return None;
        }
        let i = ((t.x * self.res.0 as f64) as usize).min(self.res.0 - 1);
        let j = ((t.y * self.res.1 as f64) as usize).min(self.res.1 - 1);
        Some(j * self.res.0 + i)
    }

    /// ∫ density over each cell, by 8×8 Gauss–Legendre on each of 4×4 sub-cells: a grazing
    /// reflected lobe is squeezed in azimuth to a fraction of a cell, and a single 8×8 rule
    /// then misjudges the cell by ~15 % (seen at n = 400, θo = 89°).
    fn integrate(&self, density: impl Fn(DVec2) -> f64) -> Vec<f64> {
        const SUB: usize = 4;
        const X: [f64; 4] =
            [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
        const W: [f64; 4] =
            [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];
        let nodes: Vec<(f64, f64)> = (0..SUB)
            .flat_map(|k| {
                X.iter().zip(W).flat_map(move |(&x, w)| {
                    let (lo, size) = (k as f64 / SUB as f64, 1.0 / SUB as f64);
                    [(lo + size * (0.5 - 0.5 * x), size * 0.5 * w), (lo + size * (0.5 + 0.5 * x), size * 0.5 * w)]
                })
            })
            .collect();
        let size = (self.hi - self.lo) / DVec2::new(self.res.0 as f64, self.res.1 as f64);
        let mut out = Vec::with_capacity(self.res.0 * self.res.1);
        for j in 0..self.res.1 {
            for i in 0..self.res.0 {
                let corner = self.lo + size * DVec2::new(i as f64, j as f64);
                let mut sum = 0.0;
                for &(x, wx) in &nodes {
                    for &(y, wy) in &nodes {
                        sum += wx * wy * density(corner + size * DVec2::new(x, y));
                    }
                }
                out.push(sum * size.x * size.y);
            }
        }
        out
    }
}

/// The p-value of observed counts against expected probabilities (times SAMPLES).
fn p_value(observed: &[u64], expected_probability: &[f64]) -> f64 {
    let mut cells: Vec<(f64, f64)> =
        observed.iter().zip(expected_probability).map(|(&o, &p)| (p * SAMPLES as f64, o as f64)).collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut chi2, mut dof) = (0.0, 0usize);
    let (mut pooled_e, mut pooled_o) = (0.0, 0.0);
    for (e, o) in cells {
        if e < MIN_EXPECTED {
            pooled_e += e;
            pooled_o += o;
            continue;
        }
        chi2 += (o - e) * (o - e) / e;
        dof += 1;
    }
    if pooled_e >= MIN_EXPECTED {
        chi2 += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
        dof += 1;
    } else {
        // Samples where the pdf says almost nothing should land fail the test outright.
        assert!(pooled_o <= 10.0 + 10.0 * pooled_e, "{pooled_o} samples where {pooled_e} were expected");
    }
    ChiSquared::new((dof - 1) as f64).unwrap().sf(chi2)
}

/// (cos θ, φ) coordinates of a direction; the solid angle of a cell is its area.
fn spherical(w: Vec3) -> DVec2 {
    let w = w.as_dvec3();
    DVec2::new(w.z, w.y.atan2(w.x).rem_euclid(TAU))
}

fn from_spherical(p: DVec2) -> Vec3 {
    let s = (1.0 - p.x * p.x).max(0.0).sqrt();
    glam::DVec3::new(s * p.y.cos(), s * p.y.sin(), p.x).as_vec3()
}

const HEMISPHERE: Grid = Grid { lo: DVec2::new(0.0, 0.0), hi: DVec2::new(1.0, TAU), res: (48, 96) };

/// The χ² p-value of directions drawn by `sample` against `pdf`, on the upper hemisphere.
fn direction_p_value(seed: u64, sample: impl Fn(Vec2) -> Option<Vec3>, pdf: impl Fn(Vec3) -> f32) -> f64 {
    let mut rng = rng(seed);
    let mut observed = vec![0u64; 48 * 96];
    for _ in 0..SAMPLES {
        let u = Vec2::new(rng.random(), rng.random());
        if let Some(cell) = sample(u).and_then(|wi| HEMISPHERE.cell_of(spherical(wi))) {
            observed[cell] += 1;
        }
    }
    let expected = HEMISPHERE.integrate(|p| pdf(from_spherical(p)) as f64);
    p_value(&observed, &expected)
}

fn material_p_value(seed: u64, m: Material, theta_o: f64, sampling: Sampling) -> f64 {
    let wo = view(theta_o, 30.0);
    direction_p_value(
        seed,
        |u| m.with_sampling(sampling).sample(wo, u).map(|s| s.wi),
        |wi| m.with_sampling(sampling).pdf(wo, wi),
    )
}

/// Half vectors on the lobe-scaled plane, a window of ±4 in both coordinates.
fn half_vector_p_value(seed: u64, m: &AshikhminShirley, sample: impl Fn(Vec2) -> Vec3) -> f64 {
    let scale = DVec2::new((m.nu() as f64 + 1.0).sqrt(), (m.nv() as f64 + 1.0).sqrt());
    let grid = Grid { lo: DVec2::splat(-4.0), hi: DVec2::splat(4.0), res: (40, 40) };
    let mut rng = rng(seed);
    let mut observed = vec![0u64; 40 * 40];
    for _ in 0..SAMPLES {
        let h = sample(Vec2::new(rng.random(), rng.random()));
        if let Some(cell) = grid.cell_of(DVec2::new(h.x as f64, h.y as f64) * scale) {
            observed[cell] += 1;
        }
    }
    // dω = dx dy / h·n on the projected disk, and dx dy = da db / (scale.x scale.y).
    let expected = grid.integrate(|ab| {
        let xy = ab / scale;
        let z2 = 1.0 - xy.length_squared();
        if z2 <= 0.0 {
            return 0.0;
        }
        let h = glam::DVec3::new(xy.x, xy.y, z2.sqrt()).as_vec3();
        m.half_vector_pdf(h) as f64 / (z2.sqrt() * scale.x * scale.y)
    });
    p_value(&observed, &expected)
}

fn assert_fits(p: f64, what: &str) {
    assert!(p >= significance(), "{what}: p = {p:.3e} < α' = {:.3e}", significance());
}

fn assert_rejected(p: f64, what: &str) {
    assert!(p < significance(), "the broken sampler {what} passed: p = {p:.3e}");
}

fn as_params(m: Material) -> AshikhminShirley {
    match m {
        Material::AshikhminShirley(m) => m,
        Material::Lambert(_) => unreachable!("an Ashikhmin–Shirley material"),
    }
}

const VIEWS: [f64; 3] = [30.0, 85.0, 89.0];

/// 9 tests: the mixture for an isotropic, a polished and an anisotropic material.
#[test]
fn mixture_fits_its_pdf() {
    let materials = [(0.5, 0.5, 10.0, 10.0), (0.05, 0.8, 400.0, 400.0), (0.3, 0.4, 10.0, 100.0)];
    for (k, (rs, rd, nu, nv)) in materials.into_iter().enumerate() {
        for (j, theta) in VIEWS.into_iter().enumerate() {
            let p = material_p_value(100 + (3 * k + j) as u64, ashikhmin_shirley(rs, rd, nu, nv), theta, Sampling::Mis);
            assert_fits(p, &format!("mis rs={rs} rd={rd} nu={nu} nv={nv} θo={theta}"));
        }
    }
}

/// 6 tests: the lobe alone (the reflected-direction density of eq. 8).
#[test]
fn lobe_fits_its_pdf() {
    for (k, (nu, nv)) in [(10.0, 10.0), (10.0, 100.0)].into_iter().enumerate() {
        for (j, theta) in VIEWS.into_iter().enumerate() {
            let p =
                material_p_value(200 + (3 * k + j) as u64, ashikhmin_shirley(0.9, 0.0, nu, nv), theta, Sampling::Lobe);
            assert_fits(p, &format!("lobe nu={nu} nv={nv} θo={theta}"));
        }
    }
}

/// 2 tests: the cosine strategy on Ashikhmin–Shirley, and Lambert.
#[test]
fn cosine_fits_its_pdf() {
    let p = material_p_value(300, ashikhmin_shirley(0.5, 0.5, 10.0, 100.0), 60.0, Sampling::Cosine);
    assert_fits(p, "cosine");
    let p = material_p_value(301, lambert(0.7), 60.0, Sampling::Mis);
    assert_fits(p, "lambert");
}

/// 5 tests: half vectors for isotropic, anisotropic and extreme lobes.
#[test]
fn half_vectors_fit_p_h_in_the_lobe_scaled_domain() {
    for (k, (nu, nv)) in [(10.0, 10.0), (400.0, 400.0), (10.0, 100.0), (1e4, 10.0), (1e6, 1e5)].into_iter().enumerate()
    {
        let m = as_params(ashikhmin_shirley(1.0, 0.0, nu, nv));
        let p = half_vector_p_value(400 + k as u64, &m, |u| m.sample_half_vector(u));
        assert_fits(p, &format!("half vector nu={nu} nv={nv}"));
    }
}

/// Quadrants 2 and 4 with φ + π/2 in place of the mirror π - φ(1 - t).
fn shifted_quadrant_half_vector(m: &AshikhminShirley, u: Vec2) -> Vec3 {
    let x = 4.0 * u.x;
    let q = (x as u32).min(3);
    let (c, s) = m.first_quadrant_azimuth(x - q as f32);
    let phi = s.atan2(c) + q as f32 * std::f32::consts::FRAC_PI_2;
    let (sin_phi, cos_phi) = phi.sin_cos();
    let e = m.nu() * cos_phi * cos_phi + m.nv() * sin_phi * sin_phi;
    let cos_theta = (1.0 - u.y).powf(1.0 / (e + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// A sampler of D·cos θh (exponent E + 1 in eq. 10) whose pdf still claims p_h ∝ D.
fn cosine_weighted_half_vector(m: &AshikhminShirley, u: Vec2) -> Vec3 {
    let h = m.sample_half_vector(u);
    let cos_phi = h.x / (h.x * h.x + h.y * h.y).sqrt().max(1e-30);
    let sin_phi = h.y / (h.x * h.x + h.y * h.y).sqrt().max(1e-30);
    let e = m.nu() * cos_phi * cos_phi + m.nv() * sin_phi * sin_phi;
    let cos_theta = (1.0 - u.y).powf(1.0 / (e + 2.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// 2 tests: the harness rejects both known bugs in the half-vector domain.
#[test]
fn half_vector_harness_rejects_the_known_bugs() {
    let m = as_params(ashikhmin_shirley(1.0, 0.0, 10.0, 100.0));
    assert_rejected(half_vector_p_value(500, &m, |u| shifted_quadrant_half_vector(&m, u)), "shifted quadrants");
    let m = as_params(ashikhmin_shirley(1.0, 0.0, 10.0, 10.0));
    assert_rejected(half_vector_p_value(501, &m, |u| cosine_weighted_half_vector(&m, u)), "pdf = D for D·cos θh");
}

/// The lobe strategy of `m` with a broken half-vector sampler, as directions.
fn broken_lobe_p_value(seed: u64, m: &AshikhminShirley, half: impl Fn(Vec2) -> Vec3) -> f64 {
    let wo = view(30.0, 30.0);
    direction_p_value(
        seed,
        |u| Some(lobe::sampling::reflect(wo, half(u)).normalize()).filter(|wi| wi.z > 0.0),
        |wi| m.lobe_pdf(wo, wi),
    )
}

/// 2 tests: the direction harness rejects both known bugs too.
#[test]
fn direction_harness_rejects_the_known_bugs() {
    let m = as_params(ashikhmin_shirley(1.0, 0.0, 10.0, 100.0));
    assert_rejected(broken_lobe_p_value(600, &m, |u| shifted_quadrant_half_vector(&m, u)), "shifted quadrants");
    let m = as_params(ashikhmin_shirley(1.0, 0.0, 10.0, 10.0));
    assert_rejected(broken_lobe_p_value(601, &m, |u| cosine_weighted_half_vector(&m, u)), "pdf = D for D·cos θh");
}
