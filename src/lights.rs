//! Emitters: one-sided area lights (scene quads and emissive OBJ triangles) and the
//! environment (constant, or a lat-long map importance-sampled by radiance × sin θ).
//! One light is picked per shading point in proportion to its power; a map is among them, a
//! constant environment is left to BRDF sampling (`Lights::new` says why).

use crate::distribution::{Bin, Distribution1D, Distribution2D, PointSample};
use crate::elementary::atan2;
use crate::geometry::{Hit, Primitive, Ray, quad_hit, quad_point, triangle_hit, triangle_point};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// An emitting quad or triangle, with what every sample of it needs computed once.
#[derive(Clone, Copy, Debug)]
pub struct AreaLight {
    /// The emitting primitive's number (the acceleration structure's order), and the
    /// primitive itself, so that sampling it needs no look-up.
    pub primitive: u32,
    pub shape: Primitive,
    pub radiance: Vec3,
    /// The unit normal it emits along, its area, and the offset of a surface point on it.
    pub(crate) ng: Vec3,
    pub(crate) area: f32,
    pub(crate) offset: f32,
}

impl AreaLight {
    /// `None` for a sphere or cylinder, which cannot emit.
    pub fn new(primitive: u32, shape: Primitive, radiance: Vec3) -> Option<Self> {
        // The normal and offset of any point on it: those of a hit at its first corner.
        let Hit { ng, offset, .. } = match shape {
            Primitive::Quad { corner, edge1, edge2 } => quad_hit([corner, edge1, edge2], Vec2::ZERO),
            Primitive::Triangle(v) => triangle_hit(v, Vec2::ZERO),
            Primitive::Sphere { .. } | Primitive::Cylinder { .. } => return None,
        };
        Some(AreaLight { primitive, shape, radiance, ng, area: shape.area(), offset })
    }

    /// A uniformly distributed point on the light.
    #[inline(always)]
    fn sample_point(&self, u: Vec2) -> Vec3 {
        match self.shape {
            Primitive::Quad { corner, edge1, edge2 } => quad_point([corner, edge1, edge2], u),
            Primitive::Triangle(v) => {
                // Uniform barycentrics by the square-root map.
                let s = u.x.sqrt();
                triangle_point(v, Vec2::new(1.0 - s, u.y * s))
            }
            Primitive::Sphere { .. } | Primitive::Cylinder { .. } => unreachable!("AreaLight::new refuses them"),
        }
    }
}

#[derive(Clone, Debug)]
pub enum Environment {
    Constant(Vec3),
    Map(EnvironmentMap),
}

/// Lat-long: column x ↦ φ = 2πx/width around +y starting at +x toward +z; row y ↦ θ = πy/height
/// from +y. Texels are scaled by `scale`.
#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
    scale: Vec3,
    distribution: Distribution2D,
}

impl Environment {
    pub fn map(width: usize, height: usize, texels: Vec<Vec3>, scale: Vec3) -> Self {
        // Weight by sin θ so that the density in (x, y) maps to one in solid angle (pbrt's choice).
        let weights: Vec<f32> = texels
            .iter()
            .enumerate()
            .map(|(i, &t)| luminance(t * scale).max(0.0) * (PI * ((i / width) as f32 + 0.5) / height as f32).sin())
            .collect();
        let distribution = Distribution2D::new(&weights, width);
        Environment::Map(EnvironmentMap { width, height, texels, scale, distribution })
    }

    /// Radiance arriving from direction `d` (unit, world space).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        match self {
            Environment::Constant(l) => *l,
            Environment::Map(m) => m.radiance(d),
        }
    }

    /// The mean radiance over the sphere, for picking lights by power (and telling a black one).
    pub fn mean_radiance(&self) -> Vec3 {
        match self {
            Environment::Constant(l) => *l,
            Environment::Map(m) => m.mean_radiance(),
        }
    }
}

