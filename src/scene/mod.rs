//! Scenes: the file format (`file`), OBJ/MTL meshes (`obj`), and the loaded scene the
//! integrator reads — camera, settings, materials, primitives in their BVHs, lights.

pub mod file;
mod fingerprint;
mod obj;
mod settings;

pub use settings::{Define, Overrides, Settings, check_resolution, parse_define, parse_defines};

use crate::accel::{Accel, Vertices};
use crate::brdf::{AshikhminShirley, Lambert, Material};
use crate::geometry::{Primitive, bounds_of};
use crate::lights::{AreaLight, Environment, Lights};
use anyhow::{Context, Result, anyhow, bail};
use file::{CameraDesc, LightDesc, MaterialDesc, Reflectance, SceneFile, ShapeDesc, TangentDesc, TangentName};
use glam::{DVec3, Vec2, Vec3};
use std::path::{Path, PathBuf};

/// A pinhole camera; pixel (0, 0) is the top-left.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub position: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_fov: f32,
}

impl Camera {
    pub fn new(position: Vec3, look_at: Vec3, up: Vec3, fov_y_degrees: f32) -> Result<Self> {
        if !(fov_y_degrees > 0.0 && fov_y_degrees < 180.0) {
            bail!("camera.fov_y = {fov_y_degrees}: expected degrees in (0, 180)");
        }
        // Scaled to its largest component first, so that a distance past 1e19 does not
        // overflow the squared length and read as no direction at all.
        let to = look_at - position;
        let forward = (to / to.abs().max_element())
            .try_normalize()
            .ok_or_else(|| anyhow!("camera.look_at equals camera.position: expected a point to look at"))?;
        let right = forward.cross(up).try_normalize().ok_or_else(|| {
            anyhow!("camera.up = {up} is parallel to the view direction (or zero): expected an up vector across it")
        })?;
        let tan_half_fov = (0.5 * fov_y_degrees.to_radians()).tan();
        Ok(Self { position, forward, right, up: right.cross(forward), tan_half_fov })
    }

    /// The unit direction through film point `film` (pixels, from the top-left) of a
    /// `width` × `height` film.
    #[inline(always)]
    pub fn direction(&self, film: Vec2, width: u32, height: u32) -> Vec3 {
        let [d] = self.directions([film], width, height);
        d
    }

    /// `direction` of `L` film points, a lane each: written component by component so that
    /// each instruction set's copy of the render loop (`isa`) compiles it to its vectors.
    #[inline(always)]
    pub fn directions<const L: usize>(&self, film: [Vec2; L], width: u32, height: u32) -> [Vec3; L] {
        let aspect = width as f32 / height as f32;
        let (f, r, u) = (self.forward, self.right, self.up);
        let (mut dx, mut dy, mut dz) = ([0.0; L], [0.0; L], [0.0; L]);
        for l in 0..L {
            let x = (2.0 * film[l].x / width as f32 - 1.0) * self.tan_half_fov * aspect;
            let y = (1.0 - 2.0 * film[l].y / height as f32) * self.tan_half_fov;
            // forward + x right + y up, then normalised as glam's `normalize` does it.
            let (vx, vy, vz) = (f.x + x * r.x + y * u.x, f.y + x * r.y + y * u.y, f.z + x * r.z + y * u.z);
            let inv = 1.0 / (vx * vx + vy * vy + vz * vz).sqrt();
            (dx[l], dy[l], dz[l]) = (vx * inv, vy * inv, vz * inv);
        }
        let mut d = [Vec3::ZERO; L];
        for l in 0..L {
            d[l] = Vec3::new(dx[l], dy[l], dz[l]);
        }
        d
    }
}

/// How the tangent u (which carries nu) is laid on a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TangentRule {
    /// u = normalize(axis × n): circles around the axis (spheres, cylinders by default).
    Around(Vec3),
    /// `dir` projected onto the tangent plane: a fixed brushing direction (quads by default).
    Along(Vec3),
    /// dP/du of the mesh's texture coordinates.
    Uv,
}

