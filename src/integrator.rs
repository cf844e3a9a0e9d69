//! Unidirectional path tracing with next-event estimation, the whole integrator in one loop.
//!
//! At each surface interaction: add what the ray hit emits (weighted by the power heuristic
//! against light sampling when a BRDF sample found it); sample one light by power and trace a
//! shadow ray (weighted against BRDF sampling); sample the BRDF with the scene's strategy
//! (`mis`, `lobe` or `cosine`, the BRDF module's one-sample mixture) for the next direction;
//! Russian roulette from the `rr_depth`-th interaction on (`Settings::default`: the 3rd), never before a path's last segment. `max_bounces` counts surface
//! interactions: 1 is direct lighting only.
//!
//! The steps of a hit (`Accel::intersect`, `Accel::hit`, `Scene::shade`, `Lights::sample`,
//! `Material::sample`) are inlined into this loop. Called, they returned their structs through
//! memory, and the loop read them back before the stores had landed: store-forwarding stalls
//! were the hottest instructions of a profile. Inlined, the values stay in registers (Cornell
//! box 1.85 → 1.67 s, docs/steps.md).

use crate::accel::{Accel, Intersection};
use crate::sampler::Sampler;
use crate::scene::Scene;
use glam::Vec3;

/// The power heuristic (β = 2) weight of a strategy with density `a` against one with `b`,
/// a² / (a² + b²), written as 1 / (1 + (b/a)²): the squares themselves overflow f32 for
/// densities above ~1.8e19, which a sharp lobe (nu = nv = 1e20) or a small light reaches,
/// and made inf / inf = NaN.
#[inline]
pub fn power_heuristic(a: f32, b: f32) -> f32 {
    if a.is_infinite() {
        return 1.0;
    }
    if a <= 0.0 {
        return 0.0;
    }
    let r = b / a;
    1.0 / (1.0 + r * r)
}

/// One camera path's radiance, and what its first hit saw (for the AOV layers).
#[derive(Clone, Copy, Debug, Default)]
pub struct PathSample {
    pub radiance: Vec3,
    pub albedo: Vec3,
    pub normal: Vec3,
    pub depth: f32,
    pub rays: u32,
}

/// What a path asks of the scene's geometry: its rays. A render asks the scene's BVH; the
/// benchmark that splits a render's time into tracing and the rest (`bench::tracing_split`)
/// also keeps every ray, to trace them again alone.
pub trait Tracer {
    fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection>;
    fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool;
}

impl Tracer for Accel {
    #[inline(always)]
    fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        Accel::intersect(self, o, d, tmax)
    }

    #[inline(always)]
    fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool {
        Accel::occluded(self, o, d, tmax)
    }
}

/// Traces one path from `o` along the unit `d`, its rays answered by `tracer` (in a render,
/// `scene.accel`). Inlined into each instruction set's copy of the render loop (`isa`).
#[inline(always)]
pub fn trace(scene: &Scene, tracer: &impl Tracer, mut o: Vec3, mut d: Vec3, sampler: &mut Sampler) -> PathSample {
    let settings = &scene.settings;
    let lights = &scene.lights;
    let mut out = PathSample::default();
    let mut l = Vec3::ZERO;
    let mut beta = Vec3::ONE;
    // The density with which the last BRDF sample chose `d`, and where it left from.
    let (mut brdf_pdf, mut from) = (0.0f32, o);
    let mut depth = 0;
    loop {
        // Trace.
        out.rays += 1;
        let Some(isect) = tracer.intersect(o, d, f32::INFINITY) else {
            if let Some(env) = &lights.environment {
                let w = if depth == 0 { 1.0 } else { power_heuristic(brdf_pdf, lights.pdf_environment(d)) };
                l += beta * env.radiance(d) * w;
            }
            break;
        };
        let hit = scene.accel.hit(&isect, o, d);
        // Emit.
        let le = lights.emitted(isect.primitive, hit.ng, d);
        if le != Vec3::ZERO {
            let w = if depth == 0 {
                1.0
            } else {
                power_heuristic(brdf_pdf, lights.pdf_area(isect.primitive, from, hit.p, hit.ng))
            };
            l += beta * le * w;
        }
        if depth == settings.max_bounces {
            break;
        }
        let sp = scene.shade(&isect, hit, d);
        if depth == 0 {
            (out.albedo, out.normal, out.depth) = (sp.material().reflectance(), sp.frame.n, isect.t);
        }
        let wo = sp.frame.to_local(-d);
        // Light sample.
        if let Some(ls) = lights.sample(hit.p, sampler.get2())
            && ls.wi.dot(sp.ng) > 0.0
        {
            let wi = sp.frame.to_local(ls.wi);
            let e = sp.material().eval(wo, wi);
            if e.f != Vec3::ZERO {
                out.rays += 1;
                let shadow = ls.shadow_ray(&hit);
                if !tracer.occluded(shadow.o, shadow.d, shadow.tmax) {
                    l += beta * e.f * ls.radiance * (wi.z * power_heuristic(ls.pdf, e.pdf) / ls.pdf);
                }
            }
        }
        // BRDF sample.
        let Some(s) = sp.material().sample(wo, sampler.get2()) else { break };
        let wi = sp.frame.to_world(s.wi);
        if wi.dot(sp.ng) <= 0.0 {
            break;
        }
        // Throughput.
        beta *= s.weight();
        (brdf_pdf, from) = (s.pdf, hit.p);
        (o, d) = (hit.spawn_origin(wi), wi);
        depth += 1;
        // Roulette, from the `rr_depth`-th interaction on; not before the last segment, whose
        // emission is all a path has left to gather, so that `rr_depth` ≥ `max_bounces` is no
        // roulette at all.
        if depth >= settings.rr_depth && depth < settings.max_bounces {
            let q = beta.max_element().min(0.95);
            if sampler.get1() >= q {
                break;
            }
            beta /= q;
        }
    }
    if let Some(c) = settings.clamp {
        let y = crate::lights::luminance(l);
        if y > c {
            l *= c / y;
        }
    }
    out.radiance = l;
    out
}

#[cfg(test)]
mod tests {
    use super::power_heuristic;

    #[test]
    fn power_heuristic_is_finite_for_any_densities() {
        assert_eq!(power_heuristic(1.0, 1.0), 0.5);
        assert!((power_heuristic(3.0, 1.0) - 0.9).abs() < 1e-6);
        assert!((power_heuristic(1.0, 3.0) - 0.1).abs() < 1e-6);
        // Densities whose squares overflow f32.
        assert_eq!(power_heuristic(1e20, 1e20), 0.5);
        assert!((power_heuristic(3e30, 1e30) - 0.9).abs() < 1e-6);
        assert_eq!(power_heuristic(1e30, 1.0), 1.0);
        assert_eq!(power_heuristic(1.0, 1e30), 0.0);
        assert_eq!(power_heuristic(f32::MAX, f32::MAX), 0.5);
        // A delta strategy, and one that cannot make the sample.
        assert_eq!(power_heuristic(f32::INFINITY, 5.0), 1.0);
        assert_eq!(power_heuristic(5.0, f32::INFINITY), 0.0);
        assert_eq!(power_heuristic(0.0, 5.0), 0.0);
        assert_eq!(power_heuristic(0.0, 0.0), 0.0);
    }
}
