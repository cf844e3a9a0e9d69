//! OBJ/MTL meshes through tobj (triangulated, single index).
//!
//! MTL keys: `Kd` → rd, `Ks` → rs, `Ns` → nu = nv; the extension keys `Nu` and `Nv` override
//! either exponent; `anisor` (a fraction of a turn, as in the PBR extension of MTL) rotates the
//! tangent; a non-zero `Ke` makes the triangles one-sided emitters. A material with `Ks` or `Ns`
//! is Ashikhmin–Shirley, otherwise Lambert with `Kd`. A missing MTL is a warning and the
//! default material is used; a malformed one is an error naming its line, as a malformed OBJ
//! is (tobj names no line: `locate_error`, `locate_mtl_error`).

use super::{Builder, Mesh, Shape, TangentRule};
use crate::brdf::{AshikhminShirley, Lambert, Material};
use anyhow::{Context, Result, anyhow, bail};
use glam::{DVec3, Quat, Vec2, Vec3};
use std::cell::RefCell;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};

pub struct Transform {
    pub translate: Vec3,
    pub scale: f32,
    pub rotate_y: f32,
}

impl Transform {
    fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.rotate_y.to_radians())
    }
}

/// tobj 4.0.5 panics on an MTL colour with fewer than three numbers (found by fuzzing);
/// this check turns that into an error with the line, before tobj reads the file.
fn check_mtl_colours(mtl: &Path, bytes: &[u8]) -> Result<()> {
    for (n, l) in String::from_utf8_lossy(bytes).lines().enumerate() {
        let mut words = l.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
            && words.count() < 3
        {
            bail!("{}:{}: {key} needs three numbers (r g b)", mtl.display(), n + 1);
        }
    }
    Ok(())
}

/// The line of an OBJ's MTL that tobj refused, and what its statement takes: tobj names no
/// line. It reads an MTL a statement (a line) at a time, each on its own, so the first line
/// it refuses alone is the one.
fn locate_mtl_error(mtl_files: &[MtlFile]) -> Option<(&Path, usize, String)> {
    for MtlFile { path: mtl, bytes } in mtl_files {
        let Some(bytes) = bytes else { continue };
        for (n, line) in bytes.split(|&b| b == b'\n').enumerate() {
            if tobj::load_mtl_buf(&mut &line[..]).is_ok() {
                continue;
            }
            let Some(key) = std::str::from_utf8(line).ok().and_then(|l| l.split_whitespace().next()) else {
                return Some((mtl, n + 1, "expected UTF-8 text".into()));
            };
            let expected = match key {
                "Ka" | "Kd" | "Ks" | "Ke" => "three numbers (r g b)",
                "Ns" | "Ni" | "d" => "a number",
                "illum" => "an illumination model, a whole number",
                "newmtl" => "a material name",
                _ => "a texture's file name",
            };
            return Some((mtl, n + 1, format!("{key}: expected {expected}")));
        }
    }
    None
}

/// Peak memory of loading and rendering an OBJ, per byte of it, rounded up: 604 MB for the
/// 76 MB, 2-million-triangle mesh of `lobe bench --generate` (README, "What lobe promises").
const PEAK_BYTES_PER_OBJ_BYTE: u64 = 8;

/// Refuses an OBJ whose load would need more memory than `available` bytes, before reading it.
fn check_fits(path: &Path, file_bytes: u64, available: u64) -> Result<()> {
    let needed = file_bytes.saturating_mul(PEAK_BYTES_PER_OBJ_BYTE);
    if needed > available {
        let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
        bail!(
            "{}: loading it would need about {:.1} GiB ({PEAK_BYTES_PER_OBJ_BYTE}× its {:.1} GiB), more than the {:.1} GiB available",
            path.display(),
            gib(needed),
            gib(file_bytes),
            gib(available)
        );
    }
    Ok(())
}

/// MemAvailable from /proc/meminfo, where there is one.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

const LOAD_OPTIONS: tobj::LoadOptions =
    tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };

