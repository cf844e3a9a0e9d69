//! Ray batches and their rates: camera, incoherent, shadow and floor rays, made once before
//! any clock starts and traced in parallel chunks, so a figure counts traversal and
//! intersection only; BVH build times; and the batches written out for another ray tracer.

use crate::accel::{Accel, NodeTest, Vertices};
use crate::batch::Finish;
use crate::geometry::{Primitive, Ray, bounds_of};
use crate::isa::{Isa, Kernel};
use crate::render::{self, Options};
use crate::sampler::{Sampler, SamplerKind};
use crate::sampling::sample_cosine_hemisphere;
use crate::scene::Scene;
use crate::shading::Frame;
use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// Camera rays, one per pixel and sample, in the renderer's 16×16-tile order.
pub fn primary_rays(scene: &Scene, spp: u32) -> Vec<Ray> {
    let s = &scene.settings;
    let mut rays = Vec::with_capacity((s.width * s.height * spp) as usize);
    for (x0, y0, w, h) in render::tiles(s.width, s.height) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                for k in 0..spp {
                    let mut sampler =
                        Sampler::new(SamplerKind::Independent, 1, (y * s.width + x) as u64, k as u64, spp);
                    let d = scene.camera.direction(Vec2::new(x as f32, y as f32) + sampler.get2(), s.width, s.height);
                    rays.push(Ray { o: scene.camera.position, d, tmax: f32::INFINITY });
                }
            }
        }
    }
    rays
}

/// From where each primary ray hit: a cosine-distributed direction about the side of the
/// surface it was seen from (incoherent, as bounces are), and a shadow ray to a point on a
/// light picked by power. Rays that missed make neither.
pub fn secondary_rays(scene: &Scene, primary: &[Ray]) -> SecondaryRays {
    let hits: Vec<(usize, crate::geometry::Hit, Vec3)> = primary
        .par_iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let isect = scene.accel.intersect(r.o, r.d, r.tmax)?;
            Some((i, scene.accel.hit(&isect, r.o, r.d), r.d))
        })
        .collect();
    let mut bounce = Vec::with_capacity(hits.len());
    let mut shadow = Vec::with_capacity(hits.len());
    for (i, hit, d) in hits {
        let mut sampler = Sampler::new(SamplerKind::Independent, 2, i as u64, 0, 1);
        let n = if hit.ng.dot(d) < 0.0 { hit.ng } else { -hit.ng };
        let wi = Frame::from_normal(n).to_world(sample_cosine_hemisphere(sampler.get2()));
        bounce.push(Ray { o: hit.spawn_origin(wi), d: wi, tmax: f32::INFINITY });
        if let Some(ls) = scene.lights.sample(hit.p, sampler.get2()) {
            shadow.push(ls.shadow_ray(&hit));
        }
    }
    SecondaryRays { bounce, shadow }
}

/// What `secondary_rays` makes of a batch of camera rays.
pub struct SecondaryRays {
    /// Incoherent rays, as a path's bounces are.
    pub bounce: Vec<Ray>,
    pub shadow: Vec<Ray>,
}

/// As many rays as `like`, from outside the scene's bounds and pointing away from them: every
/// BVH rejects them at its root, so tracing them costs what any ray costs before traversal
/// (its set-up and the root tests), the floor under `incoherent_1_thread`. bench/peers/ times
/// Embree on the same kind of batch.
pub fn floor_rays(accel: &Accel, like: &[Ray]) -> Vec<Ray> {
    let (lo, hi) = bounds_of(accel.primitives());
    let (o, d) = (hi + (hi - lo) + Vec3::ONE, Vec3::ONE.normalize());
    like.iter().map(|r| Ray { o, d, tmax: r.tmax }).collect()
}

/// Rays per second and how many rays hit something.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct RayRate {
    pub rays: usize,
    pub hits: usize,
    pub mrays_per_second: f64,
}

