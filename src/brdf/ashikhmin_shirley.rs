//! The Ashikhmin–Shirley anisotropic Phong BRDF (Ashikhmin & Shirley, "An Anisotropic
//! Phong BRDF Model", JGT 5(2), 2000). Equation numbers below are the paper's.
//!
//! | parameter | meaning | domain |
//! |---|---|---|
//! | `rs` | specular reflectance at normal incidence (RGB) | [0, 1] |
//! | `rd` | diffuse reflectance of the substrate (RGB); 0 for metals | [0, 1] |
//! | `nu` | Phong-like exponent along the tangent `u` (the frame's x) | [0, 1e30] |
//! | `nv` | Phong-like exponent along `v` (the frame's y) | [0, 1e30] |

mod lanes;

pub use lanes::AshikhminShirley8;

use super::{BrdfEval, BrdfSample, Lobe, ParamError, Sampling, check_exponent, check_reflectance};
use crate::elementary::{exp, exp_m1, ln, ln_1p, sin_cos_half_pi};
use crate::sampling::{ONE_MINUS_EPSILON, cosine_hemisphere_pdf, reflect, sample_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// The share of cosine samples the `lobe` strategy keeps on a material with a diffuse term: a
/// defensive floor (Hesterberg 1995). The lobe alone has a density that underflows f32 away
/// from a narrow lobe (cos^400 θh is below 1e-38 past θh ≈ 37°) where the diffuse term does
/// not, so it never drew those directions and lost their light: the default scene's red
/// sphere was 13 % dark in red under `--sampling lobe`, with every test passing.
pub const LOBE_DEFENSIVE_SHARE: f32 = 0.1;

/// The exponent scale of a broad lobe in `mis`: the cosine's share of the specular samples is
/// 1 / (1 + (√(nu nv) / BROAD_LOBE_EXPONENT)²) (times the metal factor of `lobe_probability`).
/// At nu = nv = 1 cosine sampling is 4–5× as efficient as the lobe on the specular term itself
/// (docs/accuracy.md); from nu = nv = 10 on the lobe is ahead.
const BROAD_LOBE_EXPONENT: f32 = 4.0;

/// The exponent scale of a lobe sharper than a light in `mis`: where light sampling takes all
/// the direct light, the diffuse term counts 1 / (1 + (max(nu, nv) / SHARP_LOBE_EXPONENT)²) of
/// its albedo. Measured on the grid of docs/accuracy.md: 100 meets the bound on both grids;
/// 150 and 300 leave a held-out cell (nu = nv = 300, Rs 0.01, Rd 0.05) at 0.70 and 0.58.
const SHARP_LOBE_EXPONENT: f32 = 100.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AshikhminShirley {
    rs: Vec3,
    rd: Vec3,
    nu: f32,
    nv: f32,
    /// sqrt((nu + 1)(nv + 1)) / (8π), the specular normalisation of eq. 2.
    spec_norm: f32,
    sqrt_nu1: f32,
    sqrt_nv1: f32,
    /// 28 Rd (1 - Rs) / (23π), the constant of eq. 5; zero for a metal, which then does no
    /// diffuse work at all.
    diffuse: Vec3,
    /// 1 in every real material; 0 only in the mutant of [`Self::mutant_without_fresnel`].
    fresnel: f32,
    /// How `sample` draws directions (and so what `eval`'s pdf is): the scene's strategy,
    /// set when it loads (`Self::with_sampling`); `Sampling::Mis` from `new`.
    sampling: Sampling,
    /// κ of `lobe_probability`: the cosine's share of a broad lobe's samples under `mis`.
    broad_cosine_share: f32,
    /// γ of `lobe_probability`: how much of the diffuse albedo counts under `mis`, 1 unless
    /// light sampling takes all the scene's direct light (`Self::with_direct_light_sampled`).
    diffuse_weight: f32,
}

impl AshikhminShirley {
    pub fn new(rs: Vec3, rd: Vec3, nu: f32, nv: f32) -> Result<Self, ParamError> {
        let rs = check_reflectance("rs", rs)?;
        let rd = check_reflectance("rd", rd)?;
        let nu = check_exponent("nu", nu)?;
        let nv = check_exponent("nv", nv)?;
        // In f64, where the product of two exponents up to `MAX_EXPONENT` does not overflow.
        let spec_norm = (((nu as f64 + 1.0) * (nv as f64 + 1.0)).sqrt() / (8.0 * std::f64::consts::PI)) as f32;
        let exponents_only = Self {
            rs: Vec3::ZERO,
            rd: Vec3::ZERO,
            nu,
            nv,
            spec_norm,
            sqrt_nu1: (nu + 1.0).sqrt(),
            sqrt_nv1: (nv + 1.0).sqrt(),
            diffuse: Vec3::ZERO,
            fresnel: 1.0,
            sampling: Sampling::Mis,
            broad_cosine_share: 0.0,
            diffuse_weight: 1.0,
        };
        Ok(exponents_only.with_reflectances(rs, rd))
    }

    /// This material with other reflectances (`new`'s, or a texture's at a hit): what depends
    /// on them is worked out again, the exponents' terms, the strategy and the scene's light
    /// sampling are kept. Both must be in [0, 1] (`new` checks them; textures are checked as
    /// they load).
    pub fn with_reflectances(&self, rs: Vec3, rd: Vec3) -> Self {
        let diffuse = 28.0 / (23.0 * PI) * rd * (Vec3::ONE - rs);
        // A weak metal's F is mostly Schlick's grazing rise, (1 - Rs)(1 - c)^5, which averages
        // to 1/21 over the cosine-weighted hemisphere: `flat` is the share of its mean that is
        // not. The lobe follows that rise (at nu = nv = 1 it is 2× ahead of cosine for Rs 0.02,
        // 4× behind for Rs 0.9), so only a metal with a flat F gives the cosine a share.
        let sum_rs = rs.element_sum();
        let flat = sum_rs / (sum_rs + (3.0 - sum_rs) / 21.0);
        let metal_factor = if diffuse == Vec3::ZERO { flat.powi(4) } else { 1.0 };
        let broadness = (self.nu as f64 * self.nv as f64).sqrt() as f32 / BROAD_LOBE_EXPONENT;
        Self { rs, rd, diffuse, broad_cosine_share: metal_factor / (1.0 + broadness * broadness), ..*self }
    }

    /// This material with Schlick's term replaced by the constant Rs: a deliberately wrong
    /// BRDF, which exists so that the image regression tests can prove they reject it.
    #[doc(hidden)]
    pub fn mutant_without_fresnel(self) -> Self {
        Self { fresnel: 0.0, ..self }
    }

    /// This material drawing its samples with `sampling`.
    pub fn with_sampling(self, sampling: Sampling) -> Self {
        Self { sampling, ..self }
    }

    /// This material in a scene where light sampling takes all the direct light (`lit`), or
    /// not: under `mis` the diffuse albedo then counts less against a lobe sharper than
    /// `SHARP_LOBE_EXPONENT`, whose highlights of the lights only BRDF samples find well.
    pub fn with_direct_light_sampled(self, lit: bool) -> Self {
        let sharpness = self.nu.max(self.nv) / SHARP_LOBE_EXPONENT;
        Self { diffuse_weight: if lit { 1.0 / (1.0 + sharpness * sharpness) } else { 1.0 }, ..self }
    }

    pub fn sampling(&self) -> Sampling {
        self.sampling
    }

    pub fn rs(&self) -> Vec3 {
        self.rs
    }
    pub fn rd(&self) -> Vec3 {
        self.rd
    }
    pub fn nu(&self) -> f32 {
        self.nu
    }
    pub fn nv(&self) -> f32 {
        self.nv
    }

    /// rho = rho_s + rho_d (eq. 1).
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        let f = self.rho_s(wo, wi);
        if self.diffuse == Vec3::ZERO { f } else { f + self.rho_d(wo, wi) }
    }

    /// The specular term rho_s (eqs. 2–4).
    pub fn rho_s(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        let hv = HalfVector::new(wo, wi);
        schlick_fresnel(self.rs, self.fresnel * hv.one_minus_k_dot_h)
            * (self.lobe_pdf_at(hv.h, hv.k_dot_h) / wo.z.max(wi.z))
    }

    /// The diffuse term rho_d (eq. 5).
    pub fn rho_d(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.diffuse * (diffuse_falloff(wo.z) * diffuse_falloff(wi.z))
    }

    /// (n·h)^E (eq. 4): `lobe_power`.
    fn lobe_power(&self, h: Vec3) -> f32 {
        lobe_power(self.nu, self.nv, h)
    }

    /// p_h(h) = sqrt((nu + 1)(nv + 1)) / (2π) · (n·h)^E, the density of
    /// [`Self::sample_half_vector`] (eq. 6).
    pub fn half_vector_pdf(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        4.0 * self.spec_norm * self.lobe_power(h)
    }

    /// Draws a half vector with density p_h (eqs. 9, 10): `sample_half_vector`.
    #[inline(always)]
    pub fn sample_half_vector(&self, u: Vec2) -> Vec3 {
        sample_half_vector(self.nu, self.nv, self.sqrt_nu1, self.sqrt_nv1, u)
    }

    /// Eq. 9 in the first quadrant: `first_quadrant_azimuth`.
    pub fn first_quadrant_azimuth(&self, t: f32) -> (f32, f32) {
        first_quadrant_azimuth(self.sqrt_nu1, self.sqrt_nv1, t)
    }

    /// p(k2) = p_h(h) / (4 (k1·h)) (eq. 8), with k1·h passed in.
    fn lobe_pdf_at(&self, h: Vec3, k_dot_h: f32) -> f32 {
        self.spec_norm * self.lobe_power(h) / k_dot_h
    }

    /// The density of reflecting `wo` about a half vector drawn by `sample_half_vector`.
    pub fn lobe_pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let hv = HalfVector::new(wo, wi);
        self.lobe_pdf_at(hv.h, hv.k_dot_h)
    }

    /// The probability w of drawing from the specular lobe under the material's strategy, for
    /// `cos θo = n·wo`. A metal (Rd = 0) always samples the lobe, except under `MisHalf`.
    ///
    /// - `MisFresnel`: the lobe's share of an estimate of the reflected energy, the specular
    ///   part taken as Schlick's F at the viewing angle and the diffuse part as (1 − Rs) Rd.
    /// - `MisAlbedo`: the same with the diffuse part replaced by its exact directional
    ///   albedo, (1 − Rs) Rd (1 − (1 − cos θo / 2)^5): eq. 5 integrates to that, the
    ///   constant 28/23 being exactly what makes it so. It fades at grazing, where the
    ///   lobe then gets the samples.
    /// - `Mis`, the default, chosen over a grid of 300 materials on a furnace and a
    ///   light-lit scene (docs/accuracy.md): w = (1 − κ) S / (S + γ D), with S and D the
    ///   specular and diffuse parts of `MisAlbedo`, and at most 1 − `LOBE_DEFENSIVE_SHARE`
    ///   where there is a diffuse term.
    ///   - κ = 1 / (1 + (√(nu nv) / `BROAD_LOBE_EXPONENT`)²), times r⁴ for a metal, r being
    ///     the share of F's hemispherical mean not in Schlick's grazing rise (`new` says why):
    ///     the cosine's share of a broad lobe's samples, metals' included.
    ///   - γ = 1 / (1 + (max(nu, nv) / `SHARP_LOBE_EXPONENT`)²) where light sampling takes
    ///     all direct light, else 1: there the diffuse term's direct light is light
    ///     sampling's, and a lobe narrower than a light needs the BRDF samples for its
    ///     highlights.
    /// - `MisHalf`: 1/2.
    ///
    /// - `Lobe`: 1, less `LOBE_DEFENSIVE_SHARE` where there is a diffuse term.
    ///
    /// RGB values are summed.
    #[inline(always)]
    pub fn lobe_probability(&self, cos_o: f32) -> f32 {
        let specular_share = |falloff: f32, diffuse_weight: f32| {
            let specular = schlick_fresnel(self.rs, 1.0 - cos_o).element_sum();
            let diffuse = ((Vec3::ONE - self.rs) * self.rd).element_sum() * falloff * diffuse_weight;
            specular / (specular + diffuse)
        };
        match self.sampling {
            Sampling::Lobe if self.diffuse != Vec3::ZERO => 1.0 - LOBE_DEFENSIVE_SHARE,
            Sampling::Lobe => 1.0,
            Sampling::Cosine => 0.0,
            Sampling::MisHalf => 0.5,
            Sampling::Mis if self.diffuse == Vec3::ZERO => 1.0 - self.broad_cosine_share,
            Sampling::Mis => ((1.0 - self.broad_cosine_share)
                * specular_share(diffuse_falloff(cos_o), self.diffuse_weight))
            .min(1.0 - LOBE_DEFENSIVE_SHARE),
            _ if self.diffuse == Vec3::ZERO => 1.0,
            Sampling::MisFresnel => specular_share(1.0, 1.0),
            Sampling::MisAlbedo => specular_share(diffuse_falloff(cos_o), 1.0),
        }
    }

    #[inline(always)]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> BrdfEval {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return BrdfEval::ZERO;
        }
        self.eval_half(wo, wi, HalfVector::new(wo, wi))
    }

    /// `eval` with the half vector given, for wo, wi above the surface.
    #[inline(always)]
    fn eval_half(&self, wo: Vec3, wi: Vec3, hv: HalfVector) -> BrdfEval {
        let lobe_pdf = self.lobe_pdf_at(hv.h, hv.k_dot_h);
        // rho_s = F p(k2) / max(n·k1, n·k2): eq. 2 with eq. 8 factored out.
        let mut f = schlick_fresnel(self.rs, self.fresnel * hv.one_minus_k_dot_h) * (lobe_pdf / wo.z.max(wi.z));
        if self.diffuse != Vec3::ZERO {
            f += self.rho_d(wo, wi);
        }
        let w = self.lobe_probability(wo.z);
        let mut pdf = 0.0;
        if w > 0.0 {
            pdf += w * lobe_pdf;
        }
        if w < 1.0 {
            pdf += (1.0 - w) * cosine_hemisphere_pdf(wi.z);
        }
        BrdfEval { f, pdf }
    }

    /// Picks the lobe or the cosine strategy with `u.x` (against `lobe_probability`) and draws
    /// the direction with (u.x rescaled to the picked strategy's share of [0, 1), u.y). One 2D
    /// number for both: with a number of its own for the pick, each strategy got a random
    /// subset of a pixel's stratified points, no longer stratified (figure 3's dielectric: 1.5–1.7×
    /// the error at 64 spp, docs/accuracy.md).
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BrdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let w = self.lobe_probability(wo.z);
        let rescaled = |x: f32| Vec2::new(x.min(ONE_MINUS_EPSILON), u.y);
        let (wi, h, lobe) = if u.x < w {
            let h = self.sample_half_vector(rescaled(u.x / w));
            (reflect(wo, h).normalize(), Some(h), Lobe::Specular)
        } else {
            (sample_cosine_hemisphere(rescaled((u.x - w) / (1.0 - w))), None, Lobe::Diffuse)
        };
        if wi.z <= 0.0 {
            return None;
        }
        // A lobe sample is evaluated at the h it was drawn with, not at the h that f32 makes
        // of wo + wi: past E ~ 1e14 the lobe is narrower than f32 resolves a direction, and
        // the recomputed h falls outside it (f and pdf ~ 0; nu = nv = 1e18 lost a third of a
        // mirror sphere's image). pbrt-v4's microfacet samples use their drawn normal too.
        let mut hv = HalfVector::new(wo, wi);
        if let Some(h) = h {
            hv.h = h;
        }
        let BrdfEval { f, pdf } = self.eval_half(wo, wi, hv);
        (pdf > 0.0).then_some(BrdfSample { wi, f, pdf, lobe })
    }
}