/// An MTL file an OBJ's `mtllib` names, as tobj asked for it, and its contents where it could
/// be read: each file is read once, and its bytes serve tobj, the checks and the fingerprint.
struct MtlFile {
    path: PathBuf,
    bytes: Option<Vec<u8>>,
}

/// An OBJ as tobj read it.
struct Loaded {
    /// The OBJ's contents.
    bytes: Vec<u8>,
    models: Vec<tobj::Model>,
    /// Its MTL's materials, or why they could not be read.
    materials: Result<Vec<tobj::Material>, tobj::LoadError>,
    /// The MTL files its `mtllib` lines name, as tobj asked for them.
    mtl_files: Vec<MtlFile>,
}

fn read(path: &Path) -> Result<Loaded> {
    if !path.is_file() {
        bail!("{}: no such mesh file", path.display());
    }
    if let (Ok(meta), Some(available)) = (std::fs::metadata(path), available_memory()) {
        check_fits(path, meta.len(), available)?;
    }
    // tobj's own loader for each `mtllib`, as `tobj::load_obj` has it (the name beside the
    // OBJ), with the MTL's colours checked first and the files it names kept: so they are
    // read by tobj's rules, without a second pass over the OBJ.
    let dir = path.parent().unwrap_or(Path::new("."));
    let (mtl_files, colour_error) = (RefCell::new(Vec::new()), RefCell::new(None));
    let load_mtl = |name: &Path| {
        let mtl = dir.join(name);
        let bytes = std::fs::read(&mtl).ok();
        let loaded = match &bytes {
            // As `tobj::load_mtl` answers for a file it cannot open.
            None => Err(tobj::LoadError::OpenFileFailed),
            Some(bytes) => match check_mtl_colours(&mtl, bytes) {
                Ok(()) => tobj::load_mtl_buf(&mut &bytes[..]),
                Err(e) => {
                    colour_error.borrow_mut().get_or_insert(e);
                    Err(tobj::LoadError::MaterialParseError)
                }
            },
        };
        mtl_files.borrow_mut().push(MtlFile { path: mtl, bytes });
        loaded
    };
    let bytes = std::fs::read(path).map_err(|e| anyhow!("{}: not a readable OBJ ({e})", path.display()))?;
    // A last guard for inputs that make tobj itself panic: an error, never a crash. (After a
    // panic the cells above are dropped unread.)
    let loaded =
        std::panic::catch_unwind(AssertUnwindSafe(|| tobj::load_obj_buf(&mut &bytes[..], &LOAD_OPTIONS, load_mtl)))
            .map_err(|_| {
                anyhow!("{}: the OBJ reader (tobj) failed on this file: expected a well-formed OBJ", path.display())
            })?;
    if let Some(e) = colour_error.into_inner() {
        return Err(e);
    }
    let mtl_files = mtl_files.into_inner();
    let (models, materials) = loaded.map_err(|e| match locate_error(&bytes) {
        Some((line, expected)) => anyhow!("{}:{line}: {expected} (tobj: {e})", path.display()),
        None => anyhow!("{}: not a readable OBJ ({e})", path.display()),
    })?;
    if models.iter().all(|m| m.mesh.indices.is_empty()) {
        bail!("{}: no faces: expected an OBJ with at least one triangle", path.display());
    }
    Ok(Loaded { bytes, models, materials, mtl_files })
}

/// A line's first word (its statement's key), split at ASCII whitespace.
fn first_word(line: &[u8]) -> Option<&[u8]> {
    line.split(u8::is_ascii_whitespace).find(|w| !w.is_empty())
}