/// What a group of primitives shares: its material, tangent rule, mesh and emission.
#[derive(Clone, Debug)]
pub struct Shape {
    pub material: u32,
    pub tangent: TangentRule,
    /// (cos, sin) of the tangent's rotation about n.
    pub rotation: Vec2,
    pub mesh: Option<u32>,
    /// Its material's textures: only a mesh with texture coordinates has any.
    pub maps: Maps,
}

/// The textures (indices into `Scene::textures`) that give a material's reflectances at a hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Maps {
    pub rs: Option<u32>,
    pub rd: Option<u32>,
}

impl Maps {
    pub fn any(&self) -> bool {
        self.rs.is_some() || self.rd.is_some()
    }
}

/// Per-vertex shading data of a mesh, for its vertices from `first_vertex` on in the
/// acceleration structure's shared positions (whose indices a triangle hit reports);
/// `normals` or `tangents` is empty when absent.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub first_vertex: u32,
    pub normals: Vec<Vec3>,
    pub tangents: Vec<Vec3>,
    /// Texture coordinates, kept only where a texture needs them (empty otherwise).
    pub uvs: Vec<Vec2>,
}

pub struct Scene {
    /// Where the origin of the space the scene is rendered in lies in the scene file's
    /// coordinates: the camera's position. Every point here is relative to it (`camera`).
    pub origin: DVec3,
    pub camera: Camera,
    pub settings: Settings,
    pub materials: Vec<Material>,
    pub shapes: Vec<Shape>,
    pub meshes: Vec<Mesh>,
    pub textures: Vec<crate::texture::Texture>,
    pub accel: Accel,
    pub lights: Lights,
    pub triangles: usize,
    /// Warnings met while loading (skipped degenerate triangles, a missing MTL).
    pub warnings: Vec<String>,
    /// `fingerprint::fingerprint`: what a render's parts must share to be merged.
    pub fingerprint: String,
}

/// Collects primitives and their shapes before the BVH is built.
#[derive(Default)]
struct Builder {
    materials: Vec<Material>,
    /// Each material's textures, beside `materials`.
    maps: Vec<Maps>,
    textures: Vec<crate::texture::Texture>,
    /// The file of each texture, to read each once.
    texture_files: Vec<std::path::PathBuf>,
    shapes: Vec<Shape>,
    meshes: Vec<Mesh>,
    primitives: Vec<Primitive>,
    primitive_shape: Vec<u32>,
    /// The triangles' shared vertices, in the order the triangles were added.
    vertices: Vertices,
    /// (primitive index before the BVH build, radiance)
    emitters: Vec<(u32, Vec3)>,
    warnings: Vec<String>,
    /// Every file read, in order (meshes, MTLs, maps): their contents are fingerprinted.
    inputs: fingerprint::Inputs,
}

impl Builder {
    /// Adds a quad, sphere or cylinder; triangles come with their vertices (`add_triangle`).
    fn add(&mut self, prim: Primitive, shape: u32) -> u32 {
        debug_assert!(!matches!(prim, Primitive::Triangle(_)));
        self.primitives.push(prim);
        self.primitive_shape.push(shape);
        (self.primitives.len() - 1) as u32
    }

    /// Adds the triangle of the vertices `index` into `vertices.positions`.
    fn add_triangle(&mut self, index: [u32; 3], shape: u32) -> u32 {
        let v = index.map(|i| self.vertices.positions[i as usize]);
        self.vertices.index.push(index);
        self.primitives.push(Primitive::Triangle(v));
        self.primitive_shape.push(shape);
        (self.primitives.len() - 1) as u32
    }

    fn add_shape(&mut self, shape: Shape) -> u32 {
        self.shapes.push(shape);
        (self.shapes.len() - 1) as u32
    }

    fn add_material(&mut self, m: Material) -> u32 {
        self.add_textured_material(m, Maps::default())
    }

    fn add_textured_material(&mut self, m: Material, maps: Maps) -> u32 {
        self.materials.push(m);
        self.maps.push(maps);
        (self.materials.len() - 1) as u32
    }

    /// The texture in `path`, read the first time it is named.
    fn texture(&mut self, path: &Path) -> Result<u32> {
        if let Some(i) = self.texture_files.iter().position(|p| p == path) {
            return Ok(i as u32);
        }
        if !path.is_file() {
            bail!("{}: no such texture file", path.display());
        }
        let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read this texture", path.display()))?;
        self.textures.push(crate::texture::Texture::load(path, &bytes)?);
        self.texture_files.push(path.to_path_buf());
        self.inputs.add(&bytes);
        Ok((self.textures.len() - 1) as u32)
    }

