//! `lobe merge`: parts of one render, rendered by sample range, into one EXR.

use anyhow::Result;
use clap::Args;
use lobe::output;
use lobe::parts::{self, NamedPart};
use std::path::PathBuf;

#[derive(Args)]
pub struct MergeArgs {
    /// The parts: EXRs that `lobe render --samples A..B` wrote (any order). They must be of
    /// one scene and settings (their fingerprints) and hold consecutive sample ranges.
    #[arg(required = true, value_name = "PART.exr")]
    parts: Vec<PathBuf>,
    /// The EXR to write: bit-identical to one render of all the parts' samples, with the
    /// parts' layers. Nothing is written if the parts are refused.
    #[arg(short, long, value_name = "OUT.exr")]
    output: PathBuf,
    /// Keep the exact sums in the output, to merge it again or --resume it (as
    /// `lobe render --sums`).
    #[arg(long)]
    sums: bool,
}

pub fn run(args: MergeArgs) -> Result<()> {
    output::check_extension("-o", &args.output, "exr")?;
    output::check_writable(&args.output)?;
    let named = args
        .parts
        .iter()
        .map(|path| Ok(NamedPart { path: path.clone(), part: output::read_part(path)? }))
        .collect::<Result<Vec<_>>>()?;
    let merged = parts::merge(named)?;
    output::write_exr(&args.output, &merged.film, merged.layers, args.sums.then_some(merged.fingerprint.as_str()))?;
    let (film, samples) = (&merged.film, merged.film.samples());
    eprintln!(
        "merged {} parts: {}×{}, samples {}..{}; wrote {}",
        args.parts.len(),
        film.width,
        film.height,
        samples.start,
        samples.end,
        args.output.display()
    );
    Ok(())
}
