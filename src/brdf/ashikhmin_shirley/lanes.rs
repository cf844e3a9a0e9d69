//! The Ashikhmin–Shirley BRDF of eight hits at once, a lane each, for the wave's batches
//! (`crate::batch`): `AshikhminShirley::eval` and `sample` under the default strategy
//! (`Sampling::Mis`), step for step. The lobe's power, its half-vector sample and the half
//! vector itself are the scalar functions called lane by lane (branch-free, with
//! `crate::elementary`'s functions for libm's, so that the loops compile to vectors); the
//! rest is `crate::lanes` arithmetic with selects where the scalar code branches. Each lane
//! gets the scalar bits (`tests/render/wave.rs`).

use super::{AshikhminShirley, HalfVector, LOBE_DEFENSIVE_SHARE, diffuse_falloff, lobe_power, sample_half_vector};
use crate::brdf::{BrdfEval8, BrdfSample8, Sampling};
use crate::lanes::{F8, M8, V8, WIDTH};
use crate::sampling::{ONE_MINUS_EPSILON, sample_cosine_hemisphere8};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Eight materials' numbers, a lane each.
#[derive(Clone, Copy, Debug, Default)]
pub struct AshikhminShirley8 {
    rs: V8,
    diffuse: V8,
    /// Where the material has a diffuse term (`diffuse` ≠ 0).
    coated: M8,
    nu: F8,
    nv: F8,
    spec_norm: F8,
    sqrt_nu1: F8,
    sqrt_nv1: F8,
    fresnel: F8,
    /// `lobe_probability`'s numbers under `Mis`: 1 − κ, ((1 − Rs) Rd) summed, and γ.
    lobe_share: F8,
    diffuse_sum: F8,
    diffuse_weight: F8,
}

/// The half vectors of eight direction pairs (`HalfVector`).
struct HalfVector8 {
    h: V8,
    k_dot_h: F8,
    one_minus_k_dot_h: F8,
}

impl HalfVector8 {
    #[inline(always)]
    fn new(k1: V8, k2: V8) -> Self {
        let mut hv = HalfVector8 { h: V8::ZERO, k_dot_h: F8::splat(0.0), one_minus_k_dot_h: F8::splat(0.0) };
        for l in 0..WIDTH {
            let one = HalfVector::new(k1.get(l), k2.get(l));
            hv.h.set(l, one.h);
            (hv.k_dot_h.0[l], hv.one_minus_k_dot_h.0[l]) = (one.k_dot_h, one.one_minus_k_dot_h);
        }
        hv
    }
}

impl AshikhminShirley8 {
    /// Whether these lanes take `m`'s interactions: under the default strategy, the one
    /// renders use (the others go path by path).
    pub fn takes(m: &AshikhminShirley) -> bool {
        m.sampling == Sampling::Mis
    }

    /// `m` in every lane.
    #[inline(always)]
    pub fn splat(m: &AshikhminShirley) -> Self {
        let mut lanes = Self::default();
        lanes.set_all(|_| m);
        lanes
    }