    /// A sphere's, cylinder's or quad's shape. They have no texture coordinates, so a textured
    /// material is refused.
    fn add_analytic_shape(&mut self, material: u32, tangent: TangentRule, rotation: Vec2, key: &str) -> Result<u32> {
        if self.maps[material as usize].any() {
            bail!("{key}: its material has a texture: expected a mesh with texture coordinates (vt)");
        }
        Ok(self.add_shape(Shape { material, tangent, rotation, mesh: None, maps: Maps::default() }))
    }

    fn finish(
        self,
        origin: DVec3,
        camera: Camera,
        settings: Settings,
        environment: Option<Environment>,
        fingerprint: String,
    ) -> Scene {
        let crate::accel::Built { accel, order } = Accel::build(&self.primitives, &self.primitive_shape, self.vertices);
        let mut position = vec![0u32; order.len()];
        for (bvh_index, &original) in order.iter().enumerate() {
            position[original as usize] = bvh_index as u32;
        }
        // Only quads and mesh triangles are made emitters.
        let area: Vec<AreaLight> = self
            .emitters
            .iter()
            .filter_map(|&(p, radiance)| AreaLight::new(position[p as usize], self.primitives[p as usize], radiance))
            .collect();
        let mut warnings = self.warnings;
        // Legal, and what a user who forgot the light would get without a word.
        if area.is_empty() && environment.as_ref().is_none_or(|e| e.mean_radiance() == Vec3::ZERO) {
            warnings.push("nothing emits light (no [[lights]], no emitting mesh, and no environment or a black one): the image is black".into());
        }
        let (lo, hi) = bounds_of(self.primitives.iter().copied());
        let radius = if lo.x <= hi.x { 0.5 * (hi - lo).length() } else { 1.0 };
        let lights = Lights::new(area, environment, radius);
        let triangles = self.primitives.iter().filter(|p| matches!(p, Primitive::Triangle(_))).count();
        Scene {
            origin,
            camera,
            settings,
            // Every material draws with the scene's strategy, told whether light sampling
            // takes all the direct light.
            materials: self
                .materials
                .into_iter()
                .map(|m| m.with_sampling(settings.sampling).with_direct_light_sampled(lights.sample_all_direct_light()))
                .collect(),
            shapes: self.shapes,
            meshes: self.meshes,
            textures: self.textures,
            accel,
            lights,
            triangles,
            warnings,
            fingerprint,
        }
    }
}

/// How far from the camera a scene may reach, per coordinate (points, edges, radii, mesh
/// vertices). lobe's geometry is f32 and its tests multiply coordinates: the default scene
/// scaled up renders the same image to 4e8 and not at 1e9 (normals of cross products
/// overflow from ~1e10), so this leaves a margin of 40.
pub const MAX_EXTENT: f32 = 1e7;

/// A point of the scene file, in the space it is rendered in: `origin` (the camera) taken
/// off in f64 before the point is rounded to f32. A point of the geometry (`reach`) must lie
/// within `MAX_EXTENT` of the camera; the camera's target only within f32's range.
fn point(p: [f64; 3], origin: DVec3, reach: f32, key: &str) -> Result<Vec3> {
    let v = (DVec3::from_array(p) - origin).as_vec3();
    if v.is_finite() && v.abs().max_element() <= reach {
        return Ok(v);
    }
    // Huge numbers as 1e300, not their 301 digits.
    let shown = p.map(|x| if x.abs() >= 1e16 { format!("{x:e}") } else { x.to_string() });
    bail!(
        "{key} = [{}]: expected finite numbers within {reach:e} of camera.position (lobe's geometry is f32)",
        shown.join(", ")
    )
}

/// A sphere's or cylinder's radius: positive and at most `MAX_EXTENT`.
fn radius_of(r: f32, key: &str) -> Result<f32> {
    let r = positive(r, &format!("{key}.radius"))?;
    if r <= MAX_EXTENT {
        Ok(r)
    } else {
        bail!("{key}.radius = {r:.3e}: expected at most {MAX_EXTENT:e} (lobe's geometry is f32)")
    }
}

