//! Unidirectional path tracing with next-event estimation: one interaction of a path
//! (`Path::interact`), and the one-path loop over them (`trace`), the specification that the
//! renderer's waves of paths (`crate::wave`) match bit for bit.
//!
//! At each surface interaction: add what the ray hit emits (weighted by the power heuristic
//! against light sampling when a BRDF sample found it); sample one light by power and ask for
//! a shadow ray (weighted against BRDF sampling); sample the BRDF with the scene's strategy
//! (`mis`, `lobe` or `cosine`, the BRDF module's one-sample mixture) for the next direction;
//! Russian roulette from the `rr_depth`-th interaction on (`Settings::default`: the 3rd),
//! never before a path's last segment. `max_bounces` counts surface interactions: 1 is direct
//! lighting only. An interaction's random numbers are drawn before it (`Numbers`), so that a
//! wave draws them for all its paths at once.
//!
//! The steps of a hit (`Accel::hit`, `Scene::shade`, `Lights::sample`, `Material::sample`) are
//! inlined into the interaction. Called, they returned their structs through memory, read
//! back before the stores had landed: store-forwarding stalls were the hottest instructions
//! of a profile. Inlined, the values stay in registers (Cornell box 1.85 → 1.67 s,
//! docs/steps.md).

use crate::accel::{Accel, Halves, Intersection, NodeTest};
use crate::geometry::Ray;
use crate::sampler::Sampler;
use crate::scene::{Scene, Settings};
use glam::{Vec2, Vec3};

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
    /// Whether anything lies along o + t·d for t in (0, tmax), where the ray aims at the area
    /// light `light` (whose own primitive it stops short of).
    fn occluded(&self, o: Vec3, d: Vec3, tmax: f32, light: Option<u32>) -> bool;
}

impl Tracer for Accel {
    #[inline(always)]
    fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        Accel::intersect(self, o, d, tmax)
    }

    #[inline(always)]
    fn occluded(&self, o: Vec3, d: Vec3, tmax: f32, light: Option<u32>) -> bool {
        self.occluded_with(Halves, o, d, tmax, light)
    }
}

/// The accelerator with its nodes tested by `wide`, the render loop's instruction set's test
/// (`accel::NodeTest`): the same answers as `Accel`'s own.
#[derive(Clone, Copy)]
pub struct Wide<'a, W> {
    pub accel: &'a Accel,
    pub wide: W,
}

impl<W: NodeTest> Tracer for Wide<'_, W> {
    #[inline(always)]
    fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        self.accel.intersect_with(self.wide, o, d, tmax)
    }

    #[inline(always)]
    fn occluded(&self, o: Vec3, d: Vec3, tmax: f32, light: Option<u32>) -> bool {
        self.accel.occluded_with(self.wide, o, d, tmax, light)
    }
}

/// A path between its rays: the ray it traces next, what it carries, and what it has
/// gathered so far (`out`, whose radiance is the sum before clamping).
#[derive(Clone, Copy, Debug)]
pub struct Path {
    pub o: Vec3,
    pub d: Vec3,
    pub(crate) beta: Vec3,
    /// The density with which the last BRDF sample chose `d`, and where it left from.
    pub(crate) brdf_pdf: f32,
    pub(crate) from: Vec3,
    pub out: PathSample,
}

/// A shadow ray a path asks for, and what it adds to the path's radiance if unoccluded.
#[derive(Clone, Copy, Debug)]
pub struct Shadow {
    pub ray: Ray,
    pub contribution: Vec3,
    /// The area light it aims at (`LightSample::light`).
    pub light: Option<u32>,
}

/// The numbers an interaction draws, in the order it takes them from its path's sampler: a
/// light sample's, the BRDF sample's and, where roulette may end the path after it, the
/// roulette number (`Numbers::draw`). Drawn ahead of the interaction, so that a wave draws
/// them for all its paths in one stage (`Sampler::get2_each`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Numbers {
    pub light: Vec2,
    pub brdf: Vec2,
    pub roulette: f32,
}

