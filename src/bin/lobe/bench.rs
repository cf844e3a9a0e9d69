//! `lobe bench`: the library's measurements, as a table or JSON.

use super::check_names;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct BenchArgs {
    /// Only these scenes, comma-separated (cornell, cornell-closed, spheres, bunny, bunny-ground, big).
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

pub fn run(args: BenchArgs) -> Result<()> {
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
