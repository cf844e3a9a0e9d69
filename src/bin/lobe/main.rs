//! The `lobe` command line: a thin layer over the library. `lobe --help` is the manual.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use lobe::brdf::Sampling;
use lobe::output;
use lobe::sampler::SamplerKind;
use lobe::scene;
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

// After `out!`, so that every command's module can use it.
mod bench;
mod brdf;
mod compare;
mod merge;
mod render;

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
    Render(render::RenderArgs),
    /// Merge parts rendered by sample range (`lobe render --samples A..B`) into the EXR that
    /// one render of all their samples writes, bit for bit.
    Merge(merge::MergeArgs),
    /// Compare a render A with a reference B: means, RMSE, relative MSE, max error, NaN/Inf
    /// counts and, with a variance image, the per-pixel z-test of Mitsuba 3's render tests.
    /// Exit code 0 when it passes, 1 when not; the last line is the verdict.
    Compare(compare::CompareArgs),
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
    Bench(bench::BenchArgs),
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
    Brdf(brdf::BrdfCommand),
}

/// A seed as the scene file can hold it: TOML integers stop at 2⁶³ − 1, and a larger one
/// passed on as an override wrapped to a negative number and a confusing error.
pub(crate) fn seed_parser() -> impl clap::builder::TypedValueParser<Value = u64> {
    clap::value_parser!(u64).range(0..=i64::MAX as u64)
}

pub(crate) fn check_names<'a>(asked: &[String], known: impl Iterator<Item = &'a str> + Clone) -> Result<()> {
    for name in asked {
        if !known.clone().any(|k| k == name) {
            bail!("--only {name}: no such name (known: {})", known.clone().collect::<Vec<_>>().join(", "));
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(args) => render::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Bench(args) => bench::run(args),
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
            if compare::run(args)? {
                Ok(())
            } else {
                std::process::exit(1)
            }
        }
        Command::Brdf(command) => brdf::run(command),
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
