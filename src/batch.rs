//! The interactions of eight paths at once, for the commonest hits: an untextured surface that
//! does not emit, lit by an area light or by none, of one BRDF kind a batch (`LaneBrdf`):
//! Lambert, or Ashikhmin–Shirley under its default strategy. The wave (`crate::wave`) gathers
//! such paths into a `Batch`'s lanes and takes every other interaction one path at a time
//! (`Path::interact`). Each lane does what `Path::interact` does, step for step and bit for
//! bit (`tests/render/wave.rs` compares the two): a triangle hit's point and normal (other
//! shapes' come from `Accel::hit`, path by path), the shading normal and frame (along the
//! shape's tangent for an anisotropic lobe), the light sample and its shadow ray, the BRDF's
//! value and density, the power heuristic, and the BRDF sample, as `F8` and `V8` lanes
//! (`crate::lanes`) with `select` where the scalar code branches.

#[cfg(target_arch = "x86_64")]
use crate::accel::Avx2;
use crate::accel::{Halves, Intersection};
use crate::brdf::{AshikhminShirley8, BrdfEval8, BrdfSample8, Material};
use crate::geometry::{OFFSET_SCALE, Primitive, Ray};
use crate::integrator::{Numbers, Path, Shadow};
use crate::lanes::{F8, M8, V8, WIDTH};
use crate::lights::Pick;
use crate::sampling::sample_cosine_hemisphere8;
use crate::scene::{Scene, Shape, TangentRule};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A BRDF kind's lanes: which materials they take, and the BRDF eight lanes at a time.
pub trait LaneBrdf: Default {
    /// Whether any material of the kind lays its frame along the surface's tangent.
    const ANISOTROPIC: bool;
    /// Whether these lanes take `material`'s interactions.
    fn takes(material: &Material) -> bool;
    /// Lane l's material, as the lane fills (`Batch::push`): for a kind of few numbers.
    fn push(&mut self, l: usize, material: &Material);
    /// Lane l's material `materials[index[l]]`, once a batch (`Batch::finish`), one
    /// material in every lane when all the lanes have it: for a kind of many numbers.
    fn fill(&mut self, materials: &[Material], index: &[u32]);
    /// Lane l's reflectance at normal incidence (`Material::reflectance`), its material
    /// `material`.
    fn albedo(&self, l: usize, material: &Material) -> Vec3;
    /// The lanes whose frame follows the tangent (none unless `ANISOTROPIC`).
    fn anisotropic(&self) -> M8;
    fn eval(&self, wo: V8, wi: V8) -> BrdfEval8;
    fn sample(&self, wo: V8, u: [F8; 2]) -> BrdfSample8;
}

/// Lambert's BRDF, Rd / π, a lane each: Rd taken as each lane fills, where a look-up of its
/// material once a batch took the Cornell box 0.7 % more instructions (docs/steps.md).
#[derive(Default)]
pub struct Lambert8 {
    rd: V8,
}

impl LaneBrdf for Lambert8 {
    const ANISOTROPIC: bool = false;

    fn takes(material: &Material) -> bool {
        matches!(material, Material::Lambert(_))
    }

    #[inline(always)]
    fn push(&mut self, l: usize, material: &Material) {
        if let Material::Lambert(m) = material {
            self.rd.set(l, m.rd());
        }
    }

    fn fill(&mut self, _: &[Material], _: &[u32]) {}

    fn albedo(&self, l: usize, _: &Material) -> Vec3 {
        self.rd.get(l)
    }

    fn anisotropic(&self) -> M8 {
        M8::splat(false)
    }

    /// `Lambert::eval`.
    #[inline(always)]
    fn eval(&self, wo: V8, wi: V8) -> BrdfEval8 {
        let zero = F8::splat(0.0);
        let reflects = !(wo.z.le(zero) | wi.z.le(zero));
        let pdf = F8::select(reflects, wi.z.max(zero) * F8::splat(FRAC_1_PI), zero);
        BrdfEval8 { f: V8::select(reflects, self.rd * F8::splat(FRAC_1_PI), V8::ZERO), pdf }
    }