/// Traces `rays` for the closest hit (or, with `shadow`, any hit) on `threads` threads, with
/// the instruction set a render would take (`Isa::from_env`); the best of `repeats` runs.
pub fn trace_rays(accel: &Accel, rays: &[Ray], shadow: bool, threads: usize, repeats: u32) -> Result<RayRate> {
    let isa = Isa::from_env()?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut best = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..repeats {
        let start = Instant::now();
        hits = pool.install(|| {
            // One chunk a job, as render.rs splits its tiles and for its reason: in bigger pieces,
            // a thread that ended its own waited on the other's.
            rays.par_chunks(4096).with_max_len(1).map(|chunk| isa.run(CountHits { accel, rays: chunk, shadow })).sum()
        });
        best = best.min(start.elapsed().as_secs_f64());
    }
    Ok(RayRate { rays: rays.len(), hits, mrays_per_second: rays.len() as f64 / best / 1e6 })
}

/// How many of `rays` hit something, traced as a render traces them: compiled for its
/// instruction set, with its node test (`Isa::run`). A loop, not an iterator's filter and
/// count, which LLVM may leave out of line, and so compiled for the baseline.
struct CountHits<'a> {
    accel: &'a Accel,
    rays: &'a [Ray],
    shadow: bool,
}

impl Kernel for CountHits<'_> {
    type Output = usize;
    #[inline(always)]
    fn run(self, wide: impl NodeTest + Finish) -> usize {
        let mut hits = 0;
        for r in self.rays {
            hits += if self.shadow {
                self.accel.occluded_with(wide, r.o, r.d, r.tmax, None)
            } else {
                self.accel.intersect_with(wide, r.o, r.d, r.tmax).is_some()
            } as usize;
        }
        hits
    }
}

/// Seconds to build the BVH over `primitives` (the triangles among them with `vertices`) on
/// `threads` threads; the best of `repeats`.
pub fn build_seconds(primitives: &[Primitive], vertices: &Vertices, threads: usize, repeats: u32) -> Result<f64> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let accel = pool.install(|| Accel::build(primitives, &vec![0; primitives.len()], vertices.clone()).accel);
        best = best.min(accel.build_seconds);
    }
    Ok(best)
}

/// A path-tracing run: samples per second at the scene's own settings.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PathRate {
    pub seconds: f64,
    pub samples_per_second: f64,
    pub rays_per_second: f64,
    /// `render::Rendered::busy`: the share of the threads' time spent rendering tiles.
    pub busy: f64,
}

pub fn path_trace(scene: &Scene, threads: usize) -> Result<PathRate> {
    let rendered = render::render(scene, Options { threads: Some(threads), ..Options::default() }, &|_| {})?;
    let f = &rendered.film;
    let samples = f.width as f64 * f.height as f64 * f.spp as f64;
    Ok(PathRate {
        seconds: rendered.seconds,
        samples_per_second: samples / rendered.seconds,
        rays_per_second: f.rays as f64 / rendered.seconds,
        busy: rendered.busy,
    })
}

/// Writes `scene`'s geometry as triangles (quads split in two; other analytic shapes left
/// out) and a ray batch, as little-endian f32: 9 per triangle, 7 per ray (o, d, tmax), so
/// that another ray tracer can be timed on the same work.
pub fn dump(scene: &Scene, rays: &[Ray], triangles_path: &Path, rays_path: &Path) -> Result<()> {
    let mut tris: Vec<f32> = Vec::new();
    for p in scene.accel.primitives() {
        match p {
            Primitive::Triangle(v) => tris.extend(v.iter().flat_map(|v| v.to_array())),
            Primitive::Quad { corner, edge1, edge2 } => {
                for v in
                    [corner, corner + edge1, corner + edge1 + edge2, corner, corner + edge1 + edge2, corner + edge2]
                {
                    tris.extend(v.to_array());
                }
            }
            Primitive::Sphere { .. } | Primitive::Cylinder { .. } => {}
        }
    }
    let ray_floats: Vec<f32> =
        rays.iter().flat_map(|r| [r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z, r.tmax.min(f32::MAX)]).collect();
    for (path, data) in [(triangles_path, &tris), (rays_path, &ray_floats)] {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        crate::output::write_atomically(path, |tmp| {
            std::fs::write(tmp, &bytes).with_context(|| format!("cannot write {}", path.display()))
        })?;
    }
    Ok(())
}
