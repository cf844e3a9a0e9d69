//! The `lobe` command line: a thin layer over the library. `lobe --help` is the manual.

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use lobe::albedo::{direction_from_degrees, directional_albedo};
use lobe::brdf::{AshikhminShirley, Material, Sampling};
use lobe::plot::{LobePlot, plot_lobe};
use lobe::sampler::SamplerKind;
use lobe::scene::{self, Scene};
use lobe::{output, render};
use std::path::PathBuf;
use std::process::ExitCode;

/// Writes a line to stdout. When the reader has gone (a closed pipe, as with `| head`), exits
/// quietly as Unix tools do, rather than panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("lobe: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

/// A Monte Carlo path tracer built around the Ashikhmin–Shirley anisotropic Phong BRDF.
///
/// `lobe render` turns a scene file (TOML) or an OBJ into an EXR; `figures`, `reference`,
/// `compare` and `converge` regenerate the paper's figures and check renders by statistics;
/// `lobe brdf` measures and draws the BRDF; `lobe bench` measures speed. README.md has the
/// scene format.
#[derive(Parser)]
#[command(name = "lobe", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (.toml) or a mesh (.obj, with a default camera and light) to EXR.
    Render(RenderArgs),
    /// Compare a render A with a reference B: means, RMSE, relative MSE, max error, NaN/Inf
    /// counts and, with a variance image, the per-pixel z-test of Mitsuba 3's render tests.
    /// Exit code 0 when it passes, 1 when not; the last line is the verdict.
    Compare(CompareArgs),
    /// Render the paper's figures: EXR and PNG per view, a composed PNG per figure, index.md.
    Figures {
        /// Where to write them.
        #[arg(long, default_value = "figures")]
        out: PathBuf,
        /// A quarter of the resolution and at most 16 spp: all figures in seconds.
        #[arg(long)]
        quick: bool,
        /// Only these figures, comma-separated (fig1, fig2, fig3, fig4, fig6).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
    /// Measure speed on the benchmark scenes (scenes/bench/): BVH build time, closest-hit and
    /// shadow rays per second, path-tracing samples per second (Lambert and glossy variants),
    /// bytes per triangle, 1-thread against all-threads scaling. docs/performance.md has the
    /// figures and the peers' beside them.
    Bench(BenchArgs),
    /// Regenerate the stored references (reference/*.exr with variance, references.toml).
    Reference {
        /// Required: references change only when asked.
        #[arg(long, required = true)]
        update: bool,
        /// Samples per pixel of the references.
        #[arg(long, default_value_t = 4096)]
        spp: u32,
        /// Only these references, comma-separated (see `lobe::figures::REFERENCES`).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// The directory holding them.
        #[arg(long, default_value = "reference")]
        dir: PathBuf,
    },
    /// Chart speed against accuracy: render a scene with each strategy at each spp (same
    /// seed), measure wall time and error against a reference (relMSE, RMSE, 99.9th-percentile
    /// pixel error), write converge.csv and a log–log chart (PNG, SVG).
    Converge {
        /// The scene file; it is rendered at the reference's resolution.
        scene: PathBuf,
        /// The reference EXR (e.g. reference/fig1.exr).
        #[arg(long)]
        reference: PathBuf,
        /// Strategies, comma-separated: mis, mis-half, mis-fresnel, mis-albedo, lobe, cosine.
        #[arg(long, value_delimiter = ',', default_value = "cosine,lobe,mis")]
        strategies: Vec<String>,
        /// Samplers to compare, comma-separated: multijitter, sobol, independent (default: the scene's).
        #[arg(long, value_delimiter = ',')]
        samplers: Vec<String>,
        /// Sample counts, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,2,4,8,16,32,64,128,256,512,1024")]
        spp: Vec<u32>,
        /// Where to write converge.csv, converge.png and converge.svg.
        #[arg(short, long, default_value = "converge")]
        out: PathBuf,
        /// Scene overrides, as for `render` (e.g. the view of a figure).
        #[arg(short = 'D', value_name = "KEY=VALUE")]
        define: Vec<String>,
        /// Seed of every render.
        #[arg(long, default_value_t = 1, value_parser = seed_parser())]
        seed: u64,
    },
    /// Measure or draw an Ashikhmin–Shirley BRDF.
    #[command(subcommand)]
    Brdf(BrdfCommand),
}