/// The line of an OBJ that tobj refused, and what was expected there: tobj names no line. The
/// first line that breaks what tobj reads — UTF-8 text, a statement's numbers, a face's
/// vertex references and whether what they refer to exists (counting from 1, or back from −1
/// at that line) — or none, and the error names no line.
fn locate_error(text: &[u8]) -> Option<(usize, String)> {
    let lines: Vec<&[u8]> = text.split(|&b| b == b'\n').collect();
    let key_count = |key: &str| lines.iter().filter(|l| first_word(l) == Some(key.as_bytes())).count();
    let totals = [key_count("v"), key_count("vt"), key_count("vn")];
    let mut seen = [0usize; 3];
    for (n, bytes) in lines.iter().enumerate() {
        let Ok(line) = std::str::from_utf8(bytes) else { return Some((n + 1, "expected UTF-8 text".into())) };
        let words: Vec<&str> = line.split_whitespace().collect();
        let numbers = |k: usize| words.len() > k && words[1..=k].iter().all(|w| w.parse::<f32>().is_ok());
        let expected = match words.first().copied() {
            Some("v") if !numbers(3) => Some("expected three numbers: `v x y z`".to_string()),
            Some("v") => match words[4..] {
                [] | [_, _, _] => None,
                [w] if w.parse::<f32>().is_ok_and(|w| w != 0.0) => None,
                _ => Some("expected `v x y z` and then nothing, a weight w ≠ 0 or a colour r g b".into()),
            },
            Some("vt") if !numbers(2) => Some("expected two numbers: `vt u v`".into()),
            Some("vn") if !numbers(3) => Some("expected three numbers: `vn x y z`".into()),
            Some("f" | "l") => words[1..].iter().find_map(|w| reference_error(w, seen, totals)),
            _ => None,
        };
        if let Some(expected) = expected {
            return Some((n + 1, expected));
        }
        if let Some(k) = ["v", "vt", "vn"].iter().position(|&key| words.first() == Some(&key)) {
            seen[k] += 1;
        }
    }
    None
}

/// What is wrong with one vertex reference of a face (`v`, `v/vt`, `v//vn` or `v/vt/vn`), given
/// the positions, texture coordinates and normals before it (`seen`) and in the file (`total`).
/// tobj checks a kind the file has none of only for its syntax.
fn reference_error(word: &str, seen: [usize; 3], total: [usize; 3]) -> Option<String> {
    let parts: Vec<&str> = word.split('/').collect();
    let syntax =
        || Some(format!("`{word}`: expected vertex references v, v/vt, v//vn or v/vt/vn, each a nonzero integer"));
    if parts.len() > 3 || parts.iter().any(|p| !p.is_empty() && p.parse::<i64>().is_err()) {
        return syntax();
    }
    for (k, part) in parts.iter().enumerate() {
        // v//vn has no texture coordinate; a kind the file has none of goes unchecked.
        if k > 0 && (part.is_empty() || total[k] == 0) {
            continue;
        }
        let i: i64 = part.parse().unwrap_or(0);
        if i == 0 {
            return syntax();
        }
        let (exists, have) = if i > 0 {
            (i as usize <= total[k], format!("the file has {}", total[k]))
        } else {
            (i.unsigned_abs() as usize <= seen[k], format!("only {} come before this line", seen[k]))
        };
        if !exists {
            return Some(format!(
                "`{word}` refers to {} {i}, but {have}",
                ["vertex", "texture coordinate", "normal"][k]
            ));
        }
    }
    None
}

/// The default material of meshes without one: a grey, lightly polished dielectric.
pub fn default_material() -> Material {
    Material::AshikhminShirley(
        AshikhminShirley::new(Vec3::splat(0.04), Vec3::splat(0.6), 200.0, 200.0).expect("valid constants"),
    )
}