    /// `Lambert::sample`.
    #[inline(always)]
    fn sample(&self, wo: V8, u: [F8; 2]) -> BrdfSample8 {
        let zero = F8::splat(0.0);
        let wi = sample_cosine_hemisphere8(u);
        let pdf = wi.z.max(zero) * F8::splat(FRAC_1_PI);
        BrdfSample8 { wi, f: self.rd * F8::splat(FRAC_1_PI), pdf, valid: !(wo.z.le(zero) | wi.z.le(zero)) }
    }
}

impl LaneBrdf for AshikhminShirley8 {
    const ANISOTROPIC: bool = true;

    fn takes(material: &Material) -> bool {
        matches!(material, Material::AshikhminShirley(m) if AshikhminShirley8::takes(m))
    }

    fn push(&mut self, _: usize, _: &Material) {}

    fn albedo(&self, _: usize, material: &Material) -> Vec3 {
        material.reflectance()
    }

    #[inline(always)]
    fn fill(&mut self, materials: &[Material], index: &[u32]) {
        let m = |i: u32| match &materials[i as usize] {
            Material::AshikhminShirley(m) => m,
            Material::Lambert(_) => unreachable!("AshikhminShirley8 takes Ashikhmin–Shirley only"),
        };
        match uniform(index) {
            Some(i) => *self = AshikhminShirley8::splat(m(i)),
            // Lanes past the batch's last repeat it.
            None => self.set_all(|l| m(index[l.min(index.len() - 1)])),
        }
    }

    #[inline(always)]
    fn anisotropic(&self) -> M8 {
        AshikhminShirley8::anisotropic(self)
    }

    #[inline(always)]
    fn eval(&self, wo: V8, wi: V8) -> BrdfEval8 {
        AshikhminShirley8::eval(self, wo, wi)
    }

    #[inline(always)]
    fn sample(&self, wo: V8, u: [F8; 2]) -> BrdfSample8 {
        AshikhminShirley8::sample(self, wo, u)
    }
}

/// A batch's `finish` out of line, compiled for the render loop's instruction set, which its
/// node test's type names (`accel::NodeTest`: `Avx2` is made only where the CPU has AVX2).
/// The wave takes its glossy batch this way: inlined into each instruction set's copy of the
/// render loop, as the Lambert batch is, it made the release build take 5.8 minutes where it
/// took 1.6; a call a batch of eight interactions costs no time that measures (docs/steps.md).
pub trait Finish: Copy {
    fn finish<B: LaneBrdf>(self, batch: &mut Batch<B>, scene: &Scene, depth: u32, round: &mut Round);
}

impl Finish for Halves {
    #[inline(never)]
    fn finish<B: LaneBrdf>(self, batch: &mut Batch<B>, scene: &Scene, depth: u32, round: &mut Round) {
        batch.finish(scene, depth, round);
    }
}

#[cfg(target_arch = "x86_64")]
impl Finish for Avx2 {
    #[inline(always)]
    fn finish<B: LaneBrdf>(self, batch: &mut Batch<B>, scene: &Scene, depth: u32, round: &mut Round) {
        #[target_feature(enable = "avx2")]
        fn avx2<B: LaneBrdf>(batch: &mut Batch<B>, scene: &Scene, depth: u32, round: &mut Round) {
            batch.finish(scene, depth, round);
        }
        // SAFETY: an `Avx2` exists only on a CPU with AVX2 (`Avx2::new`).
        unsafe { avx2(batch, scene, depth, round) }
    }
}

/// A wave's paths and the lists a round of their interactions fills (`crate::wave`): the
/// shadow rays asked for, with the path that asked, and the paths that go on.
#[derive(Default)]
pub struct Round {
    pub paths: Vec<Path>,
    pub shadows: Vec<(u32, Shadow)>,
    pub next: Vec<u32>,
}

/// The one index every entry of `index` holds, if they all hold one.
#[inline(always)]
fn uniform(index: &[u32]) -> Option<u32> {
    let first = *index.first()?;
    index.iter().all(|&i| i == first).then_some(first)
}

