//! The scene file, as serde reads it: a published interface (README, "Scene files").
//! Every table denies unknown keys; defaults are the documented ones. Points (positions,
//! corners, centres, bases, mesh translations) are read in f64, to be made relative to the
//! camera before they are rounded to f32 (`Scene::origin`); vectors and lengths are f32.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: CameraDesc,
    pub film: FilmDesc,
    #[serde(default)]
    pub render: RenderDesc,
    pub environment: Option<EnvironmentDesc>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    #[serde(default = "y_up")]
    pub up: [f32; 3],
    /// Full vertical field of view, degrees.
    pub fov_y: f32,
}

fn y_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderDesc {
    pub spp: u32,
    pub max_bounces: u32,
    /// Interactions before Russian roulette may end a path; at least `max_bounces` turns it off.
    pub rr_depth: u32,
    /// A name of `Sampling::ALL`, checked when the scene is loaded.
    pub sampling: String,
    /// A name of `SamplerKind::ALL`: where the random numbers come from.
    pub sampler: String,
    pub seed: u64,
    /// Largest luminance a path sample may carry; none by default (clamping biases).
    pub clamp: Option<f32>,
}

impl Default for RenderDesc {
    /// `Settings::default()`'s, as the file names them.
    fn default() -> Self {
        let s = super::Settings::default();
        Self {
            spp: s.spp,
            max_bounces: s.max_bounces,
            rr_depth: s.rr_depth,
            sampling: s.sampling.name().into(),
            sampler: s.sampler.name().into(),
            seed: s.seed,
            clamp: s.clamp,
        }
    }
}

/// A colour: one number for grey or `[r, g, b]`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum Rgb {
    Grey(f32),
    Rgb([f32; 3]),
}

impl Rgb {
    pub fn to_vec3(self) -> glam::Vec3 {
        match self {
            Rgb::Grey(v) => glam::Vec3::splat(v),
            Rgb::Rgb(v) => glam::Vec3::from_array(v),
        }
    }
}

/// A reflectance: a colour, or `{ texture = "wood.png" }` (PNG, JPEG or EXR, relative to the
/// scene file), which needs a mesh with texture coordinates.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum Reflectance {
    Colour(Rgb),
    Texture(TextureDesc),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureDesc {
    pub texture: PathBuf,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    #[serde(default = "white")]
    pub radiance: Rgb,
    /// A lat-long EXR, relative to the scene file, scaled by `radiance`.
    pub map: Option<PathBuf>,
}

fn white() -> Rgb {
    Rgb::Grey(1.0)
}

fn black() -> Reflectance {
    Reflectance::Colour(Rgb::Grey(0.0))
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", deny_unknown_fields)]
pub enum MaterialDesc {
    #[serde(rename = "ashikhmin-shirley")]
    AshikhminShirley {
        rs: Reflectance,
        #[serde(default = "black")]
        rd: Reflectance,
        nu: f32,
        nv: f32,
    },
    #[serde(rename = "lambert")]
    Lambert { rd: Reflectance },
}

/// How the tangent u (which carries nu) is laid on a surface.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum TangentDesc {
    Named(TangentName),
    Around { around: [f32; 3] },
    Along { along: [f32; 3] },
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TangentName {
    Uv,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ShapeDesc {
    Sphere {
        center: [f64; 3],
        radius: f32,
        material: String,
        tangent: Option<TangentDesc>,
        #[serde(default)]
        tangent_rotation: f32,
    },
    Cylinder {
        base: [f64; 3],
        axis: [f32; 3],
        radius: f32,
        material: String,
        tangent: Option<TangentDesc>,
        #[serde(default)]
        tangent_rotation: f32,
    },
    Quad {
        corner: [f64; 3],
        edge1: [f32; 3],
        edge2: [f32; 3],
        material: String,
        tangent: Option<TangentDesc>,
        #[serde(default)]
        tangent_rotation: f32,
    },
    Mesh {
        file: PathBuf,
        material: Option<String>,
        #[serde(default)]
        translate: [f64; 3],
        #[serde(default = "one")]
        scale: f32,
        #[serde(default)]
        rotate_y: f32,
        tangent: Option<TangentDesc>,
        #[serde(default)]
        tangent_rotation: f32,
    },
}

fn one() -> f32 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightDesc {
    /// One-sided: emits toward edge1 × edge2.
    Quad { corner: [f64; 3], edge1: [f32; 3], edge2: [f32; 3], radiance: Rgb },
}