    /// Lane l's material `material(l)`, for every lane.
    #[inline(always)]
    pub fn set_all<'a>(&mut self, material: impl Fn(usize) -> &'a AshikhminShirley) {
        for l in 0..WIDTH {
            let m = material(l);
            self.rs.set(l, m.rs);
            self.diffuse.set(l, m.diffuse);
            self.coated.0[l] = M8::of(m.diffuse != Vec3::ZERO);
            (self.nu.0[l], self.nv.0[l], self.spec_norm.0[l]) = (m.nu, m.nv, m.spec_norm);
            (self.sqrt_nu1.0[l], self.sqrt_nv1.0[l], self.fresnel.0[l]) = (m.sqrt_nu1, m.sqrt_nv1, m.fresnel);
            self.lobe_share.0[l] = 1.0 - m.broad_cosine_share;
            self.diffuse_sum.0[l] = ((Vec3::ONE - m.rs) * m.rd).element_sum();
            self.diffuse_weight.0[l] = m.diffuse_weight;
        }
    }

    /// The lanes whose lobe is anisotropic (`Material::needs_tangent`).
    #[inline(always)]
    pub fn anisotropic(&self) -> M8 {
        !self.nu.eq(self.nv)
    }

    /// `AshikhminShirley::lobe_probability` under `Mis`.
    #[inline(always)]
    fn lobe_probability(&self, cos_o: F8) -> F8 {
        let specular = schlick_fresnel(self.rs, F8::splat(1.0) - cos_o);
        let specular = specular.x + specular.y + specular.z;
        let diffuse = self.diffuse_sum * falloff(cos_o) * self.diffuse_weight;
        let coated = (self.lobe_share * (specular / (specular + diffuse))).min(F8::splat(1.0 - LOBE_DEFENSIVE_SHARE));
        F8::select(self.coated, coated, self.lobe_share)
    }

    /// `AshikhminShirley::eval`: zero where either direction is below the surface.
    #[inline(always)]
    pub fn eval(&self, wo: V8, wi: V8) -> BrdfEval8 {
        let zero = F8::splat(0.0);
        let reflects = !(wo.z.le(zero) | wi.z.le(zero));
        let hv = HalfVector8::new(wo, wi);
        let e = self.eval_half(wo, wi, hv.h, &hv);
        BrdfEval8 { f: V8::select(reflects, e.f, V8::ZERO), pdf: F8::select(reflects, e.pdf, zero) }
    }

    /// `AshikhminShirley::eval_half`, the half vector `h` with `hv`'s k·h.
    #[inline(always)]
    fn eval_half(&self, wo: V8, wi: V8, h: V8, hv: &HalfVector8) -> BrdfEval8 {
        let zero = F8::splat(0.0);
        let mut power = F8::splat(0.0);
        for l in 0..WIDTH {
            power.0[l] = lobe_power(self.nu.0[l], self.nv.0[l], h.get(l));
        }
        let lobe_pdf = self.spec_norm * power / hv.k_dot_h;
        let mut f = schlick_fresnel(self.rs, self.fresnel * hv.one_minus_k_dot_h) * (lobe_pdf / wo.z.max(wi.z));
        f = V8::select(self.coated, f + self.diffuse * (falloff(wo.z) * falloff(wi.z)), f);
        let w = self.lobe_probability(wo.z);
        let pdf = F8::select(w.gt(zero), zero + w * lobe_pdf, zero);
        let pdf =
            F8::select(w.lt(F8::splat(1.0)), pdf + (F8::splat(1.0) - w) * (wi.z.max(zero) * F8::splat(FRAC_1_PI)), pdf);
        BrdfEval8 { f, pdf }
    }

    /// `AshikhminShirley::sample`: the lobe or the cosine strategy picked by `u[0]`; `valid`
    /// where the scalar code returns a sample.
    #[inline(always)]
    pub fn sample(&self, wo: V8, [ux, uy]: [F8; 2]) -> BrdfSample8 {
        let (zero, one) = (F8::splat(0.0), F8::splat(1.0));
        let w = self.lobe_probability(wo.z);
        let lobe = ux.lt(w);
        let limit = F8::splat(ONE_MINUS_EPSILON);
        let (u_lobe, u_cosine) = ((ux / w).min(limit), ((ux - w) / (one - w)).min(limit));
        let mut h = V8::ZERO;
        for l in 0..WIDTH {
            let u = Vec2::new(u_lobe.0[l], uy.0[l]);
            h.set(l, sample_half_vector(self.nu.0[l], self.nv.0[l], self.sqrt_nu1.0[l], self.sqrt_nv1.0[l], u));
        }
        // `reflect(wo, h).normalize()`.
        let mirrored = (h * (F8::splat(2.0) * wo.dot(h)) - wo).normalize();
        let wi = V8::select(lobe, mirrored, sample_cosine_hemisphere8([u_cosine, uy]));
        let hv = HalfVector8::new(wo, wi);
        let e = self.eval_half(wo, wi, V8::select(lobe, h, hv.h), &hv);
        let valid = !wo.z.le(zero) & !wi.z.le(zero) & e.pdf.gt(zero);
        BrdfSample8 { wi, f: e.f, pdf: e.pdf, valid }
    }
}

/// `schlick_fresnel`, lane by lane.
#[inline(always)]
fn schlick_fresnel(rs: V8, one_minus_cos: F8) -> V8 {
    let (zero, one) = (F8::splat(0.0), F8::splat(1.0));
    // `f32::clamp(0, 1)`.
    let m = F8::select(one_minus_cos.lt(zero), zero, one_minus_cos);
    let m = F8::select(m.gt(one), one, m);
    let m2 = m * m;
    rs + (V8::splat(Vec3::ONE) - rs) * (m2 * m2 * m)
}

/// `diffuse_falloff`, lane by lane.
#[inline(always)]
fn falloff(cos: F8) -> F8 {
    let mut o = F8::splat(0.0);
    for l in 0..WIDTH {
        o.0[l] = diffuse_falloff(cos.0[l]);
    }
    o
}
