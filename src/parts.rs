//! Renders split by sample range, put back together: `lobe merge` and `lobe render --resume`.
//! A film's sums are exact (`film::ExactSum`), so parts that hold consecutive ranges of one
//! scene's samples add up to the bits of the film that one render of them all makes.

use crate::output::Part;
use anyhow::{Result, bail};
use std::path::PathBuf;

/// One part and the file it came from, for the messages.
pub struct NamedPart {
    pub path: PathBuf,
    pub part: Part,
}

/// The parts added into one: they must be of one scene (fingerprint), film size and set of
/// layers, and their sample ranges must follow one another with no gap and no overlap, in
/// any order given. Refused otherwise, naming the files.
pub fn merge(mut parts: Vec<NamedPart>) -> Result<Part> {
    let Some(first) = parts.first() else { bail!("no parts to merge") };
    let (fingerprint, layers) = (first.part.fingerprint.clone(), first.part.layers);
    let size = (first.part.film.width, first.part.film.height, first.part.film.has_aovs());
    let name = |p: &NamedPart| p.path.display().to_string();
    for p in &parts[1..] {
        let film = &p.part.film;
        if p.part.fingerprint != fingerprint {
            bail!(
                "{} is of another scene or settings than {} (fingerprint {} against {}): expected parts of one render",
                name(p),
                name(first),
                p.part.fingerprint,
                fingerprint
            );
        }
        if (film.width, film.height, film.has_aovs()) != size || p.part.layers != layers {
            bail!("{} has other dimensions or layers than {}: expected parts of one render", name(p), name(first));
        }
    }
    parts.sort_by_key(|p| p.part.film.first);
    for pair in parts.windows(2) {
        let (a, b) = (pair[0].part.film.samples(), pair[1].part.film.samples());
        if b.start < a.end {
            bail!(
                "{} (samples {}..{}) and {} (samples {}..{}) overlap: expected each sample in one part",
                name(&pair[0]),
                a.start,
                a.end,
                name(&pair[1]),
                b.start,
                b.end
            );
        }
        if b.start > a.end {
            bail!(
                "samples {}..{} are in no part (a gap between {} and {}): expected consecutive ranges",
                a.end,
                b.start,
                name(&pair[0]),
                name(&pair[1])
            );
        }
    }
    let mut parts = parts.into_iter();
    let mut merged = parts.next().expect("checked non-empty").part;
    for p in parts {
        merged.film.append(&p.part.film);
    }
    Ok(merged)
}
