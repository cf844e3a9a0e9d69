//! `lobe compare`: a render against a reference, by statistics.

use anyhow::{Result, bail};
use clap::Args;
use lobe::output;
use std::path::PathBuf;

#[derive(Args)]
pub struct CompareArgs {
    /// The image under test.
    a: PathBuf,
    /// The reference.
    b: PathBuf,
    /// The reference's per-sample variance: an EXR's `variance.*` layer, or its RGB when it has
    /// none. Default: B's own `variance.*` layer, when it has one.
    #[arg(long)]
    variance: Option<PathBuf>,
    /// The test image's samples per pixel; default: A's `spp` header attribute.
    #[arg(long)]
    spp: Option<u32>,
    /// Write a false-colour error image (|z| / threshold, or 10× relative error).
    #[arg(long)]
    diff: Option<PathBuf>,
}

/// Returns whether the comparison passed.
pub fn run(args: CompareArgs) -> Result<bool> {
    if let Some(diff) = &args.diff {
        output::check_extension("--diff", diff, "png")?;
        output::check_writable(diff)?;
    }
    let a = output::read_image(&args.a)?;
    let b = output::read_image(&args.b)?;
    let variance = match &args.variance {
        Some(path) => {
            let v = output::read_image(path)?;
            Some(v.variance.unwrap_or(v.rgb))
        }
        None => b.variance.clone(),
    };
    let spp = args.spp.or(a.spp);
    let z_input = match (&variance, spp) {
        (Some(v), Some(test_spp)) => Some(lobe::compare::Noise {
            reference_variance: v,
            reference_spp: b.spp,
            test_variance: a.variance.as_deref(),
            test_spp,
        }),
        (Some(_), None) => bail!("{}: no `spp` attribute; pass --spp", args.a.display()),
        (None, _) => None,
    };
    let c = lobe::compare::compare(&a, &b, z_input).map_err(|e| anyhow::anyhow!("{e}"))?;
    let rgb = |v: glam::DVec3| format!("{:.6} {:.6} {:.6}", v.x, v.y, v.z);
    out!("mean A      {}", rgb(c.mean_a));
    out!("mean B      {}", rgb(c.mean_b));
    out!("RMSE        {}", rgb(c.rmse));
    out!("relMSE      {}", rgb(c.rel_mse));
    out!("max error   {:.6}", c.max_error);
    out!("non-finite  A {} B {}", c.nonfinite_a, c.nonfinite_b);
    if let Some(z) = &c.z {
        out!(
            "pixels      {} of {} within |z| <= {:.2}: {} failed, at most {} may at {} spp",
            z.pixels_passed,
            z.pixels,
            z.pixel_threshold,
            z.pixels - z.pixels_passed,
            z.pixels_allowed_to_fail,
            z.spp
        );
        out!(
            "blocks      largest |z| {:.2}, the {}×{} block at ({}, {}) (need <= {:.2})",
            z.block_z,
            z.worst_block.side,
            z.worst_block.side,
            z.worst_block.x,
            z.worst_block.y,
            z.block_threshold
        );
        out!("mean bias z {} (need |z| <= {:.2})", rgb(z.bias_z), z.bias_threshold);
    }
    if let Some(diff) = &args.diff {
        output::write_png(diff, &lobe::compare::error_colours(&a, &b, z_input), 0.0)?;
    }
    let verdict = match (&c.z, c.passed()) {
        (_, false) => "FAIL",
        (Some(_), true) => "PASS",
        (None, true) => "PASS (no variance image: only finiteness was tested)",
    };
    out!("{verdict}: {} against {}", args.a.display(), args.b.display());
    Ok(c.passed())
}
