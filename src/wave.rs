//! The integrator's paths advanced together: one sample of every pixel of a tile, a stage at
//! a time over all the paths still going (camera rays, closest hits, the interactions' random
//! numbers, interactions, shadow rays), where `integrator::trace` takes one path's rays one
//! after the other. Each path does what `trace` would do with it, number for number and bit
//! for bit (`tests/render/wave.rs`); what changes is the order of the work, so that each stage
//! is one loop over many paths, and some of them (camera rays, numbers, the commonest
//! interactions: `crate::batch`) work on `LANES` paths per instruction.

use crate::accel::Intersection;
use crate::batch::{Batch, Finish, Lambert8, Round};
use crate::brdf::AshikhminShirley8;
use crate::film::{AovSums, PixelSums, Tile};
use crate::integrator::{Numbers, Path, Shadow, Tracer, pixel_number};
use crate::sampler::{LANES, SampleSamplers, Sampler};
use crate::scene::Scene;
use glam::Vec2;

/// The buffers of a tile's paths, kept from one wave to the next so that a wave allocates
/// nothing once they have grown to a tile's size.
#[derive(Default)]
pub struct Wave {
    round: Round,
    samplers: Vec<Sampler>,
    /// The paths still going, by index, in the order they started.
    live: Vec<u32>,
    /// The closest hit of each live path's ray.
    hits: Vec<Option<Intersection>>,
    /// Each live path's numbers for this round's interaction, by kind (`Numbers`).
    light: Vec<Vec2>,
    brdf: Vec<Vec2>,
    roulette: Vec<f32>,
    /// The interactions taken eight at a time, Lambert's and Ashikhmin–Shirley's.
    diffuse: Batch<Lambert8>,
    glossy: Batch<AshikhminShirley8>,
}

impl Wave {
    /// Sample `k` of every pixel of `tile`, its rays answered by `tracer` and its glossy
    /// batches taken out of line for `isa`'s instruction set, added to the tile's sums.
    #[inline(always)]
    pub fn render(&mut self, scene: &Scene, tracer: &impl Tracer, isa: impl Finish, tile: &mut Tile, k: u32) {
        // Sized for the tile once, where growing them push by push cost 1.8 % of a bunny render.
        let n = (tile.width * tile.height) as usize;
        // Each round's lists hold at most one entry a path: sized once, so that a later wave
        // with more of its paths alive at some round does not grow them.
        reset(&mut self.round.paths, n);
        reset(&mut self.samplers, n);
        reset(&mut self.live, n);
        reset(&mut self.round.next, n);
        reset(&mut self.hits, n);
        reset(&mut self.round.shadows, n);
        reset(&mut self.light, n);
        reset(&mut self.brdf, n);
        reset(&mut self.roulette, n);
        for i in 0..n as u32 {
            self.live.push(i);
        }
        self.camera_paths(scene, tile, k);
        for depth in 0.. {
            if self.live.is_empty() {
                break;
            }
            // Closest hits.
            self.hits.clear();
            // A loop, not `extend` over a map: LLVM left the adapter's fold out of line,
            // where it is compiled for the baseline instruction set, not this path's.
            for &i in &self.live {
                let p = &self.round.paths[i as usize];
                self.hits.push(tracer.intersect(p.o, p.d, f32::INFINITY));
            }
            // The interactions' numbers, kind by kind in the order each path draws them.
            let drawn = Numbers::drawn_at(&scene.settings, depth);
            let roulette = Numbers::roulette_at(&scene.settings, depth);
            if drawn {
                Sampler::get2_each(&mut self.samplers, &self.live, &mut self.light);
                Sampler::get2_each(&mut self.samplers, &self.live, &mut self.brdf);
            }
            self.roulette.clear();
            if roulette {
                for &i in &self.live {
                    self.roulette.push(self.samplers[i as usize].get1());
                }
            }
            // Interactions: Lambert's and Ashikhmin–Shirley's eight at a time in a batch of
            // each (`Batch`), the rest path by path. The order in which paths join `next` and
            // `shadows` changes nothing: each draws from its own sampler and adds to its own
            // pixel.
            self.round.shadows.clear();
            self.round.next.clear();
            let (diffuse, glossy) = (&mut self.diffuse, &mut self.glossy);
            for (n, (&i, &isect)) in self.live.iter().zip(&self.hits).enumerate() {
                let u = if drawn {
                    Numbers {
                        light: self.light[n],
                        brdf: self.brdf[n],
                        roulette: if roulette { self.roulette[n] } else { 0.0 },
                    }
                } else {
                    Numbers::default()
                };
                if drawn && let Some(isect) = &isect {
                    let path = &self.round.paths[i as usize];
                    if diffuse.push(scene, i, path, isect, u) {
                        if diffuse.is_full() {
                            diffuse.finish(scene, depth, &mut self.round);
                        }
                        continue;
                    }
                    if glossy.push(scene, i, path, isect, u) {
                        if glossy.is_full() {
                            isa.finish(glossy, scene, depth, &mut self.round);
                        }
                        continue;
                    }
                }
                let step = self.round.paths[i as usize].interact(scene, isect, depth, u);
                if let Some(shadow) = step.shadow {
                    self.round.shadows.push((i, shadow));
                }
                if step.goes_on {
                    self.round.next.push(i);
                }
            }
            diffuse.finish(scene, depth, &mut self.round);
            isa.finish(glossy, scene, depth, &mut self.round);
            // Shadow rays.
            for &(i, Shadow { ray, contribution, light }) in &self.round.shadows {
                if !tracer.occluded(ray.o, ray.d, ray.tmax, light) {
                    self.round.paths[i as usize].out.radiance += contribution;
                }
            }
            std::mem::swap(&mut self.live, &mut self.round.next);
        }
        for (j, path) in self.round.paths.iter().enumerate() {
            let p = path.finish(scene);
            tile.rays += p.rays as u64;
            if !p.radiance.is_finite() {
                tile.nonfinite += 1;
                continue;
            }
            tile.sums[j] += PixelSums::of(p.radiance);
            if let Some(a) = tile.aovs.get_mut(j) {
                *a += AovSums::of(p.albedo, p.normal, p.depth);
            }
        }
    }
}

