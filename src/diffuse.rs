//! The interactions of eight paths at once, for the commonest hit: an untextured Lambert
//! surface that does not emit, lit by an area light or by none. The wave (`crate::wave`)
//! gathers such paths into `Diffuse8`'s lanes and takes every other interaction one path at
//! a time (`Path::interact`). Each lane does what `Path::interact` does, step for step and
//! bit for bit (`tests/render/wave.rs` compares the two): a triangle hit's point and normal
//! (other shapes' come from `Accel::hit`, path by path), the shading normal and frame, the
//! light sample and its shadow ray, Lambert's value and density, the power heuristic, and
//! the cosine-weighted BRDF sample, as `F8` and `V8` lanes (`crate::lanes`) with `select`
//! where the scalar code branches.

use crate::accel::Intersection;
use crate::brdf::Material;
use crate::geometry::{OFFSET_SCALE, Primitive, Ray};
use crate::integrator::{Numbers, Path, Shadow};
use crate::lanes::{F8, M8, V8, WIDTH};
use crate::lights::Pick;
use crate::sampling::sin_cos_quarter;
use crate::scene::Scene;
use std::f32::consts::{FRAC_1_PI, FRAC_PI_4};

/// Up to `WIDTH` paths' interactions, gathered lane by lane (`push`) and taken together
/// (`finish`).
#[derive(Default)]
pub struct Diffuse8 {
    len: usize,
    path: [u32; WIDTH],
    /// The hit triangle's vertices and barycentrics (b1, b2), and the ray's t; for a hit on
    /// another shape (`given`), its point, normal and offset (`Accel::hit`).
    vertex: [V8; 3],
    b1: F8,
    b2: F8,
    t: F8,
    given: M8,
    given_p: V8,
    given_ng: V8,
    given_offset: F8,
    /// The vertex normals, where `smooth`.
    normal: [V8; 3],
    smooth: M8,
    d: V8,
    beta: V8,
    rd: V8,
    /// The light picked (`lit`): its index in `Lights::area`, the pick's probability and the
    /// number to sample it with; then, filled by `finish` from the indices, a triangle's
    /// vertices or a quad's corner and edges (`AreaLight::sample_point`), its normal, area,
    /// offset and radiance.
    lit: M8,
    light_index: [u32; WIDTH],
    triangle_light: M8,
    light: [V8; 3],
    light_ng: V8,
    area: F8,
    light_offset: F8,
    radiance: V8,
    pick_pdf: F8,
    light_u: [F8; 2],
    brdf_u: [F8; 2],
    roulette: F8,
}

impl Diffuse8 {
    pub fn is_full(&self) -> bool {
        self.len == WIDTH
    }

    /// Takes path `i`'s interaction with `isect` into the next lane if it is one these lanes
    /// do; false, and nothing taken, otherwise. Only for an interaction that draws numbers
    /// (`Numbers::drawn_at`): the last one only gathers emission.
    #[inline(always)]
    pub fn push(&mut self, scene: &Scene, i: u32, path: &Path, isect: &Intersection, u: Numbers) -> bool {
        let accel = &scene.accel;
        let shape = &scene.shapes[accel.group(isect) as usize];
        let Material::Lambert(lambert) = &scene.materials[shape.material as usize] else { return false };
        if shape.maps.any() || scene.lights.light_of(isect.primitive).is_some() {
            return false;
        }
        let l = self.len;
        match scene.lights.pick(u.light) {
            None => (self.lit.0[l], self.light_index[l]) = (M8::of(false), 0),
            Some(Pick::Environment { .. }) => return false,
            Some(Pick::Area { index, u, pdf, .. }) => {
                self.lit.0[l] = M8::of(true);
                self.light_index[l] = index;
                self.pick_pdf.0[l] = pdf;
                (self.light_u[0].0[l], self.light_u[1].0[l]) = (u.x, u.y);
            }
        }
        let normals = shape
            .mesh
            .map(|m| &scene.meshes[m as usize])
            .filter(|m| !m.normals.is_empty())
            .zip(accel.vertex_index(isect));
        self.smooth.0[l] = M8::of(normals.is_some());
        if let Some((mesh, index)) = normals {
            for (lanes, k) in self.normal.iter_mut().zip(index) {
                lanes.set(l, mesh.normals[(k - mesh.first_vertex) as usize]);
            }
        }
        // A triangle's hit is computed in the lanes; any other shape's here.
        self.given.0[l] = match accel.triangle(isect) {
            Some(vertex) => {
                for (lanes, v) in self.vertex.iter_mut().zip(vertex) {
                    lanes.set(l, v);
                }
                M8::of(false)
            }
            None => {
                let hit = accel.hit(isect, path.o, path.d);
                self.given_p.set(l, hit.p);
                self.given_ng.set(l, hit.ng);
                self.given_offset.0[l] = hit.offset;
                M8::of(true)
            }
        };
        let b = isect.uv();
        (self.b1.0[l], self.b2.0[l], self.t.0[l]) = (b.x, b.y, isect.t);
        self.d.set(l, path.d);
        self.beta.set(l, path.beta);
        self.rd.set(l, lambert.rd());
        (self.brdf_u[0].0[l], self.brdf_u[1].0[l], self.roulette.0[l]) = (u.brdf.x, u.brdf.y, u.roulette);
        self.path[l] = i;
        self.len += 1;
        true
    }