#[derive(Args)]
struct CompareArgs {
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

#[derive(Args)]
struct RenderArgs {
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
enum Layer {
    Variance,
    Albedo,
    Normal,
    Depth,
}

#[derive(Subcommand)]
enum BrdfCommand {
    /// Print the directional albedo ∫ f cos θi dωi as CSV (theta_deg,phi_deg,r,g,b), by
    /// deterministic quadrature (see `lobe::albedo`), for each view direction (θ, φ).
    Albedo {
        #[command(flatten)]
        material: MaterialArgs,
        /// Polar angles of the view direction from the normal, degrees in [0, 90).
        #[arg(long, value_delimiter = ',', default_values_t = [0.0, 30.0, 60.0, 80.0, 89.0], allow_negative_numbers = true)]
        theta: Vec<f64>,
        /// Azimuths of the view direction measured from the tangent u, degrees.
        #[arg(long, value_delimiter = ',', default_values_t = [0.0, 90.0], allow_negative_numbers = true)]
        phi: Vec<f64>,
    },
    /// Draw the lobe (f·cos θi in and across the plane of incidence) into a PNG.
    Plot {
        #[command(flatten)]
        material: MaterialArgs,
        /// Polar angle of the view direction, degrees in [0, 90).
        #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
        theta: f64,
        /// Azimuth of the view direction from u, degrees.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        phi: f64,
        /// The PNG to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

/// The four parameters of the paper. Reflectances take one number or `r,g,b`.
#[derive(Args)]
struct MaterialArgs {
    /// Specular reflectance at normal incidence, in [0, 1].
    #[arg(long, value_parser = parse_rgb, allow_negative_numbers = true)]
    rs: Vec3,
    /// Diffuse reflectance of the substrate, in [0, 1]; 0 for a metal.
    #[arg(long, value_parser = parse_rgb, default_value = "0", allow_negative_numbers = true)]
    rd: Vec3,
    /// Exponent along the tangent u, >= 0.
    #[arg(long, allow_negative_numbers = true)]
    nu: f32,
    /// Exponent along v, >= 0.
    #[arg(long, allow_negative_numbers = true)]
    nv: f32,
}

impl MaterialArgs {
    fn material(&self) -> Result<Material> {
        let m = AshikhminShirley::new(self.rs, self.rd, self.nu, self.nv).context("invalid material")?;
        Ok(Material::AshikhminShirley(m))
    }

    fn describe(&self) -> String {
        let rgb =
            |v: Vec3| if v.x == v.y && v.y == v.z { format!("{}", v.x) } else { format!("{},{},{}", v.x, v.y, v.z) };
        format!("rs={} rd={} nu={} nv={}", rgb(self.rs), rgb(self.rd), self.nu, self.nv)
    }
}

fn parse_rgb(s: &str) -> Result<Vec3, String> {
    let parts: Result<Vec<f32>, _> = s.split(',').map(|p| p.trim().parse::<f32>()).collect();
    match parts.as_deref() {
        Ok([v]) => Ok(Vec3::splat(*v)),
        Ok([r, g, b]) => Ok(Vec3::new(*r, *g, *b)),
        _ => Err(format!("'{s}': expected one number or three separated by commas (r,g,b)")),
    }
}

fn view_direction(theta: f64, phi: f64) -> Result<Vec3> {
    if !(0.0..90.0).contains(&theta) {
        bail!("--theta {theta}: expected an angle in [0, 90) degrees");
    }
    if !phi.is_finite() {
        bail!("--phi {phi}: expected a finite angle in degrees");
    }
    Ok(direction_from_degrees(theta, phi))
}

/// A seed as the scene file can hold it: TOML integers stop at 2⁶³ − 1, and a larger one
/// passed on as an override wrapped to a negative number and a confusing error.
fn seed_parser() -> impl clap::builder::TypedValueParser<Value = u64> {
    clap::value_parser!(u64).range(0..=i64::MAX as u64)
}

fn render(args: RenderArgs) -> Result<()> {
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

/// Returns whether the comparison passed.
fn compare(args: CompareArgs) -> Result<bool> {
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
            "z-test      {} of {} pixels within |z| <= {:.2} ({:.2} %, need {:.2} %) at {} spp",
            z.pixels_passed,
            z.pixels,
            z.threshold,
            100.0 * z.fraction_passed(),
            100.0 * lobe::compare::PIXEL_PASS_FRACTION,
            z.spp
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

#[derive(Args)]
struct BenchArgs {
    /// Only these scenes, comma-separated (cornell, spheres, bunny, big).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Samples per pixel of the path-tracing runs, instead of the scenes' own (64).
    #[arg(long)]
    spp: Option<u32>,
    /// Samples per pixel of the thread-scaling runs (best of 3 each, 1 thread and all
    /// interleaved).
    #[arg(long, default_value_t = 8)]
    scaling_spp: u32,
    /// Camera rays per pixel in the closest-hit and shadow ray batches.
    #[arg(long, default_value_t = 4)]
    rays_spp: u32,
    /// Threads for the all-threads figures (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// The bench scenes' directory.
    #[arg(long, default_value = "scenes/bench")]
    dir: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write each scene's triangles and incoherent rays here, as f32 (for bench/peers/).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Only write the generated meshes (scenes/bench/generated/) of the --only scenes, or
    /// of all, and stop.
    #[arg(long)]
    generate: bool,
    /// Instead: how the work grows with triangles (the big scene's mesh at 1k to 2M) and
    /// with pixels (the bunny at 128² to 1024²), at 16 spp unless --spp says otherwise.
    #[arg(long)]
    growth: bool,
}

fn bench(args: BenchArgs) -> Result<()> {
    use lobe::bench;
    if args.generate {
        for path in bench::generate_meshes(&args.dir.join("generated"), &args.only)? {
            eprintln!("wrote {}", path.display());
        }
        return Ok(());
    }
    check_names(&args.only, bench::SCENES.iter().map(|s| s.0))?;
    if args.spp == Some(0) || args.scaling_spp == 0 || args.rays_spp == 0 || args.threads == Some(0) {
        bail!("--spp, --scaling-spp, --rays-spp and --threads must be at least 1");
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let plan = bench::Plan {
        dir: args.dir,
        only: args.only,
        spp: args.spp,
        scaling_spp: args.scaling_spp,
        threads,
        rays_spp: args.rays_spp,
        dump: args.dump,
    };
    if args.growth {
        let points = bench::growth(&plan, &|what| eprintln!("bench: {what}"))?;
        if args.json {
            out!("{}", serde_json::to_string_pretty(&serde_json::json!({ "threads": threads, "growth": points }))?);
            return Ok(());
        }
        out!("{threads} threads; incoherent closest-hit rays in Mrays/s; path tracing in M samples/s");
        out!(
            "{:<22} {:>9} {:>9} {:>4} {:>8} {:>8} {:>10} {:>9} {:>9}",
            "scene",
            "triangles",
            "pixels",
            "spp",
            "build s",
            "B/tri",
            "incoherent",
            "M smp/s",
            "render s"
        );
        for p in &points {
            out!(
                "{:<22} {:>9} {:>9} {:>4} {:>8.3} {:>8.1} {:>10.2} {:>9.2} {:>9.2}",
                p.scene,
                p.triangles,
                format!("{}²", p.width),
                p.spp,
                p.build_seconds,
                p.memory_bytes as f64 / p.triangles.max(1) as f64,
                p.incoherent.mrays_per_second,
                p.path.samples_per_second / 1e6,
                p.path.seconds
            );
        }
        return Ok(());
    }
    let reports = bench::run(&plan, &|what| eprintln!("bench: {what}"))?;
    if args.json {
        out!("{}", serde_json::to_string_pretty(&serde_json::json!({ "threads": threads, "scenes": reports }))?);
        return Ok(());
    }
    out!(
        "{threads} threads; rays in Mrays/s (\"1 thread\": the incoherent ones; \"floor\": ns a ray costs before traversal, 1 thread); path tracing in M samples/s at each scene's own size and spp; \"busy\": the share of the all-threads scaling run's thread time spent rendering tiles"
    );
    out!(
        "{:<8} {:>9} {:>8} {:>8} {:>8} {:>9} {:>10} {:>8} {:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>7}",
        "scene",
        "triangles",
        "B/tri",
        "build1 s",
        "buildN s",
        "coherent",
        "incoherent",
        "1 thread",
        "floor ns",
        "shadow",
        "lambert",
        "glossy",
        "lambert s",
        "scaling",
        "busy"
    );
    for r in &reports {
        let path = |v: usize| r.variants.get(v).map_or(0.0, |v| v.path.samples_per_second / 1e6);
        out!(
            "{:<8} {:>9} {:>8} {:>8.3} {:>8.3} {:>9.1} {:>10.1} {:>8.1} {:>8.1} {:>7.1} {:>8.2} {:>8.2} {:>8.2} {:>7.1}% {:>6.1}%",
            r.scene,
            r.triangles,
            r.bytes_per_triangle.map_or("-".into(), |b| format!("{b:.1}")),
            r.build_seconds_1_thread,
            r.build_seconds_all_threads,
            r.coherent.mrays_per_second,
            r.incoherent.mrays_per_second,
            r.incoherent_1_thread.mrays_per_second,
            1e3 / r.floor_1_thread.mrays_per_second,
            r.shadow.mrays_per_second,
            path(0),
            path(1),
            r.variants.first().map_or(0.0, |v| v.path.seconds),
            100.0 * r.scaling_efficiency,
            100.0 * r.scaling_busy_all_threads
        );
    }
    Ok(())
}

fn check_names<'a>(asked: &[String], known: impl Iterator<Item = &'a str> + Clone) -> Result<()> {
    for name in asked {
        if !known.clone().any(|k| k == name) {
            bail!("--only {name}: no such name (known: {})", known.clone().collect::<Vec<_>>().join(", "));
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(args) => render(args),
        Command::Bench(args) => bench(args),
        Command::Figures { out, quick, only } => {
            check_names(&only, lobe::figures::FIGURES.iter().map(|f| f.name))?;
            for m in lobe::figures::render_figures(&out, quick, &only)? {
                let seconds: f64 = m.views.iter().map(|v| v.seconds).sum();
                eprintln!(
                    "{}: {} view(s) in {seconds:.1} s -> {}",
                    m.figure.name,
                    m.views.len(),
                    out.join(&m.composed).display()
                );
            }
            eprintln!("wrote {}", out.join("index.md").display());
            Ok(())
        }
        Command::Reference { update: _, spp, only, dir } => {
            check_names(&only, lobe::figures::REFERENCES.iter().map(|r| r.name))?;
            lobe::figures::update_references(&dir, spp, &only)
        }
        Command::Converge { scene, reference, strategies, samplers, spp, out, define, seed } => {
            check_names(&strategies, Sampling::names())?;
            check_names(&samplers, lobe::sampler::SamplerKind::names())?;
            if spp.contains(&0) {
                bail!("--spp 0: expected sample counts of at least 1");
            }
            std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
            output::check_writable(&out.join("converge.csv"))?;
            let reference_image = output::read_image(&reference)?;
            let strategies: Vec<Sampling> = strategies.iter().filter_map(|s| Sampling::from_name(s)).collect();
            let samplers: Vec<SamplerKind> = samplers.iter().filter_map(|s| SamplerKind::from_name(s)).collect();
            let defines = scene::parse_defines(&define)?;
            let points =
                lobe::converge::converge(&scene, &defines, &reference_image, &strategies, &samplers, &spp, seed)?;
            lobe::converge::write_csv(&out.join("converge.csv"), &points)?;
            let title = format!("{} against {}", scene.display(), reference.display());
            lobe::converge::write_chart(&out.join("converge.png"), &out.join("converge.svg"), &title, &points)?;
            out!("strategy,efficiency_at_{}_spp", spp.last().copied().unwrap_or(0));
            for (name, eff) in lobe::converge::final_efficiency(&points) {
                out!("{name},{eff:.4e}");
            }
            eprintln!("wrote {}", out.join("converge.csv").display());
            Ok(())
        }
        Command::Compare(args) => {
            if compare(args)? {
                Ok(())
            } else {
                std::process::exit(1)
            }
        }
        Command::Brdf(BrdfCommand::Albedo { material, theta, phi }) => {
            let m = material.material()?;
            let views: Vec<(f64, f64, Vec3)> = theta
                .iter()
                .flat_map(|&t| phi.iter().map(move |&p| (t, p)))
                .map(|(t, p)| Ok((t, p, view_direction(t, p)?)))
                .collect::<Result<_>>()?;
            out!("theta_deg,phi_deg,r,g,b");
            for (t, p, wo) in views {
                let a = directional_albedo(&m, wo).value;
                out!("{t},{p},{:.6},{:.6},{:.6}", a.x, a.y, a.z);
            }
            Ok(())
        }
        Command::Brdf(BrdfCommand::Plot { material, theta, phi, output }) => {
            output::check_extension("-o", &output, "png")?;
            let m = material.material()?;
            let wo = view_direction(theta, phi)?;
            let caption = format!("Ashikhmin–Shirley {}, view θ={theta}° φ={phi}°", material.describe());
            plot_lobe(&LobePlot { material: &m, wo, caption }, &output)?;
            eprintln!("wrote {}", output.display());
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lobe: {e:#}");
            ExitCode::FAILURE
        }
    }
}