impl EnvironmentMap {
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        self.radiance_at(direction_to_latlong(d))
    }

    /// The radiance from `d` and the density of `sample` there, from one lat-long conversion
    /// where `radiance` and `pdf` take one each (two arc tangents).
    pub fn seen(&self, d: Vec3) -> Seen {
        let uv = direction_to_latlong(d);
        Seen { radiance: self.radiance_at(uv), pdf: self.pdf_at(uv) }
    }

    fn radiance_at(&self, uv: Vec2) -> Vec3 {
        let x = ((uv.x * self.width as f32) as usize).min(self.width - 1);
        let y = ((uv.y * self.height as f32) as usize).min(self.height - 1);
        self.texels[y * self.width + x] * self.scale
    }

    pub fn mean_radiance(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        for (i, t) in self.texels.iter().enumerate() {
            let theta = PI * ((i / self.width) as f32 + 0.5) / self.height as f32;
            sum += *t * theta.sin();
        }
        sum * self.scale * (PI / (2.0 * (self.width * self.height) as f32))
    }

    /// A direction toward the map, drawn by radiance × sin θ, and its solid-angle density.
    pub fn sample(&self, u: Vec2) -> EnvironmentSample {
        let PointSample { p: uv, pdf: pdf_uv } = self.distribution.sample(u);
        let sin_theta = (PI * uv.y).sin();
        let pdf = if sin_theta > 0.0 { pdf_uv / (2.0 * PI * PI * sin_theta) } else { 0.0 };
        EnvironmentSample { wi: latlong_to_direction(uv), pdf }
    }

    /// The density of `sample` at direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        self.pdf_at(direction_to_latlong(d))
    }

    fn pdf_at(&self, uv: Vec2) -> f32 {
        let sin_theta = (PI * uv.y).sin();
        if sin_theta > 0.0 { self.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta) } else { 0.0 }
    }
}

/// What a ray that leaves the scene along a direction sees of the environment: its radiance,
/// and the density with which `Lights::sample` picks the environment and draws that direction
/// (0 for a constant environment, which takes no light samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    pub radiance: Vec3,
    pub pdf: f32,
}

/// A direction drawn by `EnvironmentMap::sample`, with its solid-angle density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentSample {
    pub wi: Vec3,
    pub pdf: f32,
}

/// The lat-long coordinates of the unit direction `d`. θ is atan2 of the distance from the
/// axis and the height, where acos(d.y) lost its digits near the poles (at θ ~ 3e-4 it was
/// 30 % off, and a sample's pdf there disagreed with `pdf` at its own direction).
pub fn direction_to_latlong(d: Vec3) -> Vec2 {
    let phi = atan2(d.z, d.x).rem_euclid(TAU);
    let theta = atan2((d.x * d.x + d.z * d.z).sqrt(), d.y);
    Vec2::new(phi / TAU, theta / PI)
}

pub fn latlong_to_direction(uv: Vec2) -> Vec3 {
    let (phi, theta) = (TAU * uv.x, PI * uv.y);
    Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())
}

/// A point drawn on a light, as seen from a shading point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub wi: Vec3,
    /// The point on the light; none for the environment, which is infinitely far.
    pub point: Option<Vec3>,
    pub radiance: Vec3,
    /// Solid-angle density, including the probability of having picked this light.
    pub pdf: f32,
    /// The surface offset at the light's end of the shadow ray.
    pub offset: f32,
    /// The area light's primitive (none for the environment): the shadow ray stops short of
    /// it, so it cannot shadow the sample (`Accel::occluded_with`).
    pub light: Option<u32>,
}

impl LightSample {
    /// The shadow ray from `hit` to this sample: origin lifted off the surface, unit direction
    /// and the ray parameter that stops short of the light by the light's own offset. The ray
    /// aims at the light point from the lifted origin (pbrt's SpawnRayTo): keeping `wi` from
    /// the unlifted point instead moves where the ray meets the light, by more than the light's
    /// offset on a surface with large coordinates, and the light then shadowed itself.
    pub fn shadow_ray(&self, hit: &crate::geometry::Hit) -> Ray {
        let o = hit.spawn_origin(self.wi);
        let Some(point) = self.point else { return Ray { o, d: self.wi, tmax: f32::INFINITY } };
        let to = point - o;
        let length = to.length();
        Ray { o, d: to / length, tmax: length * (1.0 - 1e-5) - self.offset }
    }
}