fn mtl_material(m: &tobj::Material, mtl: &str) -> Result<(Material, Option<Vec3>, Option<f32>)> {
    let key = |k: &str| format!("{mtl}: material `{}`: {k}", m.name);
    let rgb = |v: Option<[f32; 3]>| v.map(Vec3::from_array);
    let param = |name: &str| -> Result<Option<f32>> {
        m.unknown_param
            .get(name)
            .map(|v| v.trim().parse::<f32>().map_err(|_| anyhow!("{} = {v}: expected a number", key(name))))
            .transpose()
    };
    let rd = rgb(m.diffuse).unwrap_or(Vec3::splat(0.5));
    let material = if m.specular.is_some() || m.shininess.is_some() || m.specular_texture.is_some() {
        let n = m.shininess.unwrap_or(0.0);
        let (nu, nv) = (param("Nu")?.unwrap_or(n), param("Nv")?.unwrap_or(n));
        let rs = rgb(m.specular).unwrap_or(Vec3::splat(0.04));
        Material::AshikhminShirley(
            AshikhminShirley::new(rs, rd, nu, nv).map_err(|e| anyhow!("{}", key(&e.to_string())))?,
        )
    } else {
        Material::Lambert(Lambert::new(rd).map_err(|e| anyhow!("{}", key(&e.to_string())))?)
    };
    let emission = m
        .unknown_param
        .get("Ke")
        .map(|v| parse_rgb(v).ok_or_else(|| anyhow!("{} = {v}: expected three numbers", key("Ke"))))
        .transpose()?;
    let emission = emission.or(rgb(m.emissive)).filter(|e| *e != Vec3::ZERO);
    if let Some(e) = emission
        && (!e.is_finite() || e.min_element() < 0.0)
    {
        bail!("{} = {e}: expected finite radiance >= 0", key("Ke"));
    }
    let rotation = param("anisor")?.map(|t| t * 360.0);
    Ok((material, emission, rotation))
}

/// The textures of MTL material `m` (`map_Kd` → Rd, `map_Ks` → Rs), read relative to the MTL
/// that names them. A texture that is missing or unreadable, or given with options (`-s`,
/// `-o`, …, which lobe does not model), is an error naming the MTL file and line.
fn mtl_maps(b: &mut Builder, m: &tobj::Material, mtl_files: &[MtlFile]) -> Result<super::Maps> {
    let mut map = |key: &str, value: &Option<String>| -> Result<Option<u32>> {
        let Some(name) = value else { return Ok(None) };
        let (mtl, line) = mtl_files
            .iter()
            .find_map(|f| mtl_line(f.bytes.as_deref()?, &m.name, key).map(|line| (f.path.clone(), line)))
            .unwrap_or_else(|| (mtl_files.first().map(|f| f.path.clone()).unwrap_or_default(), 0));
        let at = format!("{}:{line}: {key} {name}", mtl.display());
        if name.trim_start().starts_with('-') {
            bail!("{at}: texture options (-s, -o, -bm, …) are not supported: expected a file name alone");
        }
        let dir = mtl.parent().unwrap_or(Path::new("."));
        b.texture(&dir.join(name.trim())).map(Some).with_context(|| at.clone())
    };
    Ok(super::Maps { rd: map("map_Kd", &m.diffuse_texture)?, rs: map("map_Ks", &m.specular_texture)? })
}

/// The line (from 1) of `key` within material `name` of the MTL `text`.
fn mtl_line(text: &[u8], name: &str, key: &str) -> Option<usize> {
    let mut current = None;
    for (i, line) in String::from_utf8_lossy(text).lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("newmtl") => current = Some(words.collect::<Vec<_>>().join(" ")),
            Some(k) if k == key && current.as_deref() == Some(name) => return Some(i + 1),
            _ => {}
        }
    }
    None
}

fn parse_rgb(s: &str) -> Option<Vec3> {
    let v: Vec<f32> = s.split_whitespace().map(|x| x.parse().ok()).collect::<Option<_>>()?;
    match v.as_slice() {
        [g] => Some(Vec3::splat(*g)),
        [r, g, b] => Some(Vec3::new(*r, *g, *b)),
        _ => None,
    }
}

/// The OBJ statements lobe reads: positions, normals, texture coordinates (for `tangent =
/// "uv"`), faces, objects and groups (tobj splits models by them), materials.
const OBJ_USED: [&str; 8] = ["v", "vn", "vt", "f", "o", "g", "mtllib", "usemtl"];
/// The MTL keys lobe reads (`mtl_material`).
const MTL_USED: [&str; 10] = ["newmtl", "Kd", "Ks", "Ns", "Nu", "Nv", "Ke", "anisor", "map_Kd", "map_Ks"];

