//! Rendering a scene onto a film: rayon over 16×16 tiles, in passes of samples so that a
//! time limit or an interruption stops on a sample boundary with every pixel at the same
//! count.

#[cfg(target_arch = "x86_64")]
use crate::accel::Avx2;
use crate::accel::{Halves, NodeTest};
use crate::batch::Finish;
use crate::film::{Film, Tile};
use crate::integrator::Wide;
use crate::isa::Isa;
use crate::scene::Scene;
use crate::wave::Wave;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Tile side in pixels: small enough to balance 2 cores on a 64×64 image, large enough
/// that scheduling costs nothing.
pub const TILE: u32 = 16;
/// Samples per pixel in one pass at most; passes start at 1 and double up to this.
const MAX_PASS: u32 = 16;

#[derive(Clone, Debug, Default)]
pub struct Options<'a> {
    pub threads: Option<usize>,
    pub time_limit: Option<Duration>,
    /// Set from elsewhere (a Ctrl-C handler) to stop at the next sample boundary.
    pub interrupt: Option<&'a AtomicBool>,
    /// Keep the first hits' albedo, normal and depth (the EXR's AOV layers).
    pub aovs: bool,
    /// The sample indices to take of every pixel; all of them, `0..spp`, when none. They are
    /// the numbers a render of all would draw for those indices (`integrator::camera_path`), so that
    /// films of ranges add up to that render's (`Film::append`).
    pub samples: Option<std::ops::Range<u32>>,
    /// The instruction set to render with; none: `Isa::from_env` (`LOBE_ISA`, or the widest).
    pub isa: Option<Isa>,
}

/// Why a render stopped before taking all its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    TimeLimit,
    Interrupted,
}

pub struct Rendered {
    pub film: Film,
    pub seconds: f64,
    pub threads: usize,
    /// The share of the threads' time, while a pass's tiles were being rendered, that went
    /// into rendering them; the rest they idled for want of a tile. Thread scaling loses this
    /// on top of what the host's contention takes (`bench/scaling.sh` measures that apart).
    pub busy: f64,
    pub stopped: Option<Stop>,
    pub isa: Isa,
}

/// What `lobe render` reports of a render: the fields of `--stats`, and its summary line.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RenderStats {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub render_seconds: f64,
    pub build_seconds: f64,
    pub samples_per_second: f64,
    pub rays: u64,
    pub rays_per_second: f64,
    pub threads: usize,
    /// `Rendered::busy`.
    pub busy: f64,
    /// The instruction set the render loop ran with (`isa::Isa`).
    pub isa: &'static str,
    pub primitives: usize,
    pub triangles: usize,
    pub memory_bytes: usize,
    pub nonfinite_samples: u64,
}

impl RenderStats {
    pub fn new(scene: &Scene, rendered: &Rendered) -> Self {
        let film = &rendered.film;
        let samples = film.width as f64 * film.height as f64 * film.spp as f64;
        RenderStats {
            width: film.width,
            height: film.height,
            spp: film.spp,
            render_seconds: rendered.seconds,
            build_seconds: scene.accel.build_seconds,
            samples_per_second: samples / rendered.seconds,
            rays: film.rays,
            rays_per_second: film.rays as f64 / rendered.seconds,
            threads: rendered.threads,
            busy: rendered.busy,
            isa: rendered.isa.name(),
            primitives: scene.accel.primitive_count(),
            triangles: scene.triangles,
            memory_bytes: scene.memory_bytes(),
            nonfinite_samples: film.nonfinite,
        }
    }

    /// The one line `lobe render` ends with (before naming what it wrote).
    pub fn summary(&self) -> String {
        format!(
            "{}×{} at {} spp in {:.2} s: {:.2} M samples/s, {:.2} Mrays/s; {} threads {:.1} % busy, {}; BVH {:.3} s over {} primitives ({} triangles); {:.1} MiB; {} non-finite samples dropped",
            self.width,
            self.height,
            self.spp,
            self.render_seconds,
            self.samples_per_second / 1e6,
            self.rays_per_second / 1e6,
            self.threads,
            100.0 * self.busy,
            self.isa,
            self.build_seconds,
            self.primitives,
            self.triangles,
            self.memory_bytes as f64 / (1 << 20) as f64,
            self.nonfinite_samples
        )
    }
}

/// The 16×16 tiles of a film, row by row: (x, y, width, height).
pub(crate) fn tiles(width: u32, height: u32) -> Vec<(u32, u32, u32, u32)> {
    let mut out = Vec::new();
    for y in (0..height).step_by(TILE as usize) {
        for x in (0..width).step_by(TILE as usize) {
            out.push((x, y, TILE.min(width - x), TILE.min(height - y)));
        }
    }
    out
}