/// A light picked for a light sample (`Lights::pick`): the probability of the pick, and the
/// number to sample it with (`u.x` rescaled to the light's share of [0, 1), and `u.y`).
pub(crate) enum Pick<'a> {
    /// `light` is `Lights::area[index]`.
    Area {
        light: &'a AreaLight,
        index: u32,
        u: Vec2,
        pdf: f32,
    },
    Environment {
        u: Vec2,
        pdf: f32,
    },
}

pub struct Lights {
    pub area: Vec<AreaLight>,
    pub environment: Option<Environment>,
    /// Over `area`, then the environment as the last entry when there is one.
    pick: Option<Distribution1D>,
    /// (primitive number, index in `area`) for each area light, sorted by primitive: a
    /// look-up per hit, with no per-primitive table for the many that do not emit.
    light_of_primitive: Vec<(u32, u32)>,
}

impl Lights {
    /// `scene_radius` sizes a map's power (π L̄ over a disc of that radius). A map takes light
    /// samples; a constant environment is left to BRDF sampling, which draws directions toward
    /// it as a light sample would have to, in proportion to f·cos (exactly so for Lambert),
    /// where a light sample, uniform over the sphere, spent half its draws below the surface
    /// and a share of every pixel's samples taken from the other lights. Every strategy's
    /// density is positive wherever f is (the lobe strategy's by its defensive cosine share).
    /// There `environment_seen`'s density is 0, so BRDF samples that reach it weigh 1.
    pub fn new(area: Vec<AreaLight>, environment: Option<Environment>, scene_radius: f32) -> Self {
        let mut power: Vec<f32> = area.iter().map(|l| PI * luminance(l.radiance) * l.area).collect();
        if let Some(Environment::Map(m)) = &environment {
            power.push(PI * luminance(m.mean_radiance()) * PI * scene_radius * scene_radius);
        }
        let pick = (!power.is_empty()).then(|| Distribution1D::new(power));
        let mut light_of_primitive: Vec<(u32, u32)> =
            area.iter().enumerate().map(|(i, l)| (l.primitive, i as u32)).collect();
        light_of_primitive.sort_unstable();
        Self { area, environment, pick, light_of_primitive }
    }

    pub fn is_empty(&self) -> bool {
        self.pick.is_none()
    }

    /// Whether light sampling takes all the direct light: there is something to sample and no
    /// (non-black) constant environment, which `new` leaves to BRDF sampling.
    pub fn sample_all_direct_light(&self) -> bool {
        !self.is_empty() && !matches!(&self.environment, Some(Environment::Constant(l)) if *l != Vec3::ZERO)
    }

    pub(crate) fn light_of(&self, prim: u32) -> Option<usize> {
        let at = self.light_of_primitive.binary_search_by_key(&prim, |&(p, _)| p).ok()?;
        Some(self.light_of_primitive[at].1 as usize)
    }

    /// The emitted radiance leaving primitive `prim` toward `-d` at a point with geometric
    /// normal `ng` (one-sided: only on the side ng faces).
    pub fn emitted(&self, prim: u32, ng: Vec3, d: Vec3) -> Vec3 {
        match self.light_of(prim) {
            Some(i) if ng.dot(d) < 0.0 => self.area[i].radiance,
            _ => Vec3::ZERO,
        }
    }

    /// The density with which `sample` from `p` reaches point `q` (normal `ng`) on primitive `prim`.
    pub fn pdf_area(&self, prim: u32, p: Vec3, q: Vec3, ng: Vec3) -> f32 {
        let (Some(pick), Some(i)) = (&self.pick, self.light_of(prim)) else { return 0.0 };
        let to = q - p;
        let d2 = to.length_squared();
        let cos_l = ng.dot(-to).max(0.0) / d2.sqrt();
        if cos_l <= 0.0 {
            return 0.0;
        }
        pick.discrete_pdf(i) * d2 / (cos_l * self.area[i].area)
    }

