//! Materials: the Ashikhmin–Shirley anisotropic Phong BRDF and Lambert beside it.
//!
//! # Conventions (stated once, used everywhere)
//! - Everything works in the local shading frame: `z` is the shading normal `n`, `x` the
//!   tangent `u` (which carries `nu`), `y = z × x` the tangent `v` (which carries `nv`).
//! - `wo` (the paper's k2, toward the viewer) and `wi` (k1, toward the light) are unit
//!   vectors pointing *away* from the surface. Reflection only: `f = 0` unless both have z > 0.
//! - `f` never includes the cosine; [`BrdfSample::weight`] is `f · cos θi / pdf`.
//! - Every pdf is with respect to solid angle; colours are linear RGB in a [`Vec3`].
//!
//! The interface holds no renderer types: a material is a small `Copy` value, and `eval`,
//! `sample` and `pdf` allocate nothing.

mod ashikhmin_shirley;
mod lambert;

pub use ashikhmin_shirley::{AshikhminShirley, AshikhminShirley8};
pub use lambert::Lambert;

use crate::lanes::{F8, M8, V8};
use glam::{Vec2, Vec3};

/// How directions are drawn at a hit on an Ashikhmin–Shirley surface. All are unbiased
/// (each pdf is positive, in f32 too, wherever the BRDF is); they differ in variance. The mixtures
/// differ only in the probability w of picking the lobe (see `AshikhminShirley`);
/// docs/accuracy.md measures them, and `Mis` is the one that measured best.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampling {
    /// The one-sample mixture of the specular lobe (eqs. 6–10) and the cosine distribution,
    /// weighted by the balance heuristic over the two, with the default w: `MisAlbedo`'s,
    /// with a cosine share for broad lobes and, where light sampling takes the direct light,
    /// more lobe samples for sharp ones (`AshikhminShirley::lobe_probability`).
    #[default]
    Mis,
    /// The mixture with w = 1/2, as pbrt-v2's FresnelBlend.
    MisHalf,
    /// The mixture with w from Schlick's F at the view against (1 − Rs) Rd.
    MisFresnel,
    /// The mixture with w from the exact diffuse albedo against Schlick's F at the view (the
    /// default before the grid of docs/accuracy.md showed where it fails).
    MisAlbedo,
    /// The specular lobe; where the material has a diffuse term, a defensive tenth of the
    /// samples from the cosine distribution (`ashikhmin_shirley::LOBE_DEFENSIVE_SHARE`), without
    /// which the diffuse light away from a narrow lobe is never sampled.
    Lobe,
    /// Always the cosine distribution.
    Cosine,
}

impl Sampling {
    /// Every strategy with the name scene files and the command line give it.
    pub const ALL: [(&'static str, Sampling); 6] = [
        ("mis", Sampling::Mis),
        ("mis-half", Sampling::MisHalf),
        ("mis-fresnel", Sampling::MisFresnel),
        ("mis-albedo", Sampling::MisAlbedo),
        ("lobe", Sampling::Lobe),
        ("cosine", Sampling::Cosine),
    ];

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|&(_, s)| s)
    }

    pub fn names() -> impl Iterator<Item = &'static str> + Clone {
        Self::ALL.iter().map(|(n, _)| *n)
    }

    /// The name scene files and the command line give it.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, s)| *s == self).map(|(n, _)| *n).expect("every strategy is named")
    }
}

/// Which strategy drew a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    Specular,
    Diffuse,
}

/// A direction drawn by [`Material::sample`], with `f` and the (mixture) pdf at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfSample {
    pub wi: Vec3,
    pub f: Vec3,
    pub pdf: f32,
    pub lobe: Lobe,
}

impl BrdfSample {
    /// The Monte Carlo weight `f · cos θi / pdf` that multiplies a path's throughput.
    pub fn weight(&self) -> Vec3 {
        self.f * (self.wi.z / self.pdf)
    }
}

/// `f` and the pdf of one direction pair, computed together because they share the half vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfEval {
    pub f: Vec3,
    pub pdf: f32,
}

impl BrdfEval {
    const ZERO: BrdfEval = BrdfEval { f: Vec3::ZERO, pdf: 0.0 };
}

/// `BrdfEval` of eight direction pairs, a lane each.
#[derive(Clone, Copy, Debug)]
pub struct BrdfEval8 {
    pub f: V8,
    pub pdf: F8,
}

/// `BrdfSample` of eight draws, a lane each: `valid` where the scalar `sample` gives one.
#[derive(Clone, Copy, Debug)]
pub struct BrdfSample8 {
    pub wi: V8,
    pub f: V8,
    pub pdf: F8,
    pub valid: M8,
}

/// A closed set of materials; `match` dispatch, no trait objects on the hot path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    AshikhminShirley(AshikhminShirley),
    Lambert(Lambert),
}