    /// The lanes' interactions at `depth`, written back to their paths as `Path::interact`
    /// would: the shadow rays they ask for go to `shadows`, and the paths that go on to
    /// `next`. Leaves the lanes empty.
    #[inline(always)]
    pub fn finish(
        &mut self,
        scene: &Scene,
        depth: u32,
        paths: &mut [Path],
        shadows: &mut Vec<(u32, Shadow)>,
        next: &mut Vec<u32>,
    ) {
        if self.len == 0 {
            return;
        }
        let (zero, one) = (F8::splat(0.0), F8::splat(1.0));
        self.fill_lights(scene);
        let d = self.d;
        // The hit (`geometry::triangle_hit`).
        let [a, b, c] = self.vertex;
        let (b1, b2) = (self.b1, self.b2);
        let magnitude = a.abs().max(b.abs()).max(c.abs()).max_element();
        let b0 = one - b1 - b2;
        let p = V8::select(self.given, self.given_p, a * b0 + b * b1 + c * b2);
        let hit_ng = V8::select(self.given, self.given_ng, (b - a).cross(c - a).normalize());
        let offset = F8::select(self.given, self.given_offset, F8::splat(OFFSET_SCALE) * magnitude);
        // The shading normal, both normals turned to the ray's side (`Scene::shade`).
        let [na, nb, nc] = self.normal;
        let interpolated = na * b0 + nb * b1 + nc * b2;
        let rcp = one / interpolated.length();
        let mut ns = V8::select(self.smooth & rcp.is_finite() & rcp.gt(zero), interpolated * rcp, hit_ng);
        let behind = hit_ng.dot(d).gt(zero);
        let ng = V8::select(behind, -hit_ng, hit_ng);
        ns = V8::select(behind, -ns, ns);
        ns = V8::select(ns.dot(d).ge(zero), ng, ns);
        // `Frame::from_normal(ns)`.
        let sign = ns.z.sign();
        let fa = F8::splat(-1.0) / (sign + ns.z);
        let fb = ns.x * ns.y * fa;
        let fu = V8 { x: one + sign * ns.x * ns.x * fa, y: sign * fb, z: -sign * ns.x };
        let fv = V8 { x: fb, y: sign + ns.y * ns.y * fa, z: -ns.y };
        let frame = [fu, fv, ns];
        let wo = to_local(frame, -d);
        let f = self.rd * F8::splat(FRAC_1_PI);
        // The light sample (`Lights::sample`, `AreaLight::sample_point`).
        let [l0, l1, l2] = self.light;
        let [su, sv] = self.light_u;
        let on_quad = l0 + l1 * su + l2 * sv;
        let s = su.sqrt();
        let (t1, t2) = (one - s, sv * s);
        let on_triangle = l0 * (one - t1 - t2) + l1 * t1 + l2 * t2;
        let q = V8::select(self.triangle_light, on_triangle, on_quad);
        let to = q - p;
        let d2 = to.length_squared();
        let wi = to / d2.sqrt();
        let cos_l = -self.light_ng.dot(wi);
        let light_pdf = self.pick_pdf * d2 / (cos_l * self.area);
        let wi_local = to_local(frame, wi);
        // Lambert's value where both directions are above the surface; its f is `f` there.
        let reflects = !(wo.z.le(zero) | wi_local.z.le(zero));
        let brdf_pdf = F8::select(reflects, wi_local.z.max(zero) * F8::splat(FRAC_1_PI), zero);
        let f_light = V8::select(reflects, f, V8::ZERO);
        let shadowed = self.lit & !(cos_l.le(zero) | d2.eq(zero)) & wi.dot(ng).gt(zero) & !f_light.is_zero();
        let contribution =
            self.beta * f_light * self.radiance * (wi_local.z * power_heuristic(light_pdf, brdf_pdf) / light_pdf);
        let shadow_o = spawn_origin(p, hit_ng, offset, wi);
        let shadow_to = q - shadow_o;
        let length = shadow_to.length();
        let shadow_d = shadow_to / length;
        let shadow_tmax = length * F8::splat(1.0 - 1e-5) - self.light_offset;
        // The BRDF sample (`Lambert::sample`).
        let sampled = sample_cosine_hemisphere(self.brdf_u);
        let sample_pdf = sampled.z.max(zero) * F8::splat(FRAC_1_PI);
        let wi_world = fu * sampled.x + fv * sampled.y + ns * sampled.z;
        let goes_on = !(wo.z.le(zero) | sampled.z.le(zero)) & !wi_world.dot(ng).le(zero);
        let beta = self.beta * (f * (sampled.z / sample_pdf));
        let origin = spawn_origin(p, hit_ng, offset, wi_world);
        let roulette = Numbers::roulette_at(&scene.settings, depth);
        for l in 0..std::mem::take(&mut self.len) {
            let i = self.path[l];
            let path = &mut paths[i as usize];
            let out = &mut path.out;
            out.rays += 1;
            if depth == 0 {
                (out.albedo, out.normal, out.depth) = (self.rd.get(l), ns.get(l), self.t.0[l]);
            }
            if shadowed.lane(l) {
                out.rays += 1;
                let ray = Ray { o: shadow_o.get(l), d: shadow_d.get(l), tmax: shadow_tmax.0[l] };
                let light = Some(scene.lights.area[self.light_index[l] as usize].primitive);
                shadows.push((i, Shadow { ray, contribution: contribution.get(l), light }));
            }
            if !goes_on.lane(l) {
                continue;
            }
            let mut beta = beta.get(l);
            (path.brdf_pdf, path.from) = (sample_pdf.0[l], p.get(l));
            (path.o, path.d) = (origin.get(l), wi_world.get(l));
            if roulette {
                let q = beta.max_element().min(0.95);
                if self.roulette.0[l] >= q {
                    continue;
                }
                beta /= q;
            }
            path.beta = beta;
            next.push(i);
        }
    }