/// An edge or axis: finite and at most `MAX_EXTENT` in every component.
fn extent(v: Vec3, key: &str) -> Result<Vec3> {
    if v.is_finite() && v.abs().max_element() <= MAX_EXTENT {
        Ok(v)
    } else {
        bail!("{key} = {v}: expected finite numbers of at most {MAX_EXTENT:e} (lobe's geometry is f32)")
    }
}

fn vec3(v: [f32; 3], key: &str) -> Result<Vec3> {
    let v = Vec3::from_array(v);
    if v.is_finite() { Ok(v) } else { bail!("{key} = {v}: expected finite numbers") }
}

fn positive(v: f32, key: &str) -> Result<f32> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { bail!("{key} = {v}: expected a finite number > 0") }
}

fn radiance(v: file::Rgb, key: &str) -> Result<Vec3> {
    let v = v.to_vec3();
    if !v.is_finite() || v.min_element() < 0.0 {
        bail!("{key} = {v}: expected finite radiance >= 0 per channel");
    }
    Ok(v)
}

impl Scene {
    /// Loads a scene file (TOML) or, for a path ending in `.obj`, a mesh with a default
    /// camera and light, with `overrides` applied.
    pub fn load(path: &Path, overrides: &Overrides) -> Result<Scene> {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
            return obj::default_scene(path, overrides);
        }
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        Self::parse(&text, path, overrides)
    }

    /// Loads a scene from the TOML `text` of the file at `path` (which names it in errors
    /// and anchors relative mesh paths).
    pub fn parse(text: &str, path: &Path, overrides: &Overrides) -> Result<Scene> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        let file: SceneFile = if overrides.defines.is_empty() {
            // From the text, not the table: serde's errors then carry the line.
            toml::from_str(text).map_err(|e| anyhow!("{}: {e}", path.display()))?
        } else {
            settings::file_with_defines(
                &mut table,
                &overrides.defines,
                &format!("{} (after -D overrides)", path.display()),
            )?
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_file(file, &table, dir, overrides).with_context(|| format!("{}", path.display()))
    }

    /// The scene of `file`, whose resolved TOML is `resolved` (for its fingerprint).
    fn from_file(file: SceneFile, resolved: &toml::Table, dir: &Path, overrides: &Overrides) -> Result<Scene> {
        let (camera, origin) = camera(&file.camera)?;
        let settings = Settings::of(&file, overrides)?;
        let mut b = Builder::default();
        let mut names = std::collections::BTreeMap::new();
        for (name, desc) in &file.materials {
            let (m, maps) = material(&mut b, desc, dir).with_context(|| format!("materials.{name}"))?;
            names.insert(name.clone(), b.add_textured_material(m, maps));
        }
        let lookup = |name: &str, key: &str| {
            names.get(name).copied().ok_or_else(|| {
                let known: Vec<&str> = names.keys().map(String::as_str).collect();
                anyhow!(
                    "{key}.material = \"{name}\": no such material (defined: {})",
                    if known.is_empty() { "none".into() } else { known.join(", ") }
                )
            })
        };
        for (i, desc) in file.shapes.iter().enumerate() {
            let key = format!("shapes[{i}]");
            add_shape(&mut b, desc, dir, origin, &key, &lookup).with_context(|| key.clone())?;
        }
        let black = b.add_material(Material::Lambert(Lambert::new(Vec3::ZERO)?));
        for (i, LightDesc::Quad { corner, edge1, edge2, radiance: r }) in file.lights.iter().enumerate() {
            let key = format!("lights[{i}]");
            let prim = quad(point(*corner, origin, MAX_EXTENT, &format!("{key}.corner"))?, *edge1, *edge2, &key)?;
            let radiance = radiance(*r, &format!("{key}.radiance"))?;
            if radiance == Vec3::ZERO {
                bail!("{key}.radiance is zero: expected a light that emits");
            }
            let shape = b.add_shape(Shape {
                material: black,
                tangent: TangentRule::Along(Vec3::X),
                rotation: Vec2::X,
                mesh: None,
                maps: Maps::default(),
            });
            let p = b.add(prim, shape);
            b.emitters.push((p, radiance));
        }
        let environment = match &file.environment {
            None => None,
            Some(env) => {
                let scale = radiance(env.radiance, "environment.radiance")?;
                Some(match &env.map {
                    None => Environment::Constant(scale),
                    Some(map) => {
                        let path = dir.join(map);
                        let bytes = std::fs::read(&path)
                            .map_err(|e| anyhow!("{}: not a readable RGB EXR ({e})", path.display()))
                            .context("environment.map")?;
                        b.inputs.add(&bytes);
                        crate::output::read_environment(&path, &bytes, scale).context("environment.map")?
                    }
                })
            }
        };
        let fingerprint = fingerprint::fingerprint(resolved, &settings, std::mem::take(&mut b.inputs))?;
        Ok(b.finish(origin, camera, settings, environment, fingerprint))
    }

    /// Bytes held by geometry, BVH and shading data.
    pub fn memory_bytes(&self) -> usize {
        self.accel.memory_bytes()
            + self.meshes.iter().map(|m| 12 * (m.normals.len() + m.tangents.len()) + 8 * m.uvs.len()).sum::<usize>()
            + self.textures.iter().map(crate::texture::Texture::memory_bytes).sum::<usize>()
    }
}