    /// The environment as a ray leaving along `d` sees it (none without one): its radiance, and
    /// the density with which `sample` picks the environment and direction `d`, from one
    /// look-up of the map.
    #[inline(always)]
    pub fn environment_seen(&self, d: Vec3) -> Option<Seen> {
        Some(match (&self.pick, self.environment.as_ref()?) {
            (_, Environment::Constant(l)) => Seen { radiance: *l, pdf: 0.0 },
            (Some(pick), Environment::Map(m)) => {
                let seen = m.seen(d);
                Seen { pdf: pick.discrete_pdf(pick.len() - 1) * seen.pdf, ..seen }
            }
            (None, Environment::Map(m)) => Seen { radiance: m.radiance(d), pdf: 0.0 },
        })
    }

    /// The light `sample` takes with `u`, picked by power with `u.x`; none without lights.
    #[inline(always)]
    pub(crate) fn pick(&self, u: Vec2) -> Option<Pick<'_>> {
        let pick = self.pick.as_ref()?;
        let Bin { index: i, u: rescaled } = pick.sample_discrete(u.x);
        let u = Vec2::new(rescaled, u.y);
        let pdf = pick.discrete_pdf(i);
        Some(match self.area.get(i) {
            Some(light) => Pick::Area { light, index: i as u32, u, pdf },
            None => Pick::Environment { u, pdf },
        })
    }

    /// Picks a light by power with `u.x` and a point on it with (u.x rescaled to the light's
    /// share of [0, 1), u.y), as seen from `p`. One 2D number for both (Mitsuba's sample
    /// reuse): a number of its own for the pick left each light a random subset of a pixel's
    /// stratified points, no longer stratified on the light (docs/accuracy.md: 1.7× the bench
    /// bunny's error at 64 spp).
    // Inlined into the path loop (integrator.rs says why).
    #[inline(always)]
    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let (light, u, pick_pdf) = match self.pick(u)? {
            Pick::Area { light, u, pdf, .. } => (light, u, pdf),
            Pick::Environment { u, pdf: pick_pdf } => {
                let Some(Environment::Map(m)) = &self.environment else { return None };
                let EnvironmentSample { wi, pdf } = m.sample(u);
                return (pdf > 0.0).then(|| LightSample {
                    wi,
                    point: None,
                    radiance: m.radiance(wi),
                    pdf: pick_pdf * pdf,
                    offset: 0.0,
                    light: None,
                });
            }
        };
        let q = light.sample_point(u);
        let to = q - p;
        let d2 = to.length_squared();
        let distance = d2.sqrt();
        let wi = to / distance;
        let cos_l = -light.ng.dot(wi);
        if cos_l <= 0.0 || d2 == 0.0 {
            return None; // the back of a one-sided light
        }
        Some(LightSample {
            wi,
            point: Some(q),
            radiance: light.radiance,
            pdf: pick_pdf * d2 / (cos_l * light.area),
            offset: light.offset,
            light: Some(light.primitive),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pixel's 64 Sobol points drawn on two lights of equal power put 32 on each, and those
    /// stay a (0, 5, 2)-net on the light: one point in every cell of each 2^a × 2^(5−a) grid.
    /// A number of its own for the pick gave each light a random half of the points instead,
    /// which leaves cells empty and others doubled.
    #[test]
    fn each_light_keeps_its_share_of_a_pixels_points_stratified() {
        let quad = |x: f32| Primitive::Quad { corner: Vec3::new(x, 2.0, 0.0), edge1: Vec3::X, edge2: Vec3::Z };
        let area = (0..2).map(|i| AreaLight::new(i, quad(3.0 * i as f32), Vec3::ONE).unwrap()).collect();
        let lights = Lights::new(area, None, 10.0);
        let mut on = [Vec::new(), Vec::new()];
        for k in 0..64 {
            let mut sampler = crate::sampler::Sampler::new(crate::sampler::SamplerKind::Sobol, 5, 77, k, 64);
            let point = lights.sample(Vec3::ZERO, sampler.get2()).unwrap().point.unwrap();
            let light = usize::from(point.x >= 3.0);
            on[light].push(Vec2::new(point.x - 3.0 * light as f32, point.z));
        }
        for (light, points) in on.iter().enumerate() {
            assert_eq!(points.len(), 32, "light {light}");
            for a in 0..=5 {
                let (nx, ny) = (1usize << a, 1usize << (5 - a));
                let mut cells = vec![0; nx * ny];
                for p in points {
                    cells[((p.y * ny as f32) as usize).min(ny - 1) * nx + ((p.x * nx as f32) as usize).min(nx - 1)] +=
                        1;
                }
                assert!(cells.iter().all(|&c| c == 1), "light {light}, {nx}×{ny} cells: {cells:?}");
            }
        }
    }

    /// A constant environment, left to BRDF sampling, gets none of the light samples, all of
    /// which then go to the area lights, and has no light-sample density; a map of the same
    /// radiance gets its share.
    #[test]
    fn a_constant_environment_takes_no_light_samples_and_a_map_does() {
        let quad = Primitive::Quad { corner: Vec3::new(0.0, 2.0, 0.0), edge1: Vec3::X, edge2: Vec3::Z };
        let constant = Environment::Constant(Vec3::ONE);
        let map = Environment::map(4, 2, vec![Vec3::ONE; 8], Vec3::ONE);
        for (environment, sample_environment) in [(constant, false), (map, true)] {
            let area = vec![AreaLight::new(0, quad, Vec3::ONE).unwrap()];
            let lights = Lights::new(area, Some(environment), 10.0);
            let samples: Vec<_> =
                (0..256).map(|k| lights.sample(Vec3::ZERO, Vec2::new((k as f32 + 0.5) / 256.0, 0.5))).collect();
            let to_environment = samples.iter().flatten().filter(|s| s.point.is_none()).count();
            let to_quad = samples.iter().flatten().filter(|s| s.point.is_some()).count();
            assert_eq!(to_environment > 0, sample_environment);
            // With the constant, every light sample goes to the quad, none is spent.
            assert_eq!(to_quad == 256, !sample_environment, "{to_quad} of 256 on the quad");
            assert_eq!(lights.environment_seen(Vec3::X).unwrap().pdf > 0.0, sample_environment);
        }
    }

    #[test]
    fn latlong_round_trips() {
        for uv in [Vec2::new(0.1, 0.2), Vec2::new(0.75, 0.9), Vec2::new(0.5, 0.5)] {
            assert!((direction_to_latlong(latlong_to_direction(uv)) - uv).length() < 1e-5);
        }
        assert!((latlong_to_direction(Vec2::new(0.3, 0.0)) - Vec3::Y).length() < 1e-6, "row 0 is up");
    }

    /// The map's sampling pdf integrates to 1 over the sphere and agrees with its samples.
    #[test]
    fn environment_map_pdf_is_a_density() {
        let (w, h) = (16, 8);
        let texels: Vec<Vec3> = (0..w * h).map(|i| Vec3::splat(1.0 + (i % 7) as f32)).collect();
        let Environment::Map(env) = Environment::map(w, h, texels, Vec3::ONE) else { unreachable!("a map") };
        let n = 400;
        let mut total = 0.0f64;
        for j in 0..n {
            for i in 0..2 * n {
                let uv = Vec2::new((i as f32 + 0.5) / (2 * n) as f32, (j as f32 + 0.5) / n as f32);
                let d = latlong_to_direction(uv);
                let domega = (2.0 * PI / (2 * n) as f32) * (PI / n as f32) * (PI * uv.y).sin();
                total += (env.pdf(d) * domega) as f64;
            }
        }
        assert!((total - 1.0).abs() < 1e-3, "{total}");
        let EnvironmentSample { wi: d, pdf } = env.sample(Vec2::new(0.37, 0.61));
        assert!((pdf - env.pdf(d)).abs() < 1e-3 * pdf);
    }
}
