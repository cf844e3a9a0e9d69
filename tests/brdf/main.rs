//! The paper's claims about the BRDF, each shown by a test with its threshold beside it.

mod albedo;
mod chi2;
mod claims;
mod energy;
mod normalisation;
mod precision;
mod sampling;

use glam::Vec3;
use lobe::brdf::{AshikhminShirley, Lambert, Material};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The exponents of the energy grid: every pair of these is a material under test.
pub const EXPONENTS: [f32; 7] = [0.0, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5];
pub const RS: [f32; 4] = [0.0, 0.05, 0.5, 1.0];
pub const RD: [f32; 3] = [0.0, 0.5, 1.0];

pub fn ashikhmin_shirley(rs: f32, rd: f32, nu: f32, nv: f32) -> Material {
    Material::AshikhminShirley(AshikhminShirley::new(Vec3::splat(rs), Vec3::splat(rd), nu, nv).unwrap())
}

pub fn lambert(rd: f32) -> Material {
    Material::Lambert(Lambert::new(Vec3::splat(rd)).unwrap())
}

/// Every material of the grid: all exponent pairs × Rs × Rd.
pub fn material_grid() -> impl Iterator<Item = Material> {
    EXPONENTS.into_iter().flat_map(|nu| {
        EXPONENTS.into_iter().flat_map(move |nv| {
            RS.into_iter().flat_map(move |rs| RD.into_iter().map(move |rd| ashikhmin_shirley(rs, rd, nu, nv)))
        })
    })
}

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A direction uniformly distributed on the upper hemisphere.
pub fn uniform_hemisphere(rng: &mut StdRng) -> Vec3 {
    let z: f32 = rng.random();
    let phi = std::f32::consts::TAU * rng.random::<f32>();
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The view direction at `theta_deg` from n, azimuth `phi_deg` from u.
pub fn view(theta_deg: f64, phi_deg: f64) -> Vec3 {
    lobe::albedo::direction_from_degrees(theta_deg, phi_deg)
}