/// One warning for a file's statements that lobe does not use (`d`, `Ni`, `illum`, `s`, …),
/// each with the line it first appears on, or none when it uses all it has.
// On the bytes, as `locate_error` reads them: the 76 MB bench mesh took 0.21 s to scan through
// a string per line.
fn ignored_statements(path: &Path, text: &[u8], used: &[&str]) -> Option<String> {
    let mut ignored: Vec<(String, usize)> = Vec::new();
    for (i, line) in text.split(|&b| b == b'\n').enumerate() {
        let Some(key) = first_word(line) else { continue };
        if key.starts_with(b"#")
            || used.iter().any(|u| u.as_bytes() == key)
            || ignored.iter().any(|(k, _)| k.as_bytes() == key)
        {
            continue;
        }
        ignored.push((String::from_utf8_lossy(key).into_owned(), i + 1));
    }
    if ignored.is_empty() {
        return None;
    }
    let list: Vec<String> = ignored.iter().map(|(k, line)| format!("{k} (line {line})")).collect();
    Some(format!("{}: lobe ignores these statements: {}", path.display(), list.join(", ")))
}

/// Adds the meshes of `path` to the builder.
pub fn load(
    b: &mut Builder,
    path: &Path,
    t: &Transform,
    material: Option<u32>,
    rule: Option<TangentRule>,
    rotation: Vec2,
) -> Result<()> {
    let Loaded { bytes, models, materials, mtl_files } = read(path)?;
    b.inputs.add(&bytes);
    b.warnings.extend(ignored_statements(path, &bytes, &OBJ_USED));
    drop(bytes);
    let read_mtls = || mtl_files.iter().filter_map(|m| Some((&m.path, m.bytes.as_deref()?)));
    read_mtls().for_each(|(_, bytes)| b.inputs.add(bytes));
    // A scene-file material makes the whole MTL moot; otherwise its unused keys are named.
    if material.is_none() {
        b.warnings.extend(read_mtls().filter_map(|(mtl, bytes)| ignored_statements(mtl, bytes, &MTL_USED)));
    }
    let mtl_materials = match materials {
        Ok(m) => m,
        // A material from the scene file makes the MTL moot; a missing MTL is a warning, a
        // malformed one an error.
        Err(_) if material.is_some() => Vec::new(),
        Err(e) => {
            if let Some((mtl, line, expected)) = locate_mtl_error(&mtl_files) {
                bail!("{}:{line}: {expected} (tobj: {e})", mtl.display());
            }
            b.warnings.push(format!("{}: its MTL did not load ({e}); using the default material", path.display()));
            Vec::new()
        }
    };
    let mtl_name =
        mtl_files.first().map_or_else(|| path.with_extension("mtl"), |f| f.path.clone()).display().to_string();
    let mut converted = Vec::with_capacity(mtl_materials.len());
    for m in &mtl_materials {
        let (mat, emission, rot) = mtl_material(m, &mtl_name)?;
        let maps = mtl_maps(b, m, &mtl_files)?;
        converted.push((b.add_textured_material(mat, maps), emission, rot));
    }
    let default = b.add_material(default_material());
    let q = t.rotation();
    let mut skipped = 0usize;
    for model in &models {
        let mesh = &model.mesh;
        let (mat, emission, rot) = match (material, mesh.material_id.and_then(|i| converted.get(i))) {
            (Some(m), _) => (m, None, None),
            (None, Some(&(m, e, r))) => (m, e, r),
            (None, None) => (default, None, None),
        };
        let positions: Vec<Vec3> =
            mesh.positions.chunks_exact(3).map(|p| q * (Vec3::new(p[0], p[1], p[2]) * t.scale) + t.translate).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            bail!("{}: object `{}`: vertex {} is not finite", path.display(), model.name, i + 1);
        }
        if let Some(i) = positions.iter().position(|p| p.abs().max_element() > super::MAX_EXTENT) {
            bail!(
                "{}: object `{}`: vertex {} lies {:.3e} from the camera, transformed: expected at most {:e} (lobe's geometry is f32)",
                path.display(),
                model.name,
                i + 1,
                positions[i].abs().max_element(),
                super::MAX_EXTENT
            );
        }
        // As positions must be: a NaN normal had flat-shaded the whole mesh without a word,
        // and a NaN texture coordinate silently dropped its UV tangents.
        for (what, values, width) in [("normal", &mesh.normals, 3), ("texture coordinate", &mesh.texcoords, 2)] {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                bail!(
                    "{}: object `{}`: the {what} of vertex {} is not finite",
                    path.display(),
                    model.name,
                    i / width + 1
                );
            }
        }
        let mut normals: Vec<Vec3> =
            mesh.normals.chunks_exact(3).map(|n| (q * Vec3::new(n[0], n[1], n[2])).normalize_or_zero()).collect();
        if normals.len() != positions.len() || normals.contains(&Vec3::ZERO) {
            normals.clear(); // flat shading
        }
        let uvs: Vec<Vec2> = mesh.texcoords.chunks_exact(2).map(|u| Vec2::new(u[0], u[1])).collect();
        let has_uvs = uvs.len() == positions.len();
        let maps = b.maps[mat as usize];
        if maps.any() && !has_uvs {
            bail!(
                "{}: object `{}`: its material has a texture: expected texture coordinates (vt) on every vertex",
                path.display(),
                model.name
            );
        }
        // The vertices in space-filling-curve order, so that a BVH leaf's vertices lie close
        // in memory (docs/performance.md measures it).
        let (order, rank) = spatial_order(&positions);
        let (positions, normals, uvs) = (permute(positions, &order), permute(normals, &order), permute(uvs, &order));
        let mut tangents = vec![Vec3::ZERO; if has_uvs { positions.len() } else { 0 }];
        let shape_index = b.shapes.len() as u32;
        let mesh_index = b.meshes.len() as u32;
        let first_vertex = u32::try_from(b.vertices.positions.len())
            .ok()
            .filter(|&n| n as usize + positions.len() <= u32::MAX as usize)
            .ok_or_else(|| {
                anyhow!(
                    "{}: object `{}`: the scene's meshes would hold more than 2³² − 1 vertices: expected fewer",
                    path.display(),
                    model.name
                )
            })?;
        b.vertices.positions.extend_from_slice(&positions);
        for f in mesh.indices.chunks_exact(3) {
            let idx = [f[0], f[1], f[2]].map(|i| rank[i as usize]);
            let v = idx.map(|i| positions[i as usize]);
            if !((v[1] - v[0]).cross(v[2] - v[0]).length_squared() > 0.0) {
                skipped += 1;
                continue;
            }
            if has_uvs {
                // dP/du from the triangle's texture-coordinate deltas, summed per vertex.
                let (du1, du2) =
                    (uvs[idx[1] as usize] - uvs[idx[0] as usize], uvs[idx[2] as usize] - uvs[idx[0] as usize]);
                let det = du1.x * du2.y - du1.y * du2.x;
                if det != 0.0 {
                    let dpdu = ((v[1] - v[0]) * du2.y - (v[2] - v[0]) * du1.y) / det;
                    for &i in &idx {
                        tangents[i as usize] += dpdu;
                    }
                }
            }
            let p = b.add_triangle(idx.map(|i| first_vertex + i), shape_index);
            if let Some(e) = emission {
                b.emitters.push((p, e));
            }
        }
        let tangent = rule.unwrap_or(if has_uvs { TangentRule::Uv } else { TangentRule::Around(Vec3::Y) });
        let rotation = rot.map_or(rotation, |deg| Vec2::new(deg.to_radians().cos(), deg.to_radians().sin()));
        b.add_shape(Shape { material: mat, tangent, rotation, mesh: Some(mesh_index), maps });
        let uvs = if maps.any() { uvs } else { Vec::new() };
        b.meshes.push(Mesh { first_vertex, normals, tangents, uvs });
    }
    if skipped > 0 {
        b.warnings.push(format!("{}: skipped {skipped} degenerate (zero-area) triangles", path.display()));
    }
    Ok(())
}

