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
    /// The instruction set of the render loop; default: the LOBE_ISA variable's, or else the
    /// widest this CPU has. The image is identical for each (the summary line names it).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(lobe::isa::Isa::ALL.map(|(name, _)| name)))]
    isa: Option<String>,
    /// Stop after this many seconds, at a sample boundary, and write what is done (which
    /// --resume continues).
    #[arg(long, allow_negative_numbers = true)]
    time_limit: Option<f64>,
    /// Render only sample indices A to B-1 of every pixel (A..B, within 0..spp): the numbers a
    /// full render draws for them. `lobe merge` puts such parts together, bit for bit.
    #[arg(long, value_name = "A..B", value_parser = lobe::film::parse_samples)]
    samples: Option<std::ops::Range<u32>>,
    /// Continue the partial render in this EXR (from Ctrl-C, SIGTERM or --time-limit) to the
    /// scene's spp (or --spp, or the end of --samples): the result is bit-identical to a render
    /// that was never stopped. A partial of another scene or settings is refused.
    #[arg(long, value_name = "PARTIAL.exr")]
    resume: Option<PathBuf>,
    /// Also write the film's exact sums, the sample range and the scene's fingerprint, which
    /// --resume and `lobe merge` take (~50 bytes a pixel more). Always so with --samples and
    /// for a render stopped early.
    #[arg(long)]
    sums: bool,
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
    let isa = args.isa.as_deref().map(|name| lobe::isa::Isa::named(name, "--isa")).transpose()?;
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
    let partial = args.resume.as_ref().map(|p| output::read_part(p).map(|part| (p, part))).transpose()?;
    let scene = Scene::load(&args.scene, &overrides)?;
    for w in &scene.warnings {
        eprintln!("lobe: warning: {w}");
    }
    let s = scene.settings;
    let target = args.samples.clone().unwrap_or(0..s.spp);
    if target.end > s.spp {
        bail!("--samples {}..{}: expected a range within 0..{} (the scene's spp)", target.start, target.end, s.spp);
    }
    let aovs = args.layers.iter().any(|l| matches!(l, Layer::Albedo | Layer::Normal | Layer::Depth));
    // What is left to render: all of `target`, or what follows the partial's samples.
    let mut todo = target.clone();
    if let Some((path, part)) = &partial {
        let held = part.film.samples();
        if part.fingerprint != scene.fingerprint {
            bail!(
                "--resume {}: a partial of another scene or settings (fingerprint {}, this render's {}): expected a partial of this render",
                path.display(),
                part.fingerprint,
                scene.fingerprint
            );
        }
        if (part.film.width, part.film.height) != (s.width, s.height) || part.film.has_aovs() != aovs {
            bail!("--resume {}: its size or AOV layers differ from this render's", path.display());
        }
        if held.start != target.start || held.end > target.end {
            bail!(
                "--resume {}: it holds samples {}..{}, this render takes {}..{}: expected a partial of it",
                path.display(),
                held.start,
                held.end,
                target.start,
                target.end
            );
        }
        todo.start = held.end;
    }
    let bar = indicatif::ProgressBar::new(s.width as u64 * s.height as u64 * (todo.end - todo.start) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent}% {elapsed_precise} eta {eta}")
            .expect("a valid template"),
    );
    let interrupt = watch_for_signals();
    let options = render::Options {
        threads: args.threads,
        time_limit,
        interrupt: Some(interrupt),
        isa,
        aovs,
        samples: Some(todo.clone()),
    };
    // This run's samples (their statistics) and, when resuming, the partial's film with them
    // appended.
    let (rendered, resumed) = match partial {
        // Nothing left: the partial is the whole render.
        Some((_, part)) if todo.is_empty() => (None, Some(part.film)),
        Some((_, mut part)) => {
            let rendered = render::render(&scene, options, &|n| bar.inc(n))?;
            part.film.append(&rendered.film);
            (Some(rendered), Some(part.film))
        }
        None => (Some(render::render(&scene, options, &|n| bar.inc(n))?), None),
    };
    // The film written: borrowed, not copied (its exact sums are 96 bytes a pixel).
    let film = match (&resumed, &rendered) {
        (Some(film), _) => film,
        (None, Some(rendered)) => &rendered.film,
        (None, None) => unreachable!("without a partial there is always a render"),
    };
    bar.finish_and_clear();
    let layers = output::Layers {
        variance: args.layers.iter().any(|l| matches!(l, Layer::Variance)),
        albedo: args.layers.iter().any(|l| matches!(l, Layer::Albedo)),
        normal: args.layers.iter().any(|l| matches!(l, Layer::Normal)),
        depth: args.layers.iter().any(|l| matches!(l, Layer::Depth)),
    };
    let stopped = rendered.as_ref().and_then(|r| r.stopped);
    let sums = args.sums || args.samples.is_some() || stopped.is_some();
    output::write_exr(&output, film, layers, sums.then_some(scene.fingerprint.as_str()))?;
    if let Some(png) = &args.png {
        output::write_png(png, &film.image(), args.exposure)?;
    }
    let Some(rendered) = &rendered else {
        eprintln!(
            "{} already holds samples {}..{}: nothing to render; wrote {}",
            args.resume.as_ref().expect("only a resumed render has nothing to do").display(),
            target.start,
            target.end,
            output.display()
        );
        return Ok(());
    };
    let stats = render::RenderStats::new(&scene, rendered);
    if let Some(path) = &args.stats {
        output::write_atomically(path, |tmp| {
            std::fs::write(tmp, serde_json::to_string_pretty(&stats)? + "\n")
                .with_context(|| format!("cannot write {}", path.display()))
        })?;
    }
    // The summary's figures are this run's; a part or a resumed render says which samples.
    let mut range = String::new();
    if rendered.film.samples() != (0..s.spp) {
        range = format!("samples {}..{} of {}: ", rendered.film.first, rendered.film.first + rendered.film.spp, s.spp);
    }
    if let Some(partial) = &args.resume {
        range = format!("{range}resumed from {} ({}..{}): ", partial.display(), film.first, rendered.film.first);
    }
    eprintln!("{range}{}; wrote {}", stats.summary(), output.display());
    let held = film.samples();
    let resume = format!("the image so far is in {0} (continue it with --resume {0})", output.display());
    match rendered.stopped {
        None => Ok(()),
        Some(render::Stop::TimeLimit) => {
            bail!(
                "the time limit stopped the render at samples {}..{} of {}..{}; {resume}",
                held.start,
                held.end,
                target.start,
                target.end
            )
        }
        Some(render::Stop::Interrupted) => {
            bail!("interrupted at samples {}..{} of {}..{}; {resume}", held.start, held.end, target.start, target.end)
        }
    }
}

