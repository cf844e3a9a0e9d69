//! Rendering a scene onto a film: rayon over 16×16 tiles, in passes of samples so that a
//! time limit or an interruption stops on a sample boundary with every pixel at the same
//! count.

use crate::film::{Film, Tile};
use crate::integrator::trace;
use crate::sampler::Sampler;
use crate::scene::Scene;
use glam::Vec2;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Tile side in pixels: small enough to balance 2 cores on a 64×64 image, large enough
/// that scheduling costs nothing.
pub const TILE: u32 = 16;
/// Samples per pixel in one pass at most; passes start at 1 and double up to this.
const MAX_PASS: u32 = 16;

#[derive(Clone, Copy, Debug, Default)]
pub struct Options<'a> {
    pub threads: Option<usize>,
    pub time_limit: Option<Duration>,
    /// Set from elsewhere (a Ctrl-C handler) to stop at the next sample boundary.
    pub interrupt: Option<&'a AtomicBool>,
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
    pub stopped: Option<Stop>,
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

fn render_tile(scene: &Scene, (x0, y0, w, h): (u32, u32, u32, u32), samples: std::ops::Range<u32>) -> Tile {
    let s = &scene.settings;
    let mut tile = Tile::new(x0, y0, w, h);
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (x0 + x, y0 + y);
            let j = (y * w + x) as usize;
            let pixel = py as u64 * s.width as u64 + px as u64;
            for k in samples.clone() {
                let mut sampler = Sampler::new(s.sampler, s.seed, pixel, k as u64);
                let film = Vec2::new(px as f32, py as f32) + sampler.get2();
                let d = scene.camera.direction(film, s.width, s.height);
                let p = trace(scene, scene.camera.position, d, &mut sampler);
                tile.rays += p.rays as u64;
                if !p.radiance.is_finite() {
                    tile.nonfinite += 1;
                    continue;
                }
                let (r, sums) = (p.radiance.as_dvec3(), &mut tile.sums);
                sums.sum[j] += r;
                sums.sum2[j] += r * r;
                sums.albedo[j] += p.albedo.as_dvec3();
                sums.normal[j] += p.normal.as_dvec3();
                sums.depth[j] += p.depth as f64;
            }
        }
    }
    tile
}

/// Renders `scene`; `progress` is told each finished tile's pixel-samples.
pub fn render(scene: &Scene, options: Options, progress: &(dyn Fn(u64) + Sync)) -> anyhow::Result<Rendered> {
    let s = &scene.settings;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads.unwrap_or(0)).build()?;
    let start = Instant::now();
    let deadline = options.time_limit.map(|t| start + t);
    let layout = tiles(s.width, s.height);
    let mut film = Film::new(s.width, s.height);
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
    while film.spp < s.spp {
        let n = pass.min(s.spp - film.spp);
        let range = film.spp..film.spp + n;
        let results: Vec<Option<Tile>> = pool.install(|| {
            layout
                .par_iter()
                .map(|&t| {
                    if stop().is_some() {
                        return None;
                    }
                    let tile = render_tile(scene, t, range.clone());
                    progress((t.2 * t.3 * n) as u64);
                    Some(tile)
                })
                .collect()
        });
        // A pass cut short is dropped whole: every pixel keeps the same sample count.
        let Some(tiles) = results.into_iter().collect::<Option<Vec<Tile>>>() else {
            stopped = stop();
            break;
        };
        film.add_pass(&tiles, n);
        pass = (2 * pass).min(MAX_PASS);
        if film.spp < s.spp {
            if let Some(reason) = stop() {
                stopped = Some(reason);
                break;
            }
        }
    }
    Ok(Rendered { film, seconds: start.elapsed().as_secs_f64(), stopped })
}