/// The half vector of a direction pair with k·h and 1 - k·h computed without cancellation.
pub(crate) struct HalfVector {
    pub(crate) h: Vec3,
    pub(crate) k_dot_h: f32,
    pub(crate) one_minus_k_dot_h: f32,
}

impl HalfVector {
    /// For unit k1, k2: k·h = |k1 + k2| / 2 and 1 - k·h = |k1 - k2|² / (4 (1 + k·h)). Unlike
    /// `wo.dot(h)`, both stay accurate when k1 and k2 are nearly opposite (grazing, where the
    /// dot product cancels) or nearly equal (retro-reflection, where 1 - k·h cancels), and
    /// both are symmetric in k1, k2, so reciprocity holds to the bit.
    #[inline(always)]
    pub(crate) fn new(k1: Vec3, k2: Vec3) -> Self {
        let sum = k1 + k2;
        let length = sum.length();
        let k_dot_h = 0.5 * length;
        Self { h: sum / length, k_dot_h, one_minus_k_dot_h: (k1 - k2).length_squared() / (4.0 * (1.0 + k_dot_h)) }
    }
}

/// (n·h)^E with E = (nu (h·u)² + nv (h·v)²) / (1 - (h·n)²) (eq. 4), evaluated as
/// exp(E ln cos θh). Near the pole ln cos θh = ½ ln(1 - s²) with s² = (h·u)² + (h·v)²
/// = sin²θh, accurate in f32 for exponents far beyond where `powf(n·h, E)` rounds n·h to
/// 1; near the horizon ln(h·n) itself, since there 1 - s² has lost its digits. Exactly 1
/// at h = n, never 0/0. Both logarithms are taken and one kept, a select where a branch
/// would go either way, so that lanes compute it as one path does (`lanes`).
#[inline(always)]
pub(crate) fn lobe_power(nu: f32, nv: f32, h: Vec3) -> f32 {
    let a = nu * h.x * h.x + nv * h.y * h.y; // E · sin²θh
    let s2 = h.x * h.x + h.y * h.y;
    let (near_pole, near_horizon) = (0.5 * ln_1p(-s2), ln(h.z.max(0.0)));
    let ln_cos = if s2 < 0.5 { near_pole } else { near_horizon };
    let power = exp(a / s2 * ln_cos);
    if a == 0.0 { 1.0 } else { power }
}