/// Renders `samples` of every pixel of `tile` into its sums, which it clears first, with the
/// render loop compiled for `isa` (which the CPU must have: `Isa::available`); `Isa::run`
/// says why its dispatch is written out here.
fn render_tile(isa: Isa, scene: &Scene, tile: &mut Tile, samples: std::ops::Range<u32>) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
        fn avx2(scene: &Scene, tile: &mut Tile, samples: std::ops::Range<u32>) {
            // SAFETY: this path runs only where the CPU has AVX2 (below).
            render_tile_for(scene, tile, samples, unsafe { Avx2::new_unchecked() })
        }
        #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,avx512f,avx512vl,avx512bw,avx512dq,avx512cd")]
        fn avx512(scene: &Scene, tile: &mut Tile, samples: std::ops::Range<u32>) {
            // SAFETY: as `avx2`'s; AVX-512 includes AVX2. (Its nodes are eight 32-bit boxes,
            // one 256-bit vector: no 512-bit test has more to do.)
            render_tile_for(scene, tile, samples, unsafe { Avx2::new_unchecked() })
        }
        debug_assert!(isa.available());
        // SAFETY: `render` only picks a path that `Isa::available` found on this CPU.
        match isa {
            Isa::Avx512 => return unsafe { avx512(scene, tile, samples) },
            Isa::Avx2 => return unsafe { avx2(scene, tile, samples) },
            Isa::Sse2 => {}
        }
    }
    let _ = isa;
    render_tile_for(scene, tile, samples, Halves)
}

/// `render_tile`'s body, inlined into each instruction set's copy (with the wave's stages and
/// the integrator's steps), so that all of it is compiled for that set.
#[inline(always)]
fn render_tile_for(scene: &Scene, tile: &mut Tile, samples: std::ops::Range<u32>, wide: impl NodeTest + Finish) {
    tile.clear();
    let mut wave = Wave::default();
    let tracer = Wide { accel: &scene.accel, wide };
    for k in samples {
        wave.render(scene, &tracer, wide, tile, k);
    }
}

/// Renders `scene`; `progress` is told each finished tile's pixel-samples.
pub fn render(scene: &Scene, options: Options, progress: &(dyn Fn(u64) + Sync)) -> anyhow::Result<Rendered> {
    let s = &scene.settings;
    let isa = match options.isa {
        Some(isa) => isa.on_this_cpu(&format!("the {} path", isa.name()))?,
        None => Isa::from_env()?,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads.unwrap_or(0)).build()?;
    let start = Instant::now();
    let deadline = options.time_limit.map(|t| start + t);
    // One buffer per tile for a pass, kept across passes: allocated anew each pass, they
    // were returned to the system and faulted back in (kernel time 2.5 % of a 4 s render).
    let mut pass_tiles: Vec<Tile> =
        tiles(s.width, s.height).into_iter().map(|(x, y, w, h)| Tile::new(x, y, w, h, options.aovs)).collect();
    let samples = options.samples.clone().unwrap_or(0..s.spp);
    anyhow::ensure!(
        samples.start < samples.end && samples.end <= s.spp,
        "samples {}..{}: expected a non-empty range within 0..{} (the scene's spp)",
        samples.start,
        samples.end,
        s.spp
    );
    let total = samples.end - samples.start;
    let mut film = Film::starting_at(s.width, s.height, samples.start, options.aovs);
    let stop = || {
        if options.interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
            Some(Stop::Interrupted)
        } else if deadline.is_some_and(|d| Instant::now() >= d) {
            Some(Stop::TimeLimit)
        } else {
            None
        }
    };
    let mut stopped = None;
    let mut pass = 1;
    let (tile_nanos, mut pass_seconds) = (AtomicU64::new(0), 0.0);
    while film.spp < total {
        let n = pass.min(total - film.spp);
        let range = samples.start + film.spp..samples.start + film.spp + n;
        let pass_start = Instant::now();
        let finished = pool.install(|| {
            // One tile a job: rayon's adaptive split stops at a few pieces per thread, and a
            // piece being rendered cannot be stolen from, so a thread that ended its share early
            // idled while the other rendered the rest of its (3–9 % of a 2-thread Cornell box
            // render's CPU time, against 0.7 % one tile a job).
            pass_tiles.par_iter_mut().with_max_len(1).all(|tile| {
                if stop().is_some() {
                    return false;
                }
                let tile_start = Instant::now();
                render_tile(isa, scene, tile, range.clone());
                tile_nanos.fetch_add(tile_start.elapsed().as_nanos() as u64, Ordering::Relaxed);
                progress((tile.width * tile.height * n) as u64);
                true
            })
        });
        pass_seconds += pass_start.elapsed().as_secs_f64();
        // A pass cut short is dropped whole: every pixel keeps the same sample count.
        if !finished {
            stopped = stop();
            break;
        }
        pool.install(|| film.add_pass(&pass_tiles, n));
        pass = (2 * pass).min(MAX_PASS);
        if film.spp < total
            && let Some(reason) = stop()
        {
            stopped = Some(reason);
            break;
        }
    }
    let threads = pool.current_num_threads();
    let busy =
        if pass_seconds > 0.0 { tile_nanos.into_inner() as f64 * 1e-9 / (threads as f64 * pass_seconds) } else { 1.0 };
    Ok(Rendered { film, seconds: start.elapsed().as_secs_f64(), threads, busy, stopped, isa })
}
