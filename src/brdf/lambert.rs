//! The Lambertian BRDF Rd/π: the sanity anchor of every BRDF test.

use super::{BrdfEval, BrdfSample, Lobe, ParamError, check_reflectance};
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert {
    rd: Vec3,
}

impl Lambert {
    pub fn new(rd: Vec3) -> Result<Self, ParamError> {
        Ok(Self { rd: check_reflectance("rd", rd)? })
    }

    pub fn rd(&self) -> Vec3 {
        self.rd
    }

    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        self.eval(wo, wi).f
    }

    #[inline(always)]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> BrdfEval {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return BrdfEval::ZERO;
        }
        BrdfEval { f: self.rd * FRAC_1_PI, pdf: cosine_hemisphere_pdf(wi.z) }
    }

    // Inlined into the path loop (integrator.rs says why).
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BrdfSample> {
        let wi = sample_cosine_hemisphere(u);
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return None;
        }
        let BrdfEval { f, pdf } = self.eval(wo, wi);
        Some(BrdfSample { wi, f, pdf, lobe: Lobe::Diffuse })
    }
}