/// A half vector with density p_h (eqs. 9, 10) for exponents nu, nv (and √(nu + 1),
/// √(nv + 1)), over the whole hemisphere by mirroring the first-quadrant map into the
/// other three quarters of `u.x`.
#[inline(always)]
pub(crate) fn sample_half_vector(nu: f32, nv: f32, sqrt_nu1: f32, sqrt_nv1: f32, u: Vec2) -> Vec3 {
    let (cos_phi, sin_phi) = sample_azimuth(sqrt_nu1, sqrt_nv1, u.x);
    let e = nu * cos_phi * cos_phi + nv * sin_phi * sin_phi;
    // Eq. 10, cos θ = (1 - ξ2)^(1/(E+1)), in logs so that sin²θ = 1 - cos²θ does not
    // cancel to 0 in f32 when cos θ rounds to 1 (large E).
    let ln_cos = ln_1p(-u.y) / (e + 1.0);
    let cos_theta = exp(ln_cos);
    let sin_theta = (-exp_m1(2.0 * ln_cos)).max(0.0).sqrt();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// (cos φ, sin φ) from eq. 9 in each quarter: q = 0 gives φ(t), q = 1 gives π - φ(1 - t),
/// q = 2 gives π + φ(t), q = 3 gives 2π - φ(1 - t): mirrored, so continuous at the seams.
#[inline(always)]
fn sample_azimuth(sqrt_nu1: f32, sqrt_nv1: f32, u: f32) -> (f32, f32) {
    let x = 4.0 * u;
    let q = (x as u32).min(3);
    let t = x - q as f32;
    // The odd quarters mirror t, the middle two negate the cosine and the last two the sine:
    // one call of the first quarter's map, whichever the quarter.
    let (c, s) = first_quadrant_azimuth(sqrt_nu1, sqrt_nv1, if q & 1 == 1 { 1.0 - t } else { t });
    (if q == 1 || q == 2 { -c } else { c }, if q >= 2 { -s } else { s })
}

/// Eq. 9, φ = atan(sqrt((nu+1)/(nv+1)) tan(πt/2)), written as the atan2 of its sine and
/// cosine parts so that t = 1 gives φ = π/2 rather than atan(∞).
#[inline(always)]
fn first_quadrant_azimuth(sqrt_nu1: f32, sqrt_nv1: f32, t: f32) -> (f32, f32) {
    let (s, c) = sin_cos_half_pi(t);
    let x = sqrt_nv1 * c;
    let y = sqrt_nu1 * s;
    let r = (x * x + y * y).sqrt();
    (x / r, y / r)
}

/// Schlick's approximation F(c) = Rs + (1 - Rs)(1 - c)^5 (eq. 3), from 1 - c.
#[inline(always)]
pub fn schlick_fresnel(rs: Vec3, one_minus_cos: f32) -> Vec3 {
    let m = one_minus_cos.clamp(0.0, 1.0);
    let m2 = m * m;
    rs + (Vec3::ONE - rs) * (m2 * m2 * m)
}

/// 1 - (1 - c/2)^5, the factor of eq. 5 that fades the diffuse term toward grazing.
#[inline(always)]
pub(crate) fn diffuse_falloff(cos: f32) -> f32 {
    let m = 1.0 - 0.5 * cos;
    let m2 = m * m;
    1.0 - m2 * m2 * m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::MAX_EXPONENT;

    fn metal(nu: f32, nv: f32) -> AshikhminShirley {
        AshikhminShirley::new(Vec3::splat(0.9), Vec3::ZERO, nu, nv).unwrap()
    }

    #[test]
    fn lobe_peak_is_exactly_one_at_the_normal() {
        for n in [0.0, 1.0, 1e3, 1e6, MAX_EXPONENT] {
            assert_eq!(metal(n, n).lobe_power(Vec3::Z), 1.0);
        }
    }

    #[test]
    fn lobe_power_of_zero_exponents_is_one_even_on_the_horizon() {
        assert_eq!(metal(0.0, 0.0).lobe_power(Vec3::X), 1.0);
        assert_eq!(metal(10.0, 10.0).lobe_power(Vec3::X), 0.0);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let e = AshikhminShirley::new(Vec3::ONE, Vec3::ZERO, -1.0, 0.0).unwrap_err();
        assert_eq!(e.parameter, "nu");
        assert_eq!(e.to_string(), "nu = -1: expected a finite exponent >= 0");
        let e = AshikhminShirley::new(Vec3::ONE, Vec3::ZERO, 1.0, f32::NAN).unwrap_err();
        assert_eq!(e.parameter, "nv");
        assert!(AshikhminShirley::new(Vec3::ONE, Vec3::ZERO, MAX_EXPONENT, MAX_EXPONENT).is_ok());
        let e = AshikhminShirley::new(Vec3::ONE, Vec3::ZERO, 1.0, 1e31).unwrap_err();
        assert_eq!(e.to_string(), "nv = 1e31: expected an exponent <= 1e30 (a sharper lobe's peak overflows f32)");
        let e = AshikhminShirley::new(Vec3::new(0.5, 1.5, 0.5), Vec3::ZERO, 1.0, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "rs = [0.5, 1.5, 0.5]: expected a finite reflectance in [0, 1] per channel");
        let e = AshikhminShirley::new(Vec3::ONE, Vec3::splat(f32::INFINITY), 1.0, 1.0).unwrap_err();
        assert_eq!(e.parameter, "rd");
        let e = AshikhminShirley::new(Vec3::ONE, Vec3::splat(-0.1), 1.0, 1.0).unwrap_err();
        assert_eq!(e.parameter, "rd");
    }

    #[test]
    fn azimuth_quarters_are_mirrored_and_continuous() {
        let m = metal(10.0, 100.0);
        for q in 1..4 {
            let seam = q as f32 / 4.0;
            let (c0, s0) = sample_azimuth(m.sqrt_nu1, m.sqrt_nv1, seam - 1e-6);
            let (c1, s1) = sample_azimuth(m.sqrt_nu1, m.sqrt_nv1, seam);
            assert!((c0 - c1).abs() < 1e-4 && (s0 - s1).abs() < 1e-4, "seam {q}");
        }
        // Mirror symmetry: u and 1/2 - u give φ and π - φ.
        let (c, s) = sample_azimuth(m.sqrt_nu1, m.sqrt_nv1, 0.1);
        let (cm, sm) = sample_azimuth(m.sqrt_nu1, m.sqrt_nv1, 0.4);
        assert!((c + cm).abs() < 1e-5 && (s - sm).abs() < 1e-5);
    }

    #[test]
    fn metals_sample_only_the_lobe_and_mixtures_both() {
        let dielectric = AshikhminShirley::new(Vec3::splat(0.05), Vec3::splat(0.8), 400.0, 400.0).unwrap();
        for sampling in [Sampling::Mis, Sampling::MisFresnel, Sampling::MisAlbedo] {
            let w = dielectric.with_sampling(sampling).lobe_probability(1.0);
            assert!(w > 0.0 && w < 1.0, "{w}");
            assert!(dielectric.with_sampling(sampling).lobe_probability(0.05) > w, "Fresnel raises w toward grazing");
        }
        for sampling in [Sampling::MisFresnel, Sampling::MisAlbedo] {
            assert_eq!(metal(10.0, 10.0).with_sampling(sampling).lobe_probability(0.3), 1.0);
        }
        assert!(
            dielectric.with_sampling(Sampling::MisAlbedo).lobe_probability(0.05)
                > dielectric.with_sampling(Sampling::MisFresnel).lobe_probability(0.05)
        );
        assert_eq!(metal(10.0, 10.0).with_sampling(Sampling::MisHalf).lobe_probability(0.3), 0.5);
    }

    #[test]
    fn the_default_gives_broad_lobes_cosine_samples_and_sharp_lit_lobes_more() {
        let w = |m: AshikhminShirley| m.lobe_probability(0.7);
        // A broad lobe on a metal with a flat F: mostly cosine samples; a sharp one: the lobe.
        assert!(w(metal(1.0, 1.0)) < 0.3, "{}", w(metal(1.0, 1.0)));
        assert!(w(metal(1e3, 1e3)) > 0.9999);
        // A weak metal's F is its grazing rise, which the lobe follows, broad or not.
        let weak = AshikhminShirley::new(Vec3::splat(0.02), Vec3::ZERO, 1.0, 1.0).unwrap();
        assert!(w(weak) > 0.9, "{}", w(weak));
        // Over a diffuse term, a lobe sharper than a light gains samples when light sampling
        // takes the direct light, capped by the defensive cosine share; a broad one does not.
        let coated = |n: f32| AshikhminShirley::new(Vec3::splat(0.05), Vec3::splat(0.2), n, n).unwrap();
        let sharp = coated(1e4);
        assert!(w(sharp) < 0.5 && w(sharp.with_direct_light_sampled(true)) == 1.0 - LOBE_DEFENSIVE_SHARE);
        let broad = coated(10.0);
        assert!((w(broad.with_direct_light_sampled(true)) - w(broad)).abs() < 0.01 * w(broad));
        assert_eq!(w(sharp.with_direct_light_sampled(true).with_direct_light_sampled(false)), w(sharp));
    }
}
