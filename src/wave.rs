//! The integrator's paths advanced together: one sample of every pixel of a tile, a stage at
//! a time over all the paths still going (closest hits, interactions, shadow rays), where
//! `integrator::trace` takes one path's rays one after the other. Each path does what `trace`
//! would do with it, number for number and bit for bit (`tests/render/wave.rs`); what
//! changes is the order of the work, so that each stage is one loop over many paths.

use crate::accel::Intersection;
use crate::film::{AovSums, PixelSums, Tile};
use crate::integrator::{CameraPath, Numbers, Path, Shadow, Tracer, camera_path};
use crate::sampler::Sampler;
use crate::scene::Scene;
use glam::Vec2;

/// The buffers of a tile's paths, kept from one wave to the next so that a wave allocates
/// nothing once they have grown to a tile's size.
#[derive(Default)]
pub struct Wave {
    paths: Vec<Path>,
    samplers: Vec<Sampler>,
    /// The paths still going, by index, in the order they started.
    live: Vec<u32>,
    next: Vec<u32>,
    /// The closest hit of each live path's ray.
    hits: Vec<Option<Intersection>>,
    /// Shadow rays asked for in this round, with the path that asked.
    shadows: Vec<(u32, Shadow)>,
    /// Each live path's numbers for this round's interaction, by kind (`Numbers`).
    light: Vec<Vec2>,
    brdf: Vec<Vec2>,
    roulette: Vec<f32>,
}

impl Wave {
    /// Sample `k` of every pixel of `tile`, its rays answered by `tracer`, added to the
    /// tile's sums.
    #[inline(always)]
    pub fn render(&mut self, scene: &Scene, tracer: &impl Tracer, tile: &mut Tile, k: u32) {
        // Sized for the tile once, where growing them push by push cost 1.8 % of a bunny render.
        let n = (tile.width * tile.height) as usize;
        reset(&mut self.paths, n);
        reset(&mut self.samplers, n);
        for y in tile.y0..tile.y0 + tile.height {
            for x in tile.x0..tile.x0 + tile.width {
                let CameraPath { path, sampler } = camera_path(scene, x, y, k);
                self.paths.push(path);
                self.samplers.push(sampler);
            }
        }
        // Each round's lists hold at most one entry a path: sized once, so that a later wave
        // with more of its paths alive at some round does not grow them.
        reset(&mut self.live, n);
        reset(&mut self.next, n);
        reset(&mut self.hits, n);
        reset(&mut self.shadows, n);
        reset(&mut self.light, n);
        reset(&mut self.brdf, n);
        reset(&mut self.roulette, n);
        for i in 0..n as u32 {
            self.live.push(i);
        }
        for depth in 0.. {
            if self.live.is_empty() {
                break;
            }
            // Closest hits.
            self.hits.clear();
            // A loop, not `extend` over a map: LLVM left the adapter's fold out of line,
            // where it is compiled for the baseline instruction set, not this path's.
            for &i in &self.live {
                let p = &self.paths[i as usize];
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
            // Interactions.
            self.shadows.clear();
            self.next.clear();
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
                let step = self.paths[i as usize].interact(scene, isect, depth, u);
                if let Some(shadow) = step.shadow {
                    self.shadows.push((i, shadow));
                }
                if step.goes_on {
                    self.next.push(i);
                }
            }
            // Shadow rays.
            for &(i, Shadow { ray, contribution }) in &self.shadows {
                if !tracer.occluded(ray.o, ray.d, ray.tmax) {
                    self.paths[i as usize].out.radiance += contribution;
                }
            }
            std::mem::swap(&mut self.live, &mut self.next);
        }
        for (j, path) in self.paths.iter().enumerate() {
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

/// Empties `list` and makes room for `n` entries (allocating only while it is smaller).
#[inline(always)]
fn reset<T>(list: &mut Vec<T>, n: usize) {
    list.clear();
    list.reserve(n);
}