/// Up to `WIDTH` paths' interactions with materials of one kind `B`, gathered lane by lane
/// (`push`) and taken together (`finish`).
#[derive(Default)]
pub struct Batch<B> {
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
    /// Each lane's material and shape (`Scene::materials`, `Scene::shapes`): the BRDF's
    /// numbers and the tangent rule are filled from them by `finish`.
    material: [u32; WIDTH],
    shape: [u32; WIDTH],
    brdf: B,
    /// The tangent rule's vector (`TangentRule::Around`'s axis where `around`, `Along`'s
    /// direction elsewhere) and its rotation about the normal, where `rotated`: only for
    /// `B::ANISOTROPIC`.
    around: M8,
    tangent: V8,
    rotated: M8,
    rotation: [F8; 2],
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

impl<B: LaneBrdf> Batch<B> {
    pub fn is_full(&self) -> bool {
        self.len == WIDTH
    }

    /// Takes path `i`'s interaction with `isect` into the next lane if it is one these lanes
    /// do; false, and nothing taken, otherwise. Only for an interaction that draws numbers
    /// (`Numbers::drawn_at`): the last one only gathers emission.
    #[inline(always)]
    pub fn push(&mut self, scene: &Scene, i: u32, path: &Path, isect: &Intersection, u: Numbers) -> bool {
        let accel = &scene.accel;
        let shape_index = accel.group(isect);
        let shape = &scene.shapes[shape_index as usize];
        let material = &scene.materials[shape.material as usize];
        if !B::takes(material) || shape.maps.any() || scene.lights.light_of(isect.primitive).is_some() {
            return false;
        }
        // A tangent from texture coordinates goes path by path.
        if B::ANISOTROPIC && material.needs_tangent() && shape.tangent == TangentRule::Uv {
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
        (self.material[l], self.shape[l]) = (shape.material, shape_index);
        self.brdf.push(l, material);
        (self.brdf_u[0].0[l], self.brdf_u[1].0[l], self.roulette.0[l]) = (u.brdf.x, u.brdf.y, u.roulette);
        self.path[l] = i;
        self.len += 1;
        true
    }

    /// The lanes' interactions at `depth`, written back to their paths in `round` as
    /// `Path::interact` would: the shadow rays they ask for go to its `shadows`, and the
    /// paths that go on to its `next`. Leaves the lanes empty.
    #[inline(always)]
    pub fn finish(&mut self, scene: &Scene, depth: u32, round: &mut Round) {
        if self.len == 0 {
            return;
        }
        let (zero, one) = (F8::splat(0.0), F8::splat(1.0));
        self.fill_lights(scene);
        self.brdf.fill(&scene.materials, &self.material[..self.len]);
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
        let frame = self.frame(scene, ns);
        let [fu, fv, _] = frame;
        let wo = to_local(frame, -d);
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
        let e = self.brdf.eval(wo, wi_local);
        let shadowed = self.lit & !(cos_l.le(zero) | d2.eq(zero)) & wi.dot(ng).gt(zero) & !e.f.is_zero();
        let contribution =
            self.beta * e.f * self.radiance * (wi_local.z * power_heuristic(light_pdf, e.pdf) / light_pdf);
        let shadow_o = spawn_origin(p, hit_ng, offset, wi);
        let shadow_to = q - shadow_o;
        let length = shadow_to.length();
        let shadow_d = shadow_to / length;
        let shadow_tmax = length * F8::splat(1.0 - 1e-5) - self.light_offset;
        // The BRDF sample.
        let sampled = self.brdf.sample(wo, self.brdf_u);
        let wi_world = fu * sampled.wi.x + fv * sampled.wi.y + ns * sampled.wi.z;
        let goes_on = sampled.valid & !wi_world.dot(ng).le(zero);
        let beta = self.beta * (sampled.f * (sampled.wi.z / sampled.pdf));
        let origin = spawn_origin(p, hit_ng, offset, wi_world);
        let roulette = Numbers::roulette_at(&scene.settings, depth);
        for l in 0..std::mem::take(&mut self.len) {
            let i = self.path[l];
            let path = &mut round.paths[i as usize];
            let out = &mut path.out;
            out.rays += 1;
            if depth == 0 {
                let albedo = self.brdf.albedo(l, &scene.materials[self.material[l] as usize]);
                (out.albedo, out.normal, out.depth) = (albedo, ns.get(l), self.t.0[l]);
            }
            if shadowed.lane(l) {
                out.rays += 1;
                let ray = Ray { o: shadow_o.get(l), d: shadow_d.get(l), tmax: shadow_tmax.0[l] };
                let light = Some(scene.lights.area[self.light_index[l] as usize].primitive);
                round.shadows.push((i, Shadow { ray, contribution: contribution.get(l), light }));
            }
            if !goes_on.lane(l) {
                continue;
            }
            let mut beta = beta.get(l);
            (path.brdf_pdf, path.from) = (sampled.pdf.0[l], p.get(l));
            (path.o, path.d) = (origin.get(l), wi_world.get(l));
            if roulette {
                let q = beta.max_element().min(0.95);
                if self.roulette.0[l] >= q {
                    continue;
                }
                beta /= q;
            }
            path.beta = beta;
            round.next.push(i);
        }
    }

    /// The shading frame about `ns` (`Scene::shade`): `Frame::from_normal`, or where the
    /// lane's lobe is anisotropic `Frame::from_normal_tangent` along its shape's tangent rule.
    #[inline(always)]
    fn frame(&mut self, scene: &Scene, ns: V8) -> [V8; 3] {
        let around_normal = from_normal(ns);
        if !B::ANISOTROPIC {
            return around_normal;
        }
        let anisotropic = self.brdf.anisotropic();
        if !(0..self.len).any(|l| anisotropic.lane(l)) {
            return around_normal;
        }
        self.fill_tangents(scene);
        let tangent = V8::select(self.around, self.tangent.cross(ns), self.tangent);
        // `shading::rotate_about`.
        let [c, s] = self.rotation;
        let tangent = V8::select(self.rotated, tangent * c + ns.cross(tangent) * s, tangent);
        // `Frame::from_normal_tangent`: Gram–Schmidt, `try_normalize`, and any frame where
        // that fails.
        let along = tangent - ns * tangent.dot(ns);
        let rcp = F8::splat(1.0) / along.length();
        let u = along * rcp;
        let fits = rcp.is_finite() & rcp.gt(F8::splat(0.0)) & u.x.is_finite() & u.y.is_finite() & u.z.is_finite();
        let take = anisotropic & fits;
        let [fu, fv, _] = around_normal;
        [V8::select(take, u, fu), V8::select(take, ns.cross(u), fv), ns]
    }

    /// The lanes' tangent rules from their shapes (`push` takes a `TangentRule::Uv` shape
    /// only for an isotropic lobe, which no tangent orients).
    #[inline(always)]
    fn fill_tangents(&mut self, scene: &Scene) {
        let rule = |shape: &Shape| match shape.tangent {
            TangentRule::Around(axis) => (true, axis),
            TangentRule::Along(dir) => (false, dir),
            // Refused by `push` where the lobe needs its tangent: any vector serves elsewhere.
            TangentRule::Uv => (false, Vec3::ZERO),
        };
        for l in 0..self.len {
            let shape = &scene.shapes[self.shape[l] as usize];
            let (around, v) = rule(shape);
            self.around.0[l] = M8::of(around);
            self.tangent.set(l, v);
            self.rotated.0[l] = M8::of(shape.rotation != Vec2::X);
            (self.rotation[0].0[l], self.rotation[1].0[l]) = (shape.rotation.x, shape.rotation.y);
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
        if let Some(i) = uniform(&self.light_index[..self.len]) {
            let (light, corners, triangle) = data(i);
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

/// `Frame::from_normal(n)`.
#[inline(always)]
fn from_normal(n: V8) -> [V8; 3] {
    let one = F8::splat(1.0);
    let sign = n.z.sign();
    let fa = F8::splat(-1.0) / (sign + n.z);
    let fb = n.x * n.y * fa;
    let u = V8 { x: one + sign * n.x * n.x * fa, y: sign * fb, z: -sign * n.x };
    let v = V8 { x: fb, y: sign + n.y * n.y * fa, z: -n.y };
    [u, v, n]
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
