//! The fingerprint of a loaded scene: a hash of everything that decides the numbers its
//! samples draw and the values they take, so that sample ranges rendered apart (on other
//! machines, in other runs) can be checked to belong together before they are merged.

use super::Settings;
use crate::sampler::SamplerKind;
use anyhow::{Context, Result};
use sha2::{Digest, Sha256};

/// The contents of every file a scene read (meshes, MTLs, maps), hashed as they are read, in
/// that order: the bytes a loader already holds, so no file is read again to fingerprint it.
#[derive(Default)]
pub(super) struct Inputs(Sha256);

impl Inputs {
    pub(super) fn add(&mut self, bytes: &[u8]) {
        self.0.update((bytes.len() as u64).to_le_bytes());
        self.0.update(bytes);
    }
}

/// SHA-256 (32 hex digits of it) over lobe's version, the scene file as resolved (after `-D`
/// overrides, re-serialised, so comments and layout do not count), the settings as
/// resolved (after the command line's), and the digest of the contents of every file the
/// scene read (meshes, MTLs, maps) in the order it read them (`Inputs`). Left out, so that
/// they may differ:
/// - the files' names (`shapes[].file`, `environment.map`): the same scene at another path,
///   on another machine, is the same scene;
/// - `render.spp`, except under the multijitter sampler, whose strata are laid over the
///   render's count: under the others sample k's numbers do not depend on it, so a render
///   may be resumed or extended to more samples.
pub(super) fn fingerprint(resolved: &toml::Table, settings: &Settings, inputs: Inputs) -> Result<String> {
    let mut hash = Sha256::new();
    hash.update(concat!("lobe ", env!("CARGO_PKG_VERSION"), "\n"));
    let mut table = resolved.clone();
    for (section, key) in [("render", "spp"), ("environment", "map")] {
        if let Some(t) = table.get_mut(section).and_then(toml::Value::as_table_mut) {
            t.remove(key);
        }
    }
    if let Some(shapes) = table.get_mut("shapes").and_then(toml::Value::as_array_mut) {
        for shape in shapes.iter_mut().filter_map(toml::Value::as_table_mut) {
            shape.remove("file");
        }
    }
    hash.update(toml::to_string(&table).context("the resolved scene re-serialised")?);
    let spp = if settings.sampler == SamplerKind::Multijitter { settings.spp } else { 0 };
    hash.update(format!("\n{:?}\n", Settings { spp, ..*settings }));
    hash.update(inputs.0.finalize());
    Ok(hash.finalize()[..16].iter().map(|b| format!("{b:02x}")).collect())
}