/// The first Ctrl-C, SIGTERM or SIGHUP (ctrlc's `termination` feature: how Slurm and
/// Kubernetes end a job at its time limit) asks the render to stop at the next sample
/// boundary (the image so far is then written); another one exits at once, unless it came
/// within 50 ms of the first: a signal sent to a process and to its group (as `timeout`
/// does) arrives twice, microseconds apart, and is one request. No output is being written while
/// rendering, and outputs are written under temporary names, so neither leaves half a file.
fn watch_for_signals() -> &'static std::sync::atomic::AtomicBool {
    use std::sync::OnceLock;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::{Duration, Instant};
    static INTERRUPTED: AtomicBool = AtomicBool::new(false);
    static FIRST: OnceLock<Instant> = OnceLock::new();
    let installed = ctrlc::set_handler(|| {
        let first = *FIRST.get_or_init(Instant::now);
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            if first.elapsed() < Duration::from_millis(50) {
                return;
            }
            eprintln!("\nlobe: interrupted again; exiting now without writing");
            output::remove_partial();
            std::process::exit(130);
        }
        eprintln!(
            "\nlobe: interrupted (Ctrl-C or SIGTERM); finishing the current samples and writing the image (again to quit now)"
        );
    });
    if let Err(e) = installed {
        eprintln!("lobe: warning: Ctrl-C and SIGTERM will not save the image so far ({e})");
    }
    &INTERRUPTED
}
