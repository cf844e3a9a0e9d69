//! Render settings: their defaults (the one place they are written), how a scene file's
//! `[film]` and `[render]` and a caller's overrides make them, and the command line's `-D`
//! key paths, which patch the file before it is read.

use super::file::SceneFile;
use crate::brdf::Sampling;
use crate::sampler::SamplerKind;
use anyhow::{Result, anyhow, bail};

/// Largest film accepted: 2¹⁶ on a side and 2²⁸ pixels (the film then needs ~13 GiB).
const MAX_SIDE: u32 = 1 << 16;
const MAX_PIXELS: u64 = 1 << 28;

/// Render settings, from `[film]` and `[render]`, overridable on the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Surface interactions per path: 1 is direct lighting only.
    pub max_bounces: u32,
    /// Russian roulette may end a path from this interaction on; at least `max_bounces` turns it off.
    pub rr_depth: u32,
    /// Read as the scene loads, which gives it to every material: choose it through
    /// `Overrides`; on a loaded scene it only records the choice.
    pub sampling: Sampling,
    pub sampler: SamplerKind,
    pub seed: u64,
    /// Largest luminance a path sample may carry; none by default (clamping biases).
    pub clamp: Option<f32>,
}

impl Default for Settings {
    /// The documented defaults (README, "Scene files"); a scene file must give its film's size,
    /// and `lobe render mesh.obj` takes this one.
    fn default() -> Self {
        Settings {
            width: 512,
            height: 512,
            spp: 64,
            max_bounces: 8,
            // pbrt-v4 starts roulette at the same depth.
            rr_depth: 3,
            sampling: Sampling::Mis,
            sampler: SamplerKind::Multijitter,
            seed: 0,
            clamp: None,
        }
    }
}

/// What a caller changes in a scene as it loads: `-D` key paths applied to the file first (the
/// command line's), then the typed settings, which win over the file and the key paths alike.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub defines: Vec<Define>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub max_bounces: Option<u32>,
    pub sampling: Option<Sampling>,
    pub sampler: Option<SamplerKind>,
    pub seed: Option<u64>,
}

impl Overrides {
    /// Only these `-D` key paths.
    pub fn defines(defines: Vec<Define>) -> Self {
        Overrides { defines, ..Overrides::default() }
    }
}

impl Settings {
    /// The settings of `file` with `overrides`, checked: a bad value names its key.
    pub(super) fn of(file: &SceneFile, overrides: &Overrides) -> Result<Settings> {
        let r = &file.render;
        let sampling = match overrides.sampling {
            Some(s) => s,
            None => Sampling::from_name(&r.sampling).ok_or_else(|| {
                let known = Sampling::names().collect::<Vec<_>>().join(", ");
                anyhow!("render.sampling = \"{}\": expected one of {known}", r.sampling)
            })?,
        };
        let sampler = match overrides.sampler {
            Some(s) => s,
            None => SamplerKind::from_name(&r.sampler).ok_or_else(|| {
                let known = SamplerKind::names().collect::<Vec<_>>().join(", ");
                anyhow!("render.sampler = \"{}\": expected one of {known}", r.sampler)
            })?,
        };
        let s = Settings {
            width: overrides.width.unwrap_or(file.film.width),
            height: overrides.height.unwrap_or(file.film.height),
            spp: overrides.spp.unwrap_or(r.spp),
            max_bounces: overrides.max_bounces.unwrap_or(r.max_bounces),
            rr_depth: r.rr_depth,
            sampling,
            sampler,
            seed: overrides.seed.unwrap_or(r.seed),
            clamp: r.clamp,
        };
        check_resolution(s.width, s.height)?;
        if s.spp == 0 {
            bail!("render.spp = 0: expected at least 1 sample per pixel");
        }
        if s.max_bounces == 0 {
            bail!("render.max_bounces = 0: expected at least 1 (1 = direct lighting only)");
        }
        if let Some(c) = s.clamp {
            super::positive(c, "render.clamp")?;
        }
        Ok(s)
    }
}

/// Refuses a film before anything is allocated for it.
pub fn check_resolution(w: u32, h: u32) -> Result<()> {
    if w == 0 || h == 0 {
        bail!("film is {w}×{h}: expected a width and height of at least 1");
    }
    if w > MAX_SIDE || h > MAX_SIDE {
        bail!("film is {w}×{h}: too large; expected at most {MAX_SIDE} pixels a side");
    }
    if w as u64 * h as u64 > MAX_PIXELS {
        bail!(
            "film is {w}×{h}: too large (the film alone would need {:.1} GiB); expected at most {MAX_SIDE} a side and {MAX_PIXELS} pixels",
            (w as f64 * h as f64 * crate::film::BYTES_PER_PIXEL as f64) / (1u64 << 30) as f64
        );
    }
    Ok(())
}

/// One `-D key=value`: a dotted key path into the scene file and the TOML value to put there.
#[derive(Clone, Debug, PartialEq)]
pub struct Define {
    pub key: Vec<String>,
    pub value: toml::Value,
}

/// Parses each of `defs` with `parse_define`, stopping at the first that fails.
pub fn parse_defines<S: AsRef<str>>(defs: impl IntoIterator<Item = S>) -> Result<Vec<Define>> {
    defs.into_iter().map(|d| parse_define(d.as_ref())).collect()
}

/// Parses `-D key=value`: a dotted key path and a TOML value (a bare word is a string).
pub fn parse_define(s: &str) -> Result<Define> {
    let (key, value) = s.split_once('=').ok_or_else(|| anyhow!("-D {s}: expected key=value, e.g. render.spp=16"))?;
    let key: Vec<String> = key.trim().split('.').map(str::to_owned).collect();
    if key.iter().any(String::is_empty) {
        bail!("-D {s}: expected a dotted key such as materials.polished.nu");
    }
    let text = value.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {text}"))
        .map(|mut t| t.remove("v").unwrap_or(toml::Value::String(text.to_owned())))
        .unwrap_or_else(|_| toml::Value::String(text.to_owned()));
    Ok(Define { key, value })
}

/// Applies `defines` to a parsed scene table and reads the result as a scene file; `what`
/// names the scene in the error.
pub(super) fn file_with_defines(table: &mut toml::Table, defines: &[Define], what: &str) -> Result<SceneFile> {
    for d in defines {
        let (last, parents) = d.key.split_last().expect("non-empty key path");
        let mut t = &mut *table;
        for key in parents {
            let entry = t.entry(key.clone()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            t = entry.as_table_mut().ok_or_else(|| anyhow!("-D {}: {key} is not a table", d.key.join(".")))?;
        }
        t.insert(last.clone(), d.value.clone());
    }
    table.clone().try_into().map_err(|e| anyhow!("{what}: {e}"))
}