/// The camera, at the origin of the space the scene is rendered in, and where that origin
/// lies in the scene file's coordinates. As pbrt-v4's camera-world space: f32 keeps ~7
/// digits of a point's distance from the origin, so with the origin at the camera the
/// precision of what it sees does not depend on how far the scene lies from the file's origin
/// (a scene 1e5 units out lost 2.6 % of its image mean to the rounding of its geometry).
fn camera(c: &CameraDesc) -> Result<(Camera, DVec3)> {
    let origin = DVec3::from_array(c.position);
    if !origin.is_finite() {
        bail!("camera.position = {origin}: expected finite numbers");
    }
    let look_at = point(c.look_at, origin, f32::MAX, "camera.look_at")?;
    Ok((Camera::new(Vec3::ZERO, look_at, vec3(c.up, "camera.up")?, c.fov_y)?, origin))
}

/// A scene file's material and its textures (read from `dir`). A textured reflectance takes
/// 0.5 as the material's own value, which no hit uses: every shape with the material is a
/// mesh with texture coordinates (`Builder::add_analytic_shape` refuses the rest).
fn material(b: &mut Builder, desc: &MaterialDesc, dir: &Path) -> Result<(Material, Maps)> {
    let mut reflectance = |r: &Reflectance, key: &str| -> Result<(Vec3, Option<u32>)> {
        match r {
            Reflectance::Colour(c) => Ok((c.to_vec3(), None)),
            Reflectance::Texture(t) => {
                let path = dir.join(&t.texture);
                Ok((Vec3::splat(0.5), Some(b.texture(&path).with_context(|| format!("{key}.texture"))?)))
            }
        }
    };
    Ok(match desc {
        MaterialDesc::AshikhminShirley { rs, rd, nu, nv } => {
            let ((rs, rs_map), (rd, rd_map)) = (reflectance(rs, "rs")?, reflectance(rd, "rd")?);
            (Material::AshikhminShirley(AshikhminShirley::new(rs, rd, *nu, *nv)?), Maps { rs: rs_map, rd: rd_map })
        }
        MaterialDesc::Lambert { rd } => {
            let (rd, rd_map) = reflectance(rd, "rd")?;
            (Material::Lambert(Lambert::new(rd)?), Maps { rs: None, rd: rd_map })
        }
    })
}

fn quad(corner: Vec3, edge1: [f32; 3], edge2: [f32; 3], key: &str) -> Result<Primitive> {
    let (edge1, edge2) = (
        extent(Vec3::from_array(edge1), &format!("{key}.edge1"))?,
        extent(Vec3::from_array(edge2), &format!("{key}.edge2"))?,
    );
    let area = edge1.cross(edge2).length();
    if !(area > 0.0) {
        bail!("{key}: edge1 = {edge1} and edge2 = {edge2} span no area: expected two non-parallel edges");
    }
    Ok(Primitive::Quad { corner, edge1, edge2 })
}

