//! lobe: a Monte Carlo path tracer built around the Ashikhmin–Shirley anisotropic Phong BRDF.
//!
//! Modules follow the data flow: [`scene`] (files, OBJ/MTL, settings) → [`geometry`] and
//! [`accel`] (primitives in 8-wide BVHs) → [`shading`] (frames) → [`integrator`] (paths, using
//! [`brdf`], [`lights`] with [`distribution`], [`sampler`] and [`sampling`]) → [`wave`] (a
//! tile's paths a stage at a time, the commonest interactions eight at a time in [`batch`]'s
//! [`lanes`]) → [`render`] (tiles, passes) → [`film`] → [`image`] → [`output`] (EXR, PNG) → [`parts`] (sample ranges
//! merged, renders resumed).
//!
//! Beside them, reading renders back: [`compare`] (statistics against a reference),
//! [`converge`] (error against time), [`figures`] (the paper's figures and the stored
//! references). [`quadrature`] and [`albedo`] are the deterministic reference every BRDF and
//! furnace test compares against, [`plot`] draws a lobe, and [`bench`] holds the measurements
//! behind `lobe bench`.

// Input checks are written `!(x > 0.0)` on purpose: a NaN fails them, where `x <= 0.0` would
// let it through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod albedo;
pub mod batch;
pub mod bench;
pub mod brdf;
pub mod compare;
pub mod converge;
pub mod distribution;
pub mod elementary;
pub mod figures;
pub mod film;
pub mod geometry;
pub mod image;
pub mod integrator;
pub mod isa;
pub mod lanes;
pub mod lights;
pub mod output;
pub mod parts;
pub mod plot;
pub mod quadrature;
pub mod render;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod shading;
pub mod texture;
pub mod wave;
