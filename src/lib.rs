//! lobe: a Monte Carlo path tracer built around the Ashikhmin–Shirley anisotropic Phong BRDF.
//!
//! Modules follow the data flow. So far: the BRDF ([`brdf`]) with its warps ([`sampling`]),
//! the deterministic quadrature that measures it ([`quadrature`], [`albedo`]) and a picture
//! of its lobe ([`plot`]).

pub mod albedo;
pub mod brdf;
pub mod output;
pub mod plot;
pub mod quadrature;
pub mod sampling;
