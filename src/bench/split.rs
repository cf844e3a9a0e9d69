//! A render's time split into its tracing and the rest, behind `cargo bench --bench split`.

use crate::accel::{Accel, Halves, NodeTest};
use crate::batch::Finish;
use crate::film::Tile;
use crate::geometry::Ray;
use crate::integrator::{Tracer, Wide};
use crate::isa::{Isa, Kernel};
use crate::render;
use crate::scene::Scene;
use crate::wave::Wave;
use anyhow::Result;
use glam::Vec3;
use std::time::Instant;

/// A 1-thread render's time split into its tracing and the rest (hit points, shading, light
/// and BRDF samples, the sampler), behind `cargo bench --bench split`.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct TracingSplit {
    /// Closest-hit and shadow rays of the render.
    pub rays: usize,
    pub shadow_rays: usize,
    /// Every pixel's samples, in the renderer's tile order, without the film: the best of
    /// `repeats`.
    pub render_seconds: f64,
    /// The same rays traced again alone, in the order the render traced them: the best of
    /// `repeats`. Alone they keep the caches and the branch history to themselves, so this
    /// is at most what tracing takes of the render, and `render_seconds` less it at least
    /// what the rest does.
    pub tracing_seconds: f64,
}

/// What a render asked of a ray: its closest hit, or whether it is shadowed on its way to
/// the area light `light` (`Tracer::occluded`).
#[derive(Clone, Copy)]
enum Asked {
    Closest,
    Shadow { light: Option<u32> },
}

/// The scene's BVH, keeping every ray it is asked to trace.
struct RayLog<'a> {
    accel: &'a Accel,
    rays: std::cell::RefCell<Vec<(Ray, Asked)>>,
}

impl Tracer for RayLog<'_> {
    fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<crate::accel::Intersection> {
        self.rays.borrow_mut().push((Ray { o, d, tmax }, Asked::Closest));
        self.accel.intersect(o, d, tmax)
    }

    fn occluded(&self, o: Vec3, d: Vec3, tmax: f32, light: Option<u32>) -> bool {
        self.rays.borrow_mut().push((Ray { o, d, tmax }, Asked::Shadow { light }));
        self.accel.occluded_with(Halves, o, d, tmax, light)
    }
}

/// Every sample of every pixel of `scene`, tile by tile and wave by wave as `render` takes
/// them (without the film), its rays answered by `tracer`.
fn render_samples(scene: &Scene, tracer: &impl Tracer, isa: impl Finish) {
    let s = &scene.settings;
    let mut wave = Wave::default();
    for (x0, y0, w, h) in render::tiles(s.width, s.height) {
        let mut tile = Tile::new(x0, y0, w, h, false);
        for k in 0..s.spp {
            wave.render(scene, tracer, isa, &mut tile, k);
        }
        std::hint::black_box(&tile);
    }
}

/// `render_samples` as a render takes them: compiled for its instruction set, with its node
/// test (`Isa::run`).
struct Render<'a> {
    scene: &'a Scene,
}

impl Kernel for Render<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self, wide: impl NodeTest + Finish) {
        render_samples(self.scene, &Wide { accel: &self.scene.accel, wide }, wide);
    }
}

/// A render's rays traced again, in its order, as it traced them.
struct Replay<'a> {
    accel: &'a Accel,
    rays: &'a [(Ray, Asked)],
}

impl Kernel for Replay<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self, wide: impl NodeTest + Finish) {
        for &(r, asked) in self.rays {
            match asked {
                Asked::Shadow { light } => {
                    std::hint::black_box(self.accel.occluded_with(wide, r.o, r.d, r.tmax, light));
                }
                Asked::Closest => {
                    std::hint::black_box(self.accel.intersect_with(wide, r.o, r.d, r.tmax));
                }
            }
        }
    }
}

/// Splits a 1-thread render of `scene` into tracing and the rest (`TracingSplit`). The
/// render and the replay alternate, so that the machine's drift falls on both alike.
pub fn tracing_split(scene: &Scene, repeats: u32) -> Result<TracingSplit> {
    // Both halves compiled for the instruction set a render takes, as a render's are.
    let isa = Isa::from_env()?;
    let log = RayLog { accel: &scene.accel, rays: Default::default() };
    render_samples(scene, &log, Halves);
    let rays = log.rays.into_inner();
    let seconds = |f: &dyn Fn()| {
        let start = Instant::now();
        f();
        start.elapsed().as_secs_f64()
    };
    let (mut render_seconds, mut tracing_seconds) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats.max(1) {
        render_seconds = render_seconds.min(seconds(&|| isa.run(Render { scene })));
        tracing_seconds = tracing_seconds.min(seconds(&|| isa.run(Replay { accel: &scene.accel, rays: &rays })));
    }
    Ok(TracingSplit {
        rays: rays.len(),
        shadow_rays: rays.iter().filter(|r| matches!(r.1, Asked::Shadow { .. })).count(),
        render_seconds,
        tracing_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::render::{self, Options};
    use crate::scene::Overrides;
    use std::path::Path;

    /// The split's log holds every ray a render traces: as many as the render counts, shadow
    /// rays among them.
    #[test]
    fn the_split_replays_every_ray_the_render_traces() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench/cornell.toml");
        let scene =
            Scene::load(&path, &Overrides { width: Some(16), height: Some(16), spp: Some(2), ..Overrides::default() })
                .unwrap();
        let split = tracing_split(&scene, 1).unwrap();
        let rendered = render::render(&scene, Options { threads: Some(1), ..Options::default() }, &|_| {}).unwrap();
        assert_eq!(split.rays as u64, rendered.film.rays);
        // A shadow ray for a little over half the hits (36 % of the rays at 512², 4 spp): the
        // light hangs just below the ceiling and faces down, so the ceiling never sees it.
        assert!(split.shadow_rays > split.rays / 5 && split.shadow_rays < split.rays / 2, "{split:?}");
    }
}