fn tangent_rule(desc: Option<TangentDesc>, default: TangentRule, key: &str) -> Result<TangentRule> {
    Ok(match desc {
        None => default,
        Some(TangentDesc::Named(TangentName::Uv)) => TangentRule::Uv,
        Some(TangentDesc::Around { around }) => TangentRule::Around(
            vec3(around, &format!("{key}.tangent.around"))?
                .try_normalize()
                .ok_or_else(|| anyhow!("{key}.tangent.around is zero: expected an axis"))?,
        ),
        Some(TangentDesc::Along { along }) => TangentRule::Along(
            vec3(along, &format!("{key}.tangent.along"))?
                .try_normalize()
                .ok_or_else(|| anyhow!("{key}.tangent.along is zero: expected a direction"))?,
        ),
    })
}

fn rotation(degrees: f32, key: &str) -> Result<Vec2> {
    if !degrees.is_finite() {
        bail!("{key}.tangent_rotation = {degrees}: expected finite degrees");
    }
    let (s, c) = degrees.to_radians().sin_cos();
    Ok(Vec2::new(c, s))
}

fn add_shape(
    b: &mut Builder,
    desc: &ShapeDesc,
    dir: &Path,
    origin: DVec3,
    key: &str,
    lookup: &dyn Fn(&str, &str) -> Result<u32>,
) -> Result<()> {
    match desc {
        ShapeDesc::Sphere { center, radius, material, tangent, tangent_rotation } => {
            let material = lookup(material, key)?;
            let tangent = tangent_rule(*tangent, TangentRule::Around(Vec3::Y), key)?;
            let shape = b.add_analytic_shape(material, tangent, rotation(*tangent_rotation, key)?, key)?;
            let prim = Primitive::Sphere {
                center: point(*center, origin, MAX_EXTENT, &format!("{key}.center"))?,
                radius: radius_of(*radius, key)?,
            };
            b.add(prim, shape);
        }
        ShapeDesc::Cylinder { base, axis, radius, material, tangent, tangent_rotation } => {
            let material = lookup(material, key)?;
            let axis = extent(Vec3::from_array(*axis), &format!("{key}.axis"))?;
            let height = axis.length();
            if !(height > 0.0) {
                bail!("{key}.axis is zero: expected the vector from the bottom centre to the top centre");
            }
            let tangent = tangent_rule(*tangent, TangentRule::Around(axis / height), key)?;
            let shape = b.add_analytic_shape(material, tangent, rotation(*tangent_rotation, key)?, key)?;
            let prim = Primitive::Cylinder {
                base: point(*base, origin, MAX_EXTENT, &format!("{key}.base"))?,
                axis: axis / height,
                height,
                radius: radius_of(*radius, key)?,
            };
            b.add(prim, shape);
        }
        ShapeDesc::Quad { corner, edge1, edge2, material, tangent, tangent_rotation } => {
            let material = lookup(material, key)?;
            let prim = quad(point(*corner, origin, MAX_EXTENT, &format!("{key}.corner"))?, *edge1, *edge2, key)?;
            let Primitive::Quad { edge1, .. } = prim else { unreachable!() };
            let tangent = tangent_rule(*tangent, TangentRule::Along(edge1.normalize()), key)?;
            let shape = b.add_analytic_shape(material, tangent, rotation(*tangent_rotation, key)?, key)?;
            b.add(prim, shape);
        }
        ShapeDesc::Mesh { file, material, translate, scale, rotate_y, tangent, tangent_rotation } => {
            let material = material.as_deref().map(|m| lookup(m, key)).transpose()?;
            let transform = obj::Transform {
                translate: point(*translate, origin, MAX_EXTENT, &format!("{key}.translate"))?,
                scale: positive(*scale, &format!("{key}.scale"))?,
                rotate_y: *rotate_y,
            };
            let path: PathBuf = dir.join(file);
            let rule = tangent.map(|t| tangent_rule(Some(t), TangentRule::Uv, key)).transpose()?;
            obj::load(b, &path, &transform, material, rule, rotation(*tangent_rotation, key)?)?;
        }
    }
    Ok(())
}
