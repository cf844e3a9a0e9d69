//! `lobe render`: a scene file or an OBJ to an EXR, with its checks before any work.

use super::seed_parser;
use anyhow::{Context, Result, bail};
use clap::Args;
use lobe::brdf::Sampling;
use lobe::scene::{self, Scene};
use lobe::{output, render};
use std::path::PathBuf;

#[derive(Args)]
pub struct RenderArgs {
    /// The scene: a TOML scene file, or an OBJ file.
    scene: PathBuf,
    /// The EXR to write (float32 linear RGB); default: the scene's name with .exr, here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write an 8-bit sRGB PNG preview.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Exposure of the PNG preview, in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// Extra EXR layers, comma-separated: variance, albedo, normal, depth.
    #[arg(long, value_delimiter = ',')]
    layers: Vec<Layer>,
    /// Samples per pixel (overrides render.spp).
    #[arg(long)]
    spp: Option<u32>,
    /// Film width in pixels (overrides film.width).
    #[arg(long)]
    width: Option<u32>,
    /// Film height in pixels (overrides film.height).
    #[arg(long)]
    height: Option<u32>,
    /// Surface interactions per path, 1 = direct lighting only (overrides render.max_bounces).
    #[arg(long)]
    max_bounces: Option<u32>,
    /// BRDF sampling strategy (overrides render.sampling).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(Sampling::names()))]
    sampling: Option<String>,
    /// Random seed (overrides render.seed).
    #[arg(long, value_parser = seed_parser())]
    seed: Option<u64>,
    /// Worker threads; default: one per core. The image is identical for any count.
    #[arg(long)]
    threads: Option<usize>,
    /// Stop after this many seconds, at a sample boundary, and write what is done.
    #[arg(long, allow_negative_numbers = true)]
    time_limit: Option<f64>,
    /// Override any scene key: -D render.spp=16 -D materials.polished.nu=1000.
    #[arg(short = 'D', value_name = "KEY=VALUE")]
    define: Vec<String>,
    /// Write the run's statistics as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Layer {
    Variance,
    Albedo,
    Normal,
    Depth,
}

pub fn run(args: RenderArgs) -> Result<()> {
    let overrides = scene::Overrides {
        defines: scene::parse_defines(&args.define)?,
        width: args.width,
        height: args.height,
        spp: args.spp,
        max_bounces: args.max_bounces,
        sampling: args.sampling.as_deref().map(|name| Sampling::from_name(name).expect("clap checked the name")),
        seed: args.seed,
        sampler: None,
    };
    let time_limit = match args.time_limit {
        Some(t) if !(t > 0.0 && t.is_finite()) => bail!("--time-limit {t}: expected a positive number of seconds"),
        t => t.map(std::time::Duration::from_secs_f64),
    };
    if args.threads == Some(0) {
        bail!("--threads 0: expected at least 1");
    }
    if !args.exposure.is_finite() {
        bail!("--exposure {}: expected a finite number of stops", args.exposure);
    }
    // `scene.v2.toml` → `scene.v2.exr`: the stem with .exr added, where `with_extension` would
    // have replaced its `.v2`.
    let output = args.output.clone().unwrap_or_else(|| {
        let mut name = args.scene.file_stem().unwrap_or_default().to_os_string();
        name.push(".exr");
        PathBuf::from(name)
    });
    output::check_extension("-o", &output, "exr")?;
    if let Some(png) = &args.png {
        output::check_extension("--png", png, "png")?;
    }
    for path in [Some(&output), args.png.as_ref(), args.stats.as_ref()].into_iter().flatten() {
        output::check_writable(path)?;
    }
    let scene = Scene::load(&args.scene, &overrides)?;
    for w in &scene.warnings {
        eprintln!("lobe: warning: {w}");
    }
    let s = scene.settings;
    let bar = indicatif::ProgressBar::new(s.width as u64 * s.height as u64 * s.spp as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent}% {elapsed_precise} eta {eta}")
            .expect("a valid template"),
    );
    let interrupt = watch_for_ctrl_c();
    let aovs = args.layers.iter().any(|l| matches!(l, Layer::Albedo | Layer::Normal | Layer::Depth));
    let options = render::Options { threads: args.threads, time_limit, interrupt: Some(interrupt), aovs };
    let rendered = render::render(&scene, options, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    let film = &rendered.film;
    let layers = output::Layers {
        variance: args.layers.iter().any(|l| matches!(l, Layer::Variance)),
        albedo: args.layers.iter().any(|l| matches!(l, Layer::Albedo)),
        normal: args.layers.iter().any(|l| matches!(l, Layer::Normal)),
        depth: args.layers.iter().any(|l| matches!(l, Layer::Depth)),
    };
    output::write_exr(&output, film, layers)?;
    if let Some(png) = &args.png {
        output::write_png(png, &film.image(), args.exposure)?;
    }
    let stats = render::RenderStats::new(&scene, &rendered);
    if let Some(path) = &args.stats {
        output::write_atomically(path, |tmp| {
            std::fs::write(tmp, serde_json::to_string_pretty(&stats)? + "\n")
                .with_context(|| format!("cannot write {}", path.display()))
        })?;
    }
    eprintln!("{}; wrote {}", stats.summary(), output.display());
    match rendered.stopped {
        None => Ok(()),
        Some(render::Stop::TimeLimit) => {
            bail!(
                "the time limit stopped the render at {} of {} spp; the image so far is in {}",
                film.spp,
                s.spp,
                output.display()
            )
        }
        Some(render::Stop::Interrupted) => {
            bail!("interrupted at {} of {} spp; the image so far is in {}", film.spp, s.spp, output.display())
        }
    }
}

/// The first Ctrl-C asks the render to stop at the next sample boundary (the image so far is
/// then written); a second one exits at once. No output is being written while rendering,
/// and outputs are written under temporary names, so neither leaves half a file behind.
fn watch_for_ctrl_c() -> &'static std::sync::atomic::AtomicBool {
    use std::sync::atomic::{AtomicBool, Ordering};
    static INTERRUPTED: AtomicBool = AtomicBool::new(false);
    let installed = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            eprintln!("\nlobe: interrupted again; exiting now without writing");
            output::remove_partial();
            std::process::exit(130);
        }
        eprintln!(
            "\nlobe: interrupted; finishing the current samples and writing the image (Ctrl-C again to quit now)"
        );
    });
    if let Err(e) = installed {
        eprintln!("lobe: warning: Ctrl-C will not save the image so far ({e})");
    }
    &INTERRUPTED
}