impl Wave {
    /// The camera paths of sample `k` of every pixel of `tile`, in rows, as
    /// `integrator::camera_path` makes each: their samplers' hashes, their film positions (the
    /// samplers' first numbers) and their directions, `LANES` pixels at a time, a lane each.
    #[inline(always)]
    fn camera_paths(&mut self, scene: &Scene, tile: &Tile, k: u32) {
        let s = &scene.settings;
        let seeds = SampleSamplers::new(s.sampler, s.seed, k as u64, s.spp);
        let pixel = |j: usize| {
            let (x, y) = (tile.x0 + j as u32 % tile.width, tile.y0 + j as u32 / tile.width);
            (x, y, pixel_number(s, x, y))
        };
        let n = self.live.len();
        let whole = n - n % LANES;
        // Lanes filled by loops, not `array::from_fn`, whose closures LLVM left out of line
        // (and so compiled for the baseline instruction set, `crate::isa`).
        for j in (0..whole).step_by(LANES) {
            let mut pixels = [0; LANES];
            for (l, p) in pixels.iter_mut().enumerate() {
                *p = pixel(j + l).2;
            }
            self.samplers.extend(seeds.at_each(pixels));
        }
        for j in whole..n {
            self.samplers.extend(seeds.at_each([pixel(j).2]));
        }
        // The film positions, each sampler's first number, held in the buffer the rounds'
        // light-sample numbers use next.
        Sampler::get2_each(&mut self.samplers, &self.live, &mut self.light);
        let film = |j: usize| {
            let (x, y, _) = pixel(j);
            Vec2::new(x as f32, y as f32) + self.light[j]
        };
        let camera = &scene.camera;
        for j in (0..whole).step_by(LANES) {
            let mut points = [Vec2::ZERO; LANES];
            for (l, p) in points.iter_mut().enumerate() {
                *p = film(j + l);
            }
            for d in camera.directions(points, s.width, s.height) {
                self.round.paths.push(Path::new(camera.position, d));
            }
        }
        for j in whole..n {
            let [d] = camera.directions([film(j)], s.width, s.height);
            self.round.paths.push(Path::new(camera.position, d));
        }
    }
}

/// Empties `list` and makes room for `n` entries (allocating only while it is smaller).
#[inline(always)]
fn reset<T>(list: &mut Vec<T>, n: usize) {
    list.clear();
    list.reserve(n);
}