impl Numbers {
    /// Whether the interaction at `depth` draws any numbers: the last one only gathers
    /// emission.
    #[inline(always)]
    pub fn drawn_at(settings: &Settings, depth: u32) -> bool {
        depth < settings.max_bounces
    }

    /// Whether the interaction at `depth` draws a roulette number: from the `rr_depth`-th
    /// interaction on, not before the path's last segment, whose emission is all it has left
    /// to gather (so that `rr_depth` ≥ `max_bounces` is no roulette at all).
    #[inline(always)]
    pub fn roulette_at(settings: &Settings, depth: u32) -> bool {
        depth + 1 >= settings.rr_depth && depth + 1 < settings.max_bounces
    }

    /// The numbers of the interaction at `depth`, from `sampler`.
    #[inline(always)]
    pub fn draw(settings: &Settings, depth: u32, sampler: &mut Sampler) -> Self {
        if !Self::drawn_at(settings, depth) {
            return Numbers::default();
        }
        let (light, brdf) = (sampler.get2(), sampler.get2());
        let roulette = if Self::roulette_at(settings, depth) { sampler.get1() } else { 0.0 };
        Numbers { light, brdf, roulette }
    }
}

/// What a path's interaction leaves to do: trace a shadow ray, and whether it goes on to
/// its next ray (`Path::o`, `Path::d`).
#[derive(Clone, Copy, Debug)]
pub struct Step {
    pub shadow: Option<Shadow>,
    pub goes_on: bool,
}

impl Path {
    /// A camera path from `o` along the unit `d`.
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Path { o, d, beta: Vec3::ONE, brdf_pdf: 0.0, from: o, out: PathSample::default() }
    }

    /// The path's radiance and first hit, its radiance clamped as the scene asks.
    #[inline(always)]
    pub fn finish(&self, scene: &Scene) -> PathSample {
        let mut out = self.out;
        if let Some(c) = scene.settings.clamp {
            let y = crate::lights::luminance(out.radiance);
            if y > c {
                out.radiance *= c / y;
            }
        }
        out
    }

    /// The path's `depth`-th interaction (0 at the camera ray's hit), given what its ray hit:
    /// what it emits (weighted by the power heuristic against light sampling when a BRDF
    /// sample found it); a light sample, whose shadow ray the caller traces; the BRDF sample
    /// for the next ray, and roulette, each from its number in `u` (`Numbers::draw`). The
    /// path's rays are counted here, the shadow ray's too, as they are asked for.
    #[inline(always)]
    pub fn interact(&mut self, scene: &Scene, isect: Option<Intersection>, depth: u32, u: Numbers) -> Step {
        let settings = &scene.settings;
        let lights = &scene.lights;
        let (o, d, beta) = (self.o, self.d, self.beta);
        let out = &mut self.out;
        let end = Step { shadow: None, goes_on: false };
        out.rays += 1;
        let Some(isect) = isect else {
            if let Some(seen) = lights.environment_seen(d) {
                let w = if depth == 0 { 1.0 } else { power_heuristic(self.brdf_pdf, seen.pdf) };
                out.radiance += beta * seen.radiance * w;
            }
            return end;
        };
        let hit = scene.accel.hit(&isect, o, d);
        // Emit.
        let le = lights.emitted(isect.primitive, hit.ng, d);
        if le != Vec3::ZERO {
            let w = if depth == 0 {
                1.0
            } else {
                power_heuristic(self.brdf_pdf, lights.pdf_area(isect.primitive, self.from, hit.p, hit.ng))
            };
            out.radiance += beta * le * w;
        }
        if depth == settings.max_bounces {
            return end;
        }
        let mut textured = None;
        let sp = scene.shade(&isect, hit, d, &mut textured);
        if depth == 0 {
            (out.albedo, out.normal, out.depth) = (sp.material.reflectance(), sp.frame.n, isect.t);
        }
        let wo = sp.frame.to_local(-d);
        // Light sample.
        let mut shadow = None;
        if let Some(ls) = lights.sample(hit.p, u.light)
            && ls.wi.dot(sp.ng) > 0.0
        {
            let wi = sp.frame.to_local(ls.wi);
            let e = sp.material.eval(wo, wi);
            if e.f != Vec3::ZERO {
                out.rays += 1;
                let contribution = beta * e.f * ls.radiance * (wi.z * power_heuristic(ls.pdf, e.pdf) / ls.pdf);
                shadow = Some(Shadow { ray: ls.shadow_ray(&hit), contribution, light: ls.light });
            }
        }
        // BRDF sample.
        let Some(s) = sp.material.sample(wo, u.brdf) else { return Step { shadow, goes_on: false } };
        let wi = sp.frame.to_world(s.wi);
        if wi.dot(sp.ng) <= 0.0 {
            return Step { shadow, goes_on: false };
        }
        // Throughput.
        let mut beta = beta * s.weight();
        (self.brdf_pdf, self.from) = (s.pdf, hit.p);
        (self.o, self.d) = (hit.spawn_origin(wi), wi);
        // Roulette (`Numbers::roulette_at` says where).
        if Numbers::roulette_at(settings, depth) {
            let q = beta.max_element().min(0.95);
            if u.roulette >= q {
                return Step { shadow, goes_on: false };
            }
            beta /= q;
        }
        self.beta = beta;
        Step { shadow, goes_on: true }
    }
}