/// The vertices sorted along a Morton curve over their bounds: (the new order's original
/// indices, each original index's new one).
fn spatial_order(positions: &[Vec3]) -> (Vec<u32>, Vec<u32>) {
    let (lo, hi) = positions.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    // 21 bits per axis, the most a 64-bit code holds.
    let scale = ((1u32 << 21) - 1) as f32 / (hi - lo).max_element().max(f32::MIN_POSITIVE);
    let code = |p: Vec3| {
        let [x, y, z] = ((p - lo) * scale).to_array().map(|c| c as u32);
        obvhs::ploc::morton::morton_encode_u64(x, y, z)
    };
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.sort_by_cached_key(|&i| code(positions[i as usize]));
    let mut rank = vec![0u32; positions.len()];
    for (new, &old) in order.iter().enumerate() {
        rank[old as usize] = new as u32;
    }
    (order, rank)
}

/// Per-vertex `values` in the new `order`; left as they are unless one per vertex.
fn permute<T: Copy>(values: Vec<T>, order: &[u32]) -> Vec<T> {
    if values.len() != order.len() {
        return values;
    }
    order.iter().map(|&i| values[i as usize]).collect()
}

/// `lobe render model.obj`: the mesh framed by a camera on +z, slightly above, with a 35°
/// field of view; one quad light of radiance 15 above and in front of it, facing it, as
/// wide as the mesh's bounding sphere; an environment of 0.1.
pub fn default_scene(path: &Path, overrides: &super::Overrides) -> Result<super::Scene> {
    let models = read(path)?.models;
    // In f64: framing a mesh whose coordinates reach ~1e30 squares them, and an f32 overflow
    // there wrote NaN into the scene text.
    let (mut lo, mut hi) = (DVec3::MAX, DVec3::MIN);
    for p in models.iter().flat_map(|m| m.mesh.positions.chunks_exact(3)) {
        let p = Vec3::new(p[0], p[1], p[2]).as_dvec3();
        if p.is_finite() {
            (lo, hi) = (lo.min(p), hi.max(p));
        }
    }
    if !(lo.x <= hi.x) {
        bail!("{}: no finite vertices", path.display());
    }
    let center = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).length()).max(1e-6);
    let fov = 35.0f64;
    let eye = center + DVec3::new(0.0, 0.35, 1.0).normalize() * (1.15 * radius / (0.5 * fov.to_radians()).sin());
    let light_center = center + DVec3::new(0.0, 2.0, 1.5) * radius;
    let facing = (center - light_center).normalize();
    // The farthest this framing puts the mesh's box or the light from the camera.
    let reach = (hi - eye).abs().max((lo - eye).abs()).max((light_center - eye).abs() + radius).max_element();
    if reach > super::MAX_EXTENT as f64 {
        bail!(
            "{}: the mesh is {:.3e} across, and framed by the default camera it would reach {reach:.3e} from it: expected at most {:e} (lobe's geometry is f32)",
            path.display(),
            2.0 * radius,
            super::MAX_EXTENT
        );
    }
    let e1 = DVec3::X * radius;
    let e2 = facing.cross(e1).normalize() * radius; // e1 × e2 points along `facing`
    let corner = light_center - 0.5 * (e1 + e2);
    let abs = std::fs::canonicalize(path).with_context(|| format!("cannot resolve {}", path.display()))?;
    let super::Settings { width, height, .. } = super::Settings::default();
    let text = format!(
        r#"
[camera]
position = [{:?}, {:?}, {:?}]
look_at = [{:?}, {:?}, {:?}]
fov_y = {fov}
[film]
width = {width}
height = {height}
[environment]
radiance = 0.1
[[shapes]]
type = "mesh"
file = {:?}
[[lights]]
type = "quad"
corner = [{:?}, {:?}, {:?}]
edge1 = [{:?}, {:?}, {:?}]
edge2 = [{:?}, {:?}, {:?}]
radiance = 15.0
"#,
        eye.x,
        eye.y,
        eye.z,
        center.x,
        center.y,
        center.z,
        abs.display().to_string(),
        corner.x,
        corner.y,
        corner.z,
        e1.x,
        e1.y,
        e1.z,
        e2.x,
        e2.y,
        e2.z
    );
    let mut table: toml::Table = toml::from_str(&text)
        .map_err(|e| anyhow!("{}: cannot frame the mesh in a default scene: {e}", path.display()))?;
    let what = format!("{} (default scene after -D overrides)", path.display());
    let file = super::settings::file_with_defines(&mut table, &overrides.defines, &what)?;
    super::Scene::from_file(file, &table, Path::new("."), overrides).with_context(|| format!("{}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_obj_too_large_for_memory_is_refused_before_reading() {
        let e = check_fits(Path::new("huge.obj"), 3 << 30, 16 << 30).unwrap_err().to_string();
        assert_eq!(
            e,
            "huge.obj: loading it would need about 24.0 GiB (8× its 3.0 GiB), more than the 16.0 GiB available"
        );
        assert!(check_fits(Path::new("ok.obj"), 1 << 30, 16 << 30).is_ok());
        assert!(available_memory().is_none_or(|m| m > 0));
    }

    /// Every OBJ tobj refuses here has its line found, and none it reads is blamed: the
    /// locator follows tobj's rules, and this holds it to them.
    #[test]
    fn the_line_tobj_refuses_is_named() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let refused: [(String, usize, &str); 12] = [
            (format!("{tri}v 0 1\nf 1 2 3\n"), 4, "three numbers"),
            (format!("{tri}v a b c\n"), 4, "three numbers"),
            (format!("{tri}v 0 1 0 0\n"), 4, "w ≠ 0"),
            (format!("{tri}v 0 1 0 1 1\n"), 4, "colour r g b"),
            (format!("{tri}vt 1\n"), 4, "two numbers"),
            (format!("{tri}vn 0 0\n"), 4, "three numbers"),
            (format!("{tri}f 1 2 x\n"), 4, "`x`: expected vertex references"),
            (format!("{tri}f 1/2/3/4 2 3\n"), 4, "`1/2/3/4`"),
            (format!("{tri}f 1 2 3\nf 1 2 4\n"), 5, "`4` refers to vertex 4, but the file has 3"),
            (format!("{tri}f -1 -2 -4\nv 0 0 1\n"), 4, "`-4` refers to vertex -4, but only 3 come before this line"),
            (format!("{tri}vn 0 0 1\nf 1//1 2//1 3//2\n"), 5, "`3//2` refers to normal 2, but the file has 1"),
            (format!("{tri}f 1 2 0\n"), 4, "`0`"),
        ];
        let tobj_reads = |text: &str| {
            tobj::load_obj_buf(&mut text.as_bytes(), &LOAD_OPTIONS, |_| Err(tobj::LoadError::OpenFileFailed)).is_ok()
        };
        for (text, line, expected) in &refused {
            assert!(!tobj_reads(text), "{text}");
            let (at, message) = locate_error(text.as_bytes()).unwrap_or_else(|| panic!("{text}: no line found"));
            assert_eq!(at, *line, "{text}");
            assert!(message.contains(expected), "{text}: {message}");
        }
        let mut not_utf8 = tri.as_bytes().to_vec();
        not_utf8.extend(b"f 1 2 3\n# \xff\n");
        assert_eq!(locate_error(&not_utf8).map(|(at, _)| at), Some(5));
        // Read by tobj: a forward reference, a kind the file has none of, v//vn, a weight and
        // relative references, colours.
        for text in [
            format!("{tri}f 1 2 4\nv 0 0 1\n"),
            format!("{tri}f 1/7 2/7 3/7\n"),
            format!("{tri}vn 0 0 1\nf 1//1 2//1 3//-1\n"),
            format!("{tri}v 0 0 1 2\nf -1 -2 -3 1\n"),
            "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n".to_string(),
        ] {
            assert!(tobj_reads(&text), "{text}");
            assert_eq!(locate_error(text.as_bytes()), None, "{text}");
        }
    }
}