impl Material {
    /// This material drawing its samples with `sampling`, where it has a choice (Lambert has
    /// one strategy).
    pub fn with_sampling(self, sampling: Sampling) -> Self {
        match self {
            Material::AshikhminShirley(m) => Material::AshikhminShirley(m.with_sampling(sampling)),
            Material::Lambert(_) => self,
        }
    }

    /// This material in a scene where light sampling takes all the direct light, or not
    /// (`AshikhminShirley::with_direct_light_sampled`).
    pub fn with_direct_light_sampled(self, lit: bool) -> Self {
        match self {
            Material::AshikhminShirley(m) => Material::AshikhminShirley(m.with_direct_light_sampled(lit)),
            Material::Lambert(_) => self,
        }
    }

    /// This material with the reflectances a texture gives at a hit: `rs` and `rd` where given,
    /// its own otherwise (Lambert has no `rs`).
    pub fn with_reflectances(&self, rs: Option<Vec3>, rd: Option<Vec3>) -> Self {
        match self {
            Material::AshikhminShirley(a) => {
                Material::AshikhminShirley(a.with_reflectances(rs.unwrap_or(a.rs()), rd.unwrap_or(a.rd())))
            }
            Material::Lambert(l) => {
                Material::Lambert(Lambert::new(rd.unwrap_or(l.rd())).expect("a reflectance in [0, 1]"))
            }
        }
    }

    /// Its reflectance at normal incidence, Rs + (1 − Rs) Rd for Ashikhmin–Shirley (the
    /// `albedo` layer's value).
    pub fn reflectance(&self) -> Vec3 {
        match self {
            Material::AshikhminShirley(a) => a.rs() + (Vec3::ONE - a.rs()) * a.rd(),
            Material::Lambert(l) => l.rd(),
        }
    }

    /// Whether shading must lay its frame along the surface's tangent: only an anisotropic
    /// lobe (nu ≠ nv) tells u from v; every other material takes any frame around the normal.
    pub fn needs_tangent(&self) -> bool {
        matches!(self, Material::AshikhminShirley(a) if a.nu() != a.nv())
    }

    /// The BRDF value (no cosine).
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self {
            Material::AshikhminShirley(m) => m.f(wo, wi),
            Material::Lambert(m) => m.f(wo, wi),
        }
    }

    /// The density with which `sample` draws `wi`, given `wo`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval(wo, wi).pdf
    }

    /// `f` and `pdf` at once.
    // Inlined into the path loop (integrator.rs says why), as `sample` is.
    #[inline(always)]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> BrdfEval {
        match self {
            Material::AshikhminShirley(m) => m.eval(wo, wi),
            Material::Lambert(m) => m.eval(wo, wi),
        }
    }

    /// Draws `wi` for `wo` with one 2D number, which also picks the strategy where the material
    /// mixes two (`AshikhminShirley::sample`). `None` when the drawn direction carries no
    /// energy (below the horizon: the model's main loss).
    // Inlined into the path loop (integrator.rs says why).
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BrdfSample> {
        match self {
            Material::AshikhminShirley(m) => m.sample(wo, u),
            Material::Lambert(m) => m.sample(wo, u),
        }
    }
}

/// A material parameter outside its domain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{parameter} = {value}: expected {expected}")]
pub struct ParamError {
    pub parameter: &'static str,
    pub value: String,
    pub expected: &'static str,
}

fn check_reflectance(parameter: &'static str, value: Vec3) -> Result<Vec3, ParamError> {
    if value.is_finite() && value.cmpge(Vec3::ZERO).all() && value.cmple(Vec3::ONE).all() {
        Ok(value)
    } else {
        Err(ParamError {
            parameter,
            value: format!("[{}, {}, {}]", value.x, value.y, value.z),
            expected: "a finite reflectance in [0, 1] per channel",
        })
    }
}

/// The largest Phong exponent accepted. The lobe's peak value grows as sqrt((nu+1)(nv+1))
/// over the cosines; much above this it overflows f32 (at nu = nv = 1e38 a grazing view's
/// peak is +Inf and its samples NaN), and every exponent past ~1e10 is already a mirror at
/// any image resolution.
pub const MAX_EXPONENT: f32 = 1e30;

fn check_exponent(parameter: &'static str, value: f32) -> Result<f32, ParamError> {
    if !(value.is_finite() && value >= 0.0) {
        Err(ParamError { parameter, value: value.to_string(), expected: "a finite exponent >= 0" })
    } else if value > MAX_EXPONENT {
        // As 1e31, not its 32 digits.
        Err(ParamError {
            parameter,
            value: format!("{value:e}"),
            expected: "an exponent <= 1e30 (a sharper lobe's peak overflows f32)",
        })
    } else {
        Ok(value)
    }
}