    /// The lanes' lights from their indices: one light's data in every lane when all the
    /// lanes picked it (always, in a scene of one light), lane by lane otherwise. Written
    /// lane by lane in `push`, a light's eighteen numbers were a third of what a lane stored.
    #[inline(always)]
    fn fill_lights(&mut self, scene: &Scene) {
        let area = &scene.lights.area;
        if area.is_empty() {
            return;
        }
        let data = |i: u32| {
            let light = &area[i as usize];
            let (corners, triangle) = match light.shape {
                Primitive::Quad { corner, edge1, edge2 } => ([corner, edge1, edge2], false),
                Primitive::Triangle(v) => (v, true),
                Primitive::Sphere { .. } | Primitive::Cylinder { .. } => unreachable!("AreaLight::new refuses them"),
            };
            (light, corners, triangle)
        };
        let first = self.light_index[0];
        if self.light_index[..self.len].iter().all(|&i| i == first) {
            let (light, corners, triangle) = data(first);
            self.triangle_light = M8::splat(triangle);
            self.light = corners.map(V8::splat);
            self.light_ng = V8::splat(light.ng);
            self.area = F8::splat(light.area);
            self.light_offset = F8::splat(light.offset);
            self.radiance = V8::splat(light.radiance);
        } else {
            for l in 0..self.len {
                let (light, corners, triangle) = data(self.light_index[l]);
                self.triangle_light.0[l] = M8::of(triangle);
                for (lanes, v) in self.light.iter_mut().zip(corners) {
                    lanes.set(l, v);
                }
                self.light_ng.set(l, light.ng);
                self.area.0[l] = light.area;
                self.light_offset.0[l] = light.offset;
                self.radiance.set(l, light.radiance);
            }
        }
    }
}

/// `Frame::to_local` for the frame (u, v, n).
#[inline(always)]
fn to_local([u, v, n]: [V8; 3], w: V8) -> V8 {
    V8 { x: w.dot(u), y: w.dot(v), z: w.dot(n) }
}

/// `Hit::spawn_origin`: `p` pushed off along `ng` by `offset` to the side `w` leaves by.
#[inline(always)]
fn spawn_origin(p: V8, ng: V8, offset: F8, w: V8) -> V8 {
    p + V8::select(ng.dot(w).lt(F8::splat(0.0)), -ng, ng) * offset
}

/// `integrator::power_heuristic`, lane by lane.
#[inline(always)]
fn power_heuristic(a: F8, b: F8) -> F8 {
    let r = b / a;
    let w = F8::splat(1.0) / (F8::splat(1.0) + r * r);
    F8::select(a.is_infinite(), F8::splat(1.0), F8::select(a.le(F8::splat(0.0)), F8::splat(0.0), w))
}

/// `sampling::sample_cosine_hemisphere`, lane by lane: the concentric map's two wedges as a
/// select.
#[inline(always)]
fn sample_cosine_hemisphere([ux, uy]: [F8; 2]) -> V8 {
    let (zero, one, two) = (F8::splat(0.0), F8::splat(1.0), F8::splat(2.0));
    let (ox, oy) = (two * ux - one, two * uy - one);
    let wide = ox.abs().gt(oy.abs());
    let (s, c) = sin_cos_quarter(F8::splat(FRAC_PI_4) * (F8::select(wide, oy, ox) / F8::select(wide, ox, oy)));
    let r = F8::select(wide, ox, oy);
    let centre = ox.eq(zero) & oy.eq(zero);
    let x = F8::select(centre, zero, r * F8::select(wide, c, s));
    let y = F8::select(centre, zero, r * F8::select(wide, s, c));
    let z = (one - (x * x + y * y)).max(zero).sqrt();
    V8 { x, y, z }
}