/// Sample `k` of pixel (px, py): its camera path, through a point of the pixel that is the
/// sample's first 2D number, and the sampler it goes on drawing from.
pub struct CameraPath {
    pub path: Path,
    pub sampler: Sampler,
}

#[inline(always)]
pub fn camera_path(scene: &Scene, px: u32, py: u32, k: u32) -> CameraPath {
    let s = &scene.settings;
    let mut sampler = Sampler::new(s.sampler, s.seed, pixel_number(s, px, py), k as u64, s.spp);
    let film = Vec2::new(px as f32, py as f32) + sampler.get2();
    let d = scene.camera.direction(film, s.width, s.height);
    CameraPath { path: Path::new(scene.camera.position, d), sampler }
}

/// Pixel (px, py)'s number in the film, row by row: what its samplers are seeded with.
#[inline(always)]
pub fn pixel_number(settings: &Settings, px: u32, py: u32) -> u64 {
    py as u64 * settings.width as u64 + px as u64
}

/// Sample `k` of pixel (px, py), traced by `trace`.
pub fn camera_sample(scene: &Scene, tracer: &impl Tracer, px: u32, py: u32, k: u32) -> PathSample {
    let CameraPath { path, mut sampler } = camera_path(scene, px, py, k);
    trace(scene, tracer, path.o, path.d, &mut sampler)
}

/// Traces one path from `o` along the unit `d`, its rays answered by `tracer`, one ray after
/// the other: the integrator as a loop, the specification that `Wave` (which advances many
/// paths a stage at a time) must match bit for bit.
#[inline(always)]
pub fn trace(scene: &Scene, tracer: &impl Tracer, o: Vec3, d: Vec3, sampler: &mut Sampler) -> PathSample {
    let mut path = Path::new(o, d);
    for depth in 0.. {
        let isect = tracer.intersect(path.o, path.d, f32::INFINITY);
        let u = Numbers::draw(&scene.settings, depth, sampler);
        let step = path.interact(scene, isect, depth, u);
        if let Some(Shadow { ray, contribution, light }) = step.shadow
            && !tracer.occluded(ray.o, ray.d, ray.tmax, light)
        {
            path.out.radiance += contribution;
        }
        if !step.goes_on {
            break;
        }
    }
    path.finish(scene)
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
