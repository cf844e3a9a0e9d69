//! The acceleration structure: three 8-wide BVHs, over the triangles and over the quads
//! (leaves of up to eight triangles or four quads, packed four to a packet of SIMD lanes that
//! is tested at once) and over the spheres and cylinders (leaves of up to four, tested one by
//! one; a few quads or triangles whose boxes overlap, as a room's walls do, share one leaf
//! when the surface area heuristic finds that cheaper). obvhs builds each as a binary BVH
//! (PLOC plus reinsertion); it is collapsed here into 8-wide nodes whose child boxes are
//! tested four at a time in SIMD, with the children visited nearest first. obvhs's own CWBVH was
//! the first choice and reached 0.26–0.40× Embree's incoherent ray rate (docs/runs/notebook-2026-12-14-to-17.md):
//! its 8-bit child boxes cost more to decode on a CPU than full-precision ones cost to load.
//!
//! Primitives are numbered in traversal order: triangles first, leaf by leaf and lane by
//! lane, then quads, then spheres and cylinders; the rest of the scene indexes its
//! per-primitive data by that number. Triangle packets hold vertex indices into the shared
//! positions the scene hands over (`Vertices`), and a hit reports them, so shading finds
//! per-vertex data without a per-triangle table of its own.

mod bvh8;
mod collapse;
mod packet;
mod quad4;
mod triangle4;
mod wide;

use crate::geometry::{self, Hit, Primitive};
use bvh8::{BoxRay, Bvh8, Leaf, leaf_code, leaf_range};
use glam::{Vec2, Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::PlocBuilder;
use packet::{Packed, PacketHit};
use quad4::Quad4;
use std::time::Instant;
use triangle4::Triangle4;
#[cfg(target_arch = "x86_64")]
pub use wide::Avx2;
pub use wide::{Halves, NodeTest};

/// Spheres and cylinders per leaf, tested one by one.
const SHAPE_LEAF_SIZE: usize = 4;

/// Whether a ray's origin and direction are finite. The box test's min and max pass a NaN as
/// their other operand, so a NaN ray would enter a node's empty slots (whose codes are not
/// leaves) instead of missing.
/// Both at once, in 16-byte vectors: six scalar tests were 1.4 % of the closed room's
/// instructions.
#[inline(always)]
fn finite(o: Vec3, d: Vec3) -> bool {
    (Vec3A::from(o).is_finite_mask() & Vec3A::from(d).is_finite_mask()).all()
}

/// The vertices of the triangles handed to `Accel::build`: the k-th triangle among the
/// primitives has the positions `positions[index[k][0..3]]`, shared with its neighbours.
#[derive(Clone, Debug, Default)]
pub struct Vertices {
    pub positions: Vec<Vec3>,
    pub index: Vec<[u32; 3]>,
}

impl Vertices {
    /// Each triangle among `primitives` with three vertices of its own.
    pub fn unshared(primitives: &[Primitive]) -> Self {
        let positions: Vec<Vec3> = primitives
            .iter()
            .filter_map(|p| if let Primitive::Triangle(v) = p { Some(*v) } else { None })
            .flatten()
            .collect();
        let index = (0..positions.len() as u32 / 3).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        Vertices { positions, index }
    }
}

pub struct Accel {
    triangles: Packed<Triangle4>,
    quads: Packed<Quad4>,
    /// Spheres and cylinders, one by one.
    shapes: Bvh8,
    analytic: Vec<Primitive>,
    analytic_group: Vec<u32>,
    /// Where the numbers of quads and of `analytic` start.
    quads_from: u32,
    analytic_from: u32,
    pub build_seconds: f64,
}

/// The closest hit: the primitive's number, the ray parameter, where the primitive is
/// stored and, for packed primitives, the surface coordinates the test found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intersection {
    pub primitive: u32,
    pub t: f32,
    slot: Slot,
    uv: Vec2,
}

impl Intersection {
    /// The surface coordinates the test found (`Hit::uv`); zero for spheres and cylinders,
    /// whose hits recompute theirs.
    #[inline(always)]
    pub fn uv(&self) -> Vec2 {
        self.uv
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    Triangle { packet: u32, lane: u8 },
    Quad { packet: u32, lane: u8 },
    Analytic(u32),
}

/// obvhs's PLOC build and reinsertion over `primitives`, one primitive a leaf.
///
/// PLOC orders the primitives along a Morton curve over a box that obvhs would stretch to the
/// unit cube axis by axis. Here the box is a cube (the primitives' bounds, grown to their
/// longest side), so that the curve's cells keep their shape: on a bunny standing on a ground
/// 10× its width, the stretched curve's cells were ten times finer in height than across, and
/// the bunny's tree took 24 % more packets and 34 % more nodes than without the ground.
fn build_bvh2(primitives: &[Primitive]) -> Bvh2 {
    use obvhs::Boundable;
    use obvhs::bvh2::node::Bvh2Node;
    let params = BvhBuildParams::medium_build();
    let mut builder = PlocBuilder::with_capacity(primitives.len());
    let mut bvh2 = Bvh2::zeroed(primitives.len());
    bvh2.reset_for_reuse(primitives.len(), Some((0..primitives.len() as u32).collect()));
    builder.current_nodes.clear();
    let mut bounds = Aabb::empty();
    for (i, p) in primitives.iter().enumerate() {
        let aabb = p.aabb();
        bounds = bounds.union(&aabb);
        builder.current_nodes.push(Bvh2Node::new(aabb, 1, i as u32));
    }
    let cube = Aabb::new(bounds.min, bounds.min + Vec3A::splat(bounds.diagonal().max_element()));
    // The search distance of `medium_build`'s `PlocSearchDistance::Medium`.
    builder.build_ploc_from_leaves::<14, false>(&mut bvh2, cube, params.sort_precision, params.search_depth_threshold);
    ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
    bvh2
}

/// What `Accel::build` makes: the structure, and for each primitive number its index in the
/// input (the order the rest of the scene numbers its per-primitive data in).
pub struct Built {
    pub accel: Accel,
    pub order: Vec<u32>,
}

/// How many 8-wide nodes the structure holds, and how many packets of triangles and quads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub nodes: usize,
    pub packets: usize,
}

impl Accel {
    /// Builds over `primitives`, each in group `groups[i]` (the scene's shape: what
    /// `group` answers for a hit, kept per packet for triangles), the triangles
    /// among them stored as `vertices` index them.
    pub fn build(primitives: &[Primitive], groups: &[u32], vertices: Vertices) -> Built {
        let start = Instant::now();
        let mut order = Vec::with_capacity(primitives.len());
        let of_kind = |is: fn(&Primitive) -> bool| -> Vec<u32> {
            (0..primitives.len() as u32).filter(|&i| is(&primitives[i as usize])).collect()
        };
        let index = of_kind(|p| matches!(p, Primitive::Triangle(_)));
        assert_eq!(index.len(), vertices.index.len(), "one vertex triple per triangle");
        let n = vertices.positions.len();
        assert!(vertices.index.iter().flatten().all(|&i| (i as usize) < n), "vertex indices within the positions");
        let mut triangles = Packed::build(primitives, groups, &index, &vertices.index, vertices.positions, &mut order);
        let quads_from = order.len() as u32;
        let (index, data): (Vec<u32>, Vec<[Vec3; 3]>) = (primitives.iter().enumerate())
            .filter_map(|(i, p)| {
                if let Primitive::Quad { corner, edge1, edge2 } = *p {
                    Some((i as u32, [corner, edge1, edge2]))
                } else {
                    None
                }
            })
            .unzip();
        let mut quads = Packed::build(primitives, groups, &index, &data, Vec::new(), &mut order);
        let analytic_from = order.len() as u32;
        let index = of_kind(|p| matches!(p, Primitive::Sphere { .. } | Primitive::Cylinder { .. }));
        let others: Vec<Primitive> = index.iter().map(|&i| primitives[i as usize]).collect();
        let mut analytic = Vec::with_capacity(others.len());
        let mut shapes = Bvh8::collapse(&build_bvh2(&others), SHAPE_LEAF_SIZE, 1.0, |leaf| {
            let first = analytic.len();
            analytic.extend(leaf.iter().map(|&i| others[i as usize]));
            order.extend(leaf.iter().map(|&i| index[i as usize]));
            leaf_code(first, leaf.len())
        });
        let analytic_group = order[analytic_from as usize..].iter().map(|&i| groups[i as usize]).collect();
        // Each kind's box, and the scene's as their union: one pass over the primitives.
        let box_of = |range: std::ops::Range<usize>| {
            let (lo, hi) = geometry::bounds_of(order[range].iter().map(|&i| primitives[i as usize]));
            Aabb::new(lo.into(), hi.into())
        };
        let kind_boxes = [
            box_of(0..quads_from as usize),
            box_of(quads_from as usize..analytic_from as usize),
            box_of(analytic_from as usize..order.len()),
        ];
        let scene_box = kind_boxes.iter().fold(Aabb::empty(), |a, b| a.union(b));
        triangles.bvh.guard_small_leaf(kind_boxes[0], scene_box);
        quads.bvh.guard_small_leaf(kind_boxes[1], scene_box);
        shapes.guard_small_leaf(kind_boxes[2], scene_box);
        let build_seconds = start.elapsed().as_secs_f64();
        let accel =
            Accel { triangles, quads, shapes, analytic, analytic_group, quads_from, analytic_from, build_seconds };
        Built { accel, order }
    }

    /// The nearest intersection along o + t·d with t in (0, tmax); none for a ray with a
    /// non-finite component.
    // Inlined into the path loop: called, it returned the intersection through memory in
    // 4-byte stores that the loop read back 8 and 16 bytes at a time, a stalled load
    // (integrator.rs says more; docs/steps.md has the measurement).
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        self.intersect_with(Halves, o, d, tmax)
    }

    /// `intersect`, with nodes tested by `wide`: the same answer by either test.
    #[inline(always)]
    pub fn intersect_with(&self, wide: impl NodeTest, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        if !finite(o, d) {
            return None;
        }
        let (r, ray) = (BoxRay::new(o, d), geometry::TestRay::new(o, d));
        let mut t = tmax;
        let (mut slot, mut uv) = (None, Vec2::ZERO);
        if let Some(PacketHit { packet, lane, uv: st }) = self.quads.intersect(wide, &r, &ray, &mut t) {
            (slot, uv) = (Some(Slot::Quad { packet, lane }), st);
        }
        let mut shapes = NearestShape { shapes: &self.analytic, ray: &ray, best: None };
        self.shapes.traverse(wide, &r, &mut t, &mut shapes);
        if let Some(i) = shapes.best {
            slot = Some(Slot::Analytic(i));
        }
        if let Some(PacketHit { packet, lane, uv: b }) = self.triangles.intersect(wide, &r, &ray, &mut t) {
            (slot, uv) = (Some(Slot::Triangle { packet, lane }), b);
        }
        let slot = slot?;
        let primitive = match slot {
            Slot::Triangle { packet, lane } => self.triangles.info[packet as usize].first + lane as u32,
            Slot::Quad { packet, lane } => self.quads.info[packet as usize].first + lane as u32,
            Slot::Analytic(i) => self.analytic_from + i,
        };
        Some(Intersection { primitive, t, slot, uv })
    }

    /// Whether anything lies along o + t·d for t in (0, tmax); stops at the first hit. Not for
    /// a ray with a non-finite component.
    // Inlined into the path loop, as `intersect` is (integrator.rs says why); left to LLVM, it
    // went out of line when the accelerator became a folder of modules.
    #[inline(always)]
    pub fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool {
        self.occluded_with(Halves, o, d, tmax, None)
    }

    /// `occluded`, with nodes tested by `wide`, for a ray that aims at the area light whose
    /// primitive is `light` (a light sample's shadow ray, `LightSample::light`), if any.
    #[inline(always)]
    pub fn occluded_with(&self, wide: impl NodeTest, o: Vec3, d: Vec3, tmax: f32, light: Option<u32>) -> bool {
        if !finite(o, d) {
            return false;
        }
        let (r, ray) = (BoxRay::new(o, d), geometry::TestRay::new(o, d));
        // A shadow ray stops short of the light it aims at (`LightSample::shadow_ray`), and a
        // quad meets a ray at most once, so a lone quad that is that light cannot shadow it:
        // its tree is not walked (a box test and a packet, which a shadow ray toward a scene's
        // one light quad entered every time).
        let aims_at_lone_quad = light.is_some() && light == self.lone_quad();
        if !aims_at_lone_quad && self.quads.occluded(wide, &r, &ray, tmax) {
            return true;
        }
        let mut shapes = AnyShape { shapes: &self.analytic, ray: &ray, hit: false };
        self.shapes.traverse(wide, &r, &mut { tmax }, &mut shapes);
        shapes.hit || self.triangles.occluded(wide, &r, &ray, tmax)
    }

    /// The quads' number when there is one quad, as where a scene's only quad is its light.
    #[inline(always)]
    fn lone_quad(&self) -> Option<u32> {
        (self.analytic_from - self.quads_from == 1).then_some(self.quads_from)
    }

    /// Where the ray o + t·d of `isect` landed: for packed primitives from the surface
    /// coordinates their test found, as `Primitive::hit` would recompute them.
    // Inlined into the path loop (integrator.rs says why).
    #[inline(always)]
    pub fn hit(&self, isect: &Intersection, o: Vec3, d: Vec3) -> Hit {
        match isect.slot {
            Slot::Triangle { packet, lane } => geometry::triangle_hit(
                self.triangles.packets[packet as usize].triangle(&self.triangles.positions, lane as usize),
                isect.uv,
            ),
            Slot::Quad { packet, lane } => self.quads.packets[packet as usize].hit(lane as usize, isect.uv),
            Slot::Analytic(i) => self.analytic[i as usize].hit(o, d, isect.t),
        }
    }

    /// The vertices of the triangle an intersection found, as `hit` reads them; none for
    /// other shapes.
    #[inline(always)]
    pub fn triangle(&self, isect: &Intersection) -> Option<[Vec3; 3]> {
        match isect.slot {
            Slot::Triangle { packet, lane } => {
                Some(self.triangles.packets[packet as usize].triangle(&self.triangles.positions, lane as usize))
            }
            _ => None,
        }
    }

    /// The vertex indices (into `Vertices::positions` as built) of the triangle an
    /// intersection found; none for other shapes.
    pub fn vertex_index(&self, isect: &Intersection) -> Option<[u32; 3]> {
        match isect.slot {
            Slot::Triangle { packet, lane } => {
                Some(self.triangles.packets[packet as usize].vertex_index(lane as usize))
            }
            _ => None,
        }
    }

    /// The group of the primitive an intersection found.
    #[inline(always)]
    pub fn group(&self, isect: &Intersection) -> u32 {
        match isect.slot {
            Slot::Triangle { packet, lane } => self.triangles.group(packet, lane),
            Slot::Quad { packet, lane } => self.quads.group(packet, lane),
            Slot::Analytic(i) => self.analytic_group[i as usize],
        }
    }

    /// Primitive number `id`.
    pub fn primitive(&self, id: u32) -> Primitive {
        if id >= self.analytic_from {
            self.analytic[(id - self.analytic_from) as usize]
        } else if id >= self.quads_from {
            self.quads.primitive(id)
        } else {
            self.triangles.primitive(id)
        }
    }

    /// The triangles' vertices: the shared positions and each triangle's indices, by number.
    pub fn vertices(&self) -> Vertices {
        let index = self.triangles.lanes(self.quads_from).map(|(packet, lane)| packet.vertex_index(lane)).collect();
        Vertices { positions: self.triangles.positions.clone(), index }
    }

    /// Every primitive, by number.
    pub fn primitives(&self) -> impl Iterator<Item = Primitive> + '_ {
        self.triangles
            .primitives(self.quads_from)
            .chain(self.quads.primitives(self.analytic_from))
            .chain(self.analytic.iter().copied())
    }

    pub fn primitive_count(&self) -> usize {
        self.analytic_from as usize + self.analytic.len()
    }

    /// How many 8-wide nodes and how many packets the structure holds.
    pub fn layout(&self) -> Layout {
        let nodes = self.triangles.bvh.nodes.len() + self.quads.bvh.nodes.len() + self.shapes.nodes.len();
        Layout { nodes, packets: self.triangles.packets.len() + self.quads.packets.len() }
    }

    /// Bytes held by the BVH nodes and the primitives.
    pub fn memory_bytes(&self) -> usize {
        self.triangles.memory_bytes()
            + self.quads.memory_bytes()
            + self.shapes.memory_bytes()
            + std::mem::size_of_val(self.analytic.as_slice())
            + std::mem::size_of_val(self.analytic_group.as_slice())
    }
}

/// A closest-hit traversal's leaf test over spheres and cylinders: the nearest so far.
struct NearestShape<'a> {
    shapes: &'a [Primitive],
    ray: &'a geometry::TestRay,
    best: Option<u32>,
}

impl Leaf for NearestShape<'_> {
    #[inline(always)]
    fn visit(&mut self, code: u32, t: &mut f32) -> bool {
        let (first, size) = leaf_range(code);
        for (k, p) in self.shapes[first..first + size].iter().enumerate() {
            let tp = p.intersect(self.ray, 0.0, *t);
            if tp < *t {
                *t = tp;
                self.best = Some((first + k) as u32);
            }
        }
        false
    }
}

/// A shadow ray's leaf test over spheres and cylinders.
struct AnyShape<'a> {
    shapes: &'a [Primitive],
    ray: &'a geometry::TestRay,
    hit: bool,
}

impl Leaf for AnyShape<'_> {
    #[inline(always)]
    fn visit(&mut self, code: u32, t: &mut f32) -> bool {
        let (first, size) = leaf_range(code);
        self.hit = self.shapes[first..first + size].iter().any(|p| p.intersect(self.ray, 0.0, *t) < *t);
        self.hit
    }
}

#[cfg(test)]
mod tests {
    use super::bvh8::{LEAF, STACK};
    use super::*;

    /// A shadow ray aimed at a scene's lone quad, its light, skips the quads' tree and gets
    /// every answer it got with the tree walked, shadowed or not, over random light samples
    /// (`Lights::sample`, `LightSample::shadow_ray`) among random occluding triangles; aimed
    /// at another light through the quad, the quad still shadows it, and where no quad is
    /// lone a ray aimed at no light meets them. (Broken on purpose, the tree skipped for a
    /// ray aimed at any light, or wherever the light and the lone quad are both none, this
    /// fails.)
    #[test]
    fn a_shadow_ray_skips_the_lone_quad_only_when_it_aims_at_it() {
        use crate::lights::{AreaLight, Lights};
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg32::seed_from_u64(25);
        let quad = Primitive::Quad { corner: Vec3::new(-1.0, 2.0, -1.0), edge1: Vec3::X * 2.0, edge2: Vec3::Z * 2.0 };
        let mut prims = vec![quad];
        for _ in 0..40 {
            let c = Vec3::new(rng.random_range(-2.0..2.0), rng.random_range(0.5..1.8), rng.random_range(-2.0..2.0));
            let mut v =
                || Vec3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3));
            prims.push(Primitive::Triangle([c + v(), c + v(), c + v()]));
        }
        // A light triangle above the quad, seen through it from below.
        prims.push(Primitive::Triangle([
            Vec3::new(-0.5, 3.0, -0.5),
            Vec3::new(0.5, 3.0, -0.5),
            Vec3::new(0.0, 3.0, 0.5),
        ]));
        let Built { accel, order } = Accel::build(&prims, &vec![0; prims.len()], Vertices::unshared(&prims));
        let number = |input: usize| order.iter().position(|&i| i as usize == input).unwrap() as u32;
        let lone = number(0);
        assert_eq!(accel.lone_quad(), Some(lone));
        let light = AreaLight::new(lone, accel.primitive(lone), Vec3::ONE).unwrap();
        let lights = Lights::new(vec![light], None, 10.0);
        let mut shadowed = [0; 2];
        for _ in 0..20_000 {
            let p = Vec3::new(rng.random_range(-3.0..3.0), 0.0, rng.random_range(-3.0..3.0));
            let hit = crate::geometry::Hit { p, ng: Vec3::Y, uv: Vec2::ZERO, offset: 1e-6 };
            let Some(ls) = lights.sample(p, Vec2::new(rng.random(), rng.random())) else { continue };
            assert_eq!(ls.light, Some(lone));
            let r = ls.shadow_ray(&hit);
            let walked = accel.occluded_with(Halves, r.o, r.d, r.tmax, None);
            assert_eq!(accel.occluded_with(Halves, r.o, r.d, r.tmax, ls.light), walked, "{r:?}");
            shadowed[walked as usize] += 1;
        }
        assert!(shadowed[0] > 1000 && shadowed[1] > 1000, "{shadowed:?}");
        let above = number(prims.len() - 1);
        let (o, q) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 3.0, -0.1));
        let d = (q - o).normalize();
        assert_eq!(accel.intersect(o, d, 2.9).map(|h| h.primitive), Some(lone), "the quad first on the way");
        assert!(accel.occluded_with(Halves, o, d, 2.9, Some(above)));
        // Two quads, so none is lone: a ray aimed at no light (an environment sample's) still
        // meets them.
        let two = [quad, Primitive::Quad { corner: Vec3::new(5.0, 0.0, 5.0), edge1: Vec3::X, edge2: Vec3::Z }];
        let Built { accel, .. } = Accel::build(&two, &[0, 0], Vertices::unshared(&two));
        assert_eq!(accel.lone_quad(), None);
        assert!(accel.occluded_with(Halves, o, Vec3::Y, f32::INFINITY, None));
    }

    #[test]
    fn finds_the_nearest_of_mixed_primitives_and_stops_shadow_rays() {
        let prims = [
            Primitive::Sphere { center: Vec3::new(0.0, 0.0, -5.0), radius: 1.0 },
            Primitive::Sphere { center: Vec3::new(0.0, 0.0, -10.0), radius: 1.0 },
            Primitive::Quad { corner: Vec3::new(-1.0, -1.0, -2.0), edge1: Vec3::X * 0.5, edge2: Vec3::Y * 0.5 },
            Primitive::Triangle([Vec3::new(2.0, 0.0, -3.0), Vec3::new(4.0, 0.0, -3.0), Vec3::new(3.0, 2.0, -3.0)]),
        ];
        let Built { accel, order } = Accel::build(&prims, &[0; 4], Vertices::unshared(&prims));
        let hit = accel.intersect(Vec3::ZERO, -Vec3::Z, f32::MAX).unwrap();
        assert_eq!(order[hit.primitive as usize], 0);
        assert!((hit.t - 4.0).abs() < 1e-5);
        let hit = accel.intersect(Vec3::new(3.0, 0.5, 0.0), -Vec3::Z, f32::MAX).unwrap();
        assert_eq!(order[hit.primitive as usize], 3);
        assert!(accel.occluded(Vec3::ZERO, -Vec3::Z, 4.5));
        assert!(!accel.occluded(Vec3::ZERO, -Vec3::Z, 3.5));
        assert!(accel.intersect(Vec3::ZERO, Vec3::Z, f32::MAX).is_none());
        // -0.0 components, along every axis.
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            let accel =
                Accel::build(&[Primitive::Sphere { center: -2.0 * axis, radius: 0.5 }], &[0], Vertices::default())
                    .accel;
            assert!(accel.intersect(Vec3::ZERO, -axis, f32::MAX).is_some(), "{}", -axis);
            assert!(accel.occluded(Vec3::ZERO, -axis, f32::MAX));
        }
    }

    /// The closed room's six walls (two triangles each) are leaves of the root, beside the
    /// two boxes inside: under four slots, two walls shared a child whose box was the whole
    /// room, which every ray from inside entered.
    #[test]
    fn a_room_s_walls_are_leaves_of_its_root() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench/cornell-closed.toml");
        let accel = crate::scene::Scene::load(&path, &Default::default()).unwrap().accel;
        let bvh = &accel.triangles.bvh;
        let root = &bvh.nodes[bvh.root as usize];
        let walls = root
            .slots()
            .filter(|&slot| {
                let flat = root.child_box(slot).diagonal().min_element() < 1e-4;
                root.child[slot] & LEAF != 0 && flat
            })
            .count();
        assert_eq!(walls, 6, "{root:?}");
    }

    /// A light quad above a mesh is a tree of one small leaf, tested only by rays that enter
    /// its box, and still found by those that aim at it; the Cornell box's quads, which are
    /// its whole scene, are tested at once. (Broken on purpose, the guard's box shrunk to
    /// its lower corner, the ray at the light misses it and this fails.)
    #[test]
    fn a_small_lone_leaf_is_behind_its_box_and_a_room_is_not() {
        let load = |name: &str| {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench").join(name);
            crate::scene::Scene::load(&path, &Default::default()).unwrap()
        };
        let scene = load("bunny-ground.toml");
        let accel = &scene.accel;
        assert!(accel.quads.bvh.guard.is_some(), "the light quad is guarded");
        // The light, as the scene placed it (about the camera), faces down.
        let Some(Primitive::Quad { corner, edge1, edge2 }) =
            accel.primitives().find(|p| matches!(p, Primitive::Quad { .. }))
        else {
            panic!("bunny-ground has a quad light")
        };
        let below = corner + 0.3 * edge1 + 0.6 * edge2 - 2.0 * Vec3::Y;
        let up = accel.intersect(below, Vec3::Y, f32::INFINITY).unwrap();
        assert!(matches!(up.slot, Slot::Quad { .. }) && (up.t - 2.0).abs() < 1e-5, "{up:?}");
        assert!(accel.occluded(below, Vec3::Y, 2.5));
        assert!(accel.intersect(below + 1.5 * edge1, Vec3::Y, f32::INFINITY).is_none(), "beside the light");
        assert!(load("cornell.toml").accel.quads.bvh.guard.is_none(), "the room is its scene");
    }

    /// A ground much wider than a mesh must not coarsen the mesh's tree: the bunny's packets
    /// and nodes alone (scenes/bench/bunny.toml, whose ground is a quad, in a tree of its
    /// own) and on a ground of two triangles ten times its width (bunny-ground.toml, one
    /// packet more) differ by a few. With PLOC's Morton curve stretched to the bounds axis by
    /// axis they were 1,533 against 1,905 packets and 673 against 901 nodes.
    #[test]
    fn a_wide_ground_leaves_the_bunny_s_tree_alone() {
        let layout = |name: &str| {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench").join(name);
            crate::scene::Scene::load(&path, &Default::default()).unwrap().accel.layout()
        };
        let (alone, grounded) = (layout("bunny.toml"), layout("bunny-ground.toml"));
        assert!(grounded.packets <= alone.packets + 1 + alone.packets / 50, "{alone:?} against {grounded:?}");
        assert!(grounded.nodes <= alone.nodes + alone.nodes / 50, "{alone:?} against {grounded:?}");
    }

    /// Brute force over `prims`: the nearest t in (0, tmax) and which primitive.
    fn nearest(prims: &[Primitive], o: Vec3, d: Vec3, tmax: f32) -> Option<(usize, f32)> {
        let ray = geometry::TestRay::new(o, d);
        prims
            .iter()
            .enumerate()
            .map(|(i, p)| (i, p.intersect(&ray, 0.0, tmax)))
            .filter(|&(_, t)| t < tmax)
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Random triangles in fans of up to four about a shared hub vertex (so that triangles
    /// share vertices and edges, as in a mesh), a ground quad, spheres and a cylinder.
    fn random_scene(rng: &mut rand_pcg::Pcg32, triangles: usize) -> (Vec<Primitive>, Vertices) {
        use rand::Rng;
        let mut v = || Vec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0;
        let mut vertices = Vertices::default();
        let mut prims = Vec::new();
        for k in 0..triangles {
            let positions = &mut vertices.positions;
            if k % 4 == 0 {
                let c = v() * 4.0;
                positions.extend([c + v() * 0.3, c + v() * 0.3]);
                vertices.index.push([positions.len() as u32 - 2, positions.len() as u32 - 1, positions.len() as u32]);
            } else {
                let &[hub, _, last] = vertices.index.last().expect("a fan's first triangle");
                vertices.index.push([hub, last, positions.len() as u32]);
            }
            let hub = positions[vertices.index.last().expect("pushed")[0] as usize];
            positions.push(hub + v() * 0.3);
            prims.push(Primitive::Triangle(vertices.index[k].map(|i| positions[i as usize])));
        }
        prims.push(Primitive::Quad {
            corner: Vec3::new(-5.0, -4.5, -5.0),
            edge1: Vec3::X * 10.0,
            edge2: Vec3::Z * 10.0,
        });
        // Small quads side by side, which share packets across groups.
        for k in 0..6 {
            let corner = Vec3::new(-3.0 + k as f32 * 0.7, 3.0, v().z);
            prims.push(Primitive::Quad { corner, edge1: Vec3::X * 0.6 + v() * 0.1, edge2: Vec3::Z * 0.6 + v() * 0.1 });
        }
        for _ in 0..6 {
            prims.push(Primitive::Sphere { center: v() * 4.0, radius: 0.5 });
        }
        prims.push(Primitive::Cylinder { base: v(), axis: Vec3::Y, height: 2.0, radius: 0.3 });
        (prims, vertices)
    }

    /// Against brute force over every primitive, on random rays through a random scene:
    /// the same nearest primitive at the same t (the packet test is the scalar test, lane by
    /// lane), and the same answer to every shadow query.
    #[test]
    fn closest_and_any_hit_match_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg32::seed_from_u64(7);
        for triangles in [0, 1, 3, 5, 17, 2000] {
            let (prims, vertices) = random_scene(&mut rng, triangles);
            // Three groups, interleaved, so that leaves span groups.
            let groups: Vec<u32> = (0..prims.len() as u32).map(|i| i % 3).collect();
            let Built { accel, order } = Accel::build(&prims, &groups, vertices.clone());
            assert_eq!(accel.primitive_count(), prims.len());
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert!(sorted.iter().enumerate().all(|(i, &j)| i as u32 == j), "order is a permutation");
            assert!(accel.primitives().zip(&order).all(|(p, &j)| p == prims[j as usize]), "numbering follows `order`");
            let rebuilt = accel.vertices();
            assert_eq!((&rebuilt.positions, rebuilt.index.len()), (&vertices.positions, triangles));
            assert!(
                rebuilt.index.iter().zip(&order).all(|(v, &j)| *v == vertices.index[j as usize]),
                "triangles keep their vertices"
            );
            let (mut hits, mut blocked) = (0, 0);
            for _ in 0..4000 {
                let o = Vec3::new(rng.random(), rng.random(), rng.random()) * 12.0 - 6.0;
                let d = (Vec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0).normalize();
                let tmax = if rng.random::<f32>() < 0.5 { f32::INFINITY } else { rng.random::<f32>() * 8.0 };
                let expected = nearest(&prims, o, d, tmax);
                let got = accel.intersect(o, d, tmax);
                assert_eq!(got.map(|h| (order[h.primitive as usize] as usize, h.t)), expected, "{o} {d} {tmax}");
                if let Some(h) = got {
                    let p = prims[order[h.primitive as usize] as usize];
                    assert_eq!(accel.primitive(h.primitive), p);
                    assert_eq!(accel.group(&h), groups[order[h.primitive as usize] as usize]);
                    assert_eq!(accel.hit(&h, o, d), p.hit(o, d, h.t), "the packet's uv is the scalar test's");
                    let j = order[h.primitive as usize] as usize;
                    assert_eq!(accel.vertex_index(&h), (j < triangles).then(|| vertices.index[j]));
                    hits += 1;
                }
                let shadow = accel.occluded(o, d, tmax);
                assert_eq!(shadow, expected.is_some(), "{o} {d} {tmax}");
                blocked += shadow as u32;
            }
            assert!(hits > 400 && blocked == hits, "{triangles} triangles: {hits} hits");
        }
    }

    /// A room of large triangles, each wall eight of them (a 2 × 2 grid of squares), more than
    /// one leaf holds: each packet holds triangles of one wall. Before the merge test applied
    /// to triangles, leaves took opposite walls together, as large as the room, and every ray
    /// tested them (the closed Cornell box of OBJ walls: 7.9 of its 12 packets a ray).
    #[test]
    fn a_room_of_large_triangles_keeps_each_wall_to_its_own_packets() {
        let mut prims = Vec::new();
        for axis in 0..3 {
            let (u, v) = (Vec3::AXES[(axis + 1) % 3], Vec3::AXES[(axis + 2) % 3]);
            for side in [-1.0f32, 1.0] {
                for (i, j) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                    let c = Vec3::AXES[axis] * side - u - v + u * i + v * j;
                    let [a, b, d, e] = [c, c + u, c + u + v, c + v];
                    prims.extend([Primitive::Triangle([a, b, d]), Primitive::Triangle([a, d, e])]);
                }
            }
        }
        let Built { accel, .. } = Accel::build(&prims, &vec![0; prims.len()], Vertices::unshared(&prims));
        let wall = |[a, b, c]: [Vec3; 3]| {
            let centre = (a + b + c) / 3.0;
            let axis = (0..3).max_by(|&i, &j| centre[i].abs().total_cmp(&centre[j].abs())).unwrap();
            (axis, centre[axis] > 0.0)
        };
        let t = &accel.triangles;
        for packet in &t.packets {
            // Unused lanes repeat the last triangle, so all four lanes are real ones.
            let packet: Vec<_> = (0..4).map(|lane| wall(packet.triangle(&t.positions, lane))).collect();
            assert!(packet.iter().all(|w| *w == packet[0]), "a packet spans walls: {packet:?}");
        }
    }

    /// Quads whose boxes overlap (a closed box's walls, seen from inside) go in one leaf, the
    /// surface area heuristic's choice, and quads far apart under a tree; both answer as brute
    /// force does.
    #[test]
    fn overlapping_quads_share_one_leaf_and_scattered_ones_a_tree() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg32::seed_from_u64(3);
        // Twelve walls (each of the six faces in two halves) and a box of four sides inside.
        let mut walls = Vec::new();
        for axis in 0..3 {
            let (u, v) = (Vec3::AXES[(axis + 1) % 3], Vec3::AXES[(axis + 2) % 3]);
            for side in [-1.0f32, 1.0] {
                for half in [0.0f32, 1.0] {
                    let corner = Vec3::AXES[axis] * side - u - v + v * half;
                    walls.push(Primitive::Quad { corner, edge1: u * 2.0, edge2: v });
                }
            }
        }
        for k in 0..4 {
            let (e1, e2) = (Vec3::Y * 0.6, if k % 2 == 0 { Vec3::X * 0.4 } else { Vec3::Z * 0.4 });
            let corner = Vec3::new(-0.2, -1.0, -0.2) + if k < 2 { Vec3::ZERO } else { Vec3::new(0.4, 0.0, 0.4) - e2 };
            walls.push(Primitive::Quad { corner, edge1: e1, edge2: e2 });
        }
        let scattered: Vec<Primitive> = (0..16)
            .map(|k| Primitive::Quad {
                corner: Vec3::new((k % 4) as f32 * 10.0, 0.0, (k / 4) as f32 * 10.0),
                edge1: Vec3::X,
                edge2: Vec3::Z,
            })
            .collect();
        for (prims, one_leaf) in [(walls, true), (scattered, false)] {
            // Three groups, interleaved: quads of different groups share packets.
            let groups: Vec<u32> = (0..prims.len() as u32).map(|i| i % 3).collect();
            let Built { accel, order } = Accel::build(&prims, &groups, Vertices::default());
            assert_eq!(accel.quads.bvh.root & LEAF != 0, one_leaf, "root {:x}", accel.quads.bvh.root);
            if one_leaf {
                assert_eq!(accel.quads.packets.len(), prims.len().div_ceil(4), "the walls fill their packets");
            }
            let mut hits = 0;
            for _ in 0..4000 {
                let [a, b, c] =
                    std::array::from_fn(|_| Vec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0);
                let (o, d) = if one_leaf {
                    (a * 0.9, b.normalize())
                } else {
                    // From above toward near one of the quads, which a quarter of these rays hit.
                    let k = rng.random_range(0..16);
                    let at = Vec3::new((k % 4) as f32 * 10.0 + c.x + 0.5, 0.0, (k / 4) as f32 * 10.0 + c.z + 0.5);
                    let o = at + Vec3::new(0.0, 3.0, 0.0) + a;
                    (o, (at - o).normalize())
                };
                let expected = nearest(&prims, o, d, f32::INFINITY);
                assert_eq!(
                    accel.intersect(o, d, f32::INFINITY).map(|h| (order[h.primitive as usize] as usize, h.t)),
                    expected,
                    "{o} {d}"
                );
                assert_eq!(accel.occluded(o, d, f32::INFINITY), expected.is_some(), "{o} {d}");
                hits += expected.is_some() as u32;
            }
            assert!(hits > 400, "{hits} hits");
        }
    }

    /// A ray with a NaN or infinite component hits nothing, in every kind of primitive. (NaN
    /// passes the box tests' min/max as the other operand, so such a ray used to enter a
    /// node's empty slots and index past the packets.)
    #[test]
    fn non_finite_rays_hit_nothing() {
        use rand::SeedableRng;
        let (prims, vertices) = random_scene(&mut rand_pcg::Pcg32::seed_from_u64(11), 200);
        let accel = Accel::build(&prims, &vec![0; prims.len()], vertices).accel;
        let o = Vec3::new(0.1, 0.2, -7.0);
        assert!(accel.intersect(o, Vec3::Z, f32::INFINITY).is_some(), "the finite ray hits");
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            for axis in 0..3 {
                let (mut o_bad, mut d_bad) = (o, Vec3::Z);
                o_bad[axis] = bad;
                d_bad[axis] = bad;
                for (o, d) in [(o_bad, Vec3::Z), (o, d_bad)] {
                    assert!(accel.intersect(o, d, f32::INFINITY).is_none(), "{o} {d}");
                    assert!(!accel.occluded(o, d, f32::INFINITY), "{o} {d}");
                }
            }
        }
    }

    /// Nested triangles, each 1.0012× the last, build a tree far deeper than the fixed traversal
    /// stack; traversal then takes a heap stack and stays exact.
    #[test]
    fn deep_trees_traverse_with_a_heap_stack() {
        use rand::{Rng, SeedableRng};
        let prims: Vec<Primitive> = (0..10000)
            .map(|k| {
                let (s, z) = (1.0012f32.powi(k - 5000), k as f32 * 0.0006);
                Primitive::Triangle([Vec3::new(-s, -s, z), Vec3::new(s, -s, z), Vec3::new(0.0, s, z)])
            })
            .collect();
        let Built { accel, order } = Accel::build(&prims, &vec![0; prims.len()], Vertices::unshared(&prims));
        assert!(accel.triangles.bvh.stack_needed > STACK, "stack needed: {}", accel.triangles.bvh.stack_needed);
        let mut rng = rand_pcg::Pcg32::seed_from_u64(3);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = Vec3::new(rng.random::<f32>() - 0.5, rng.random::<f32>() - 0.5, rng.random::<f32>() * 6.0 - 1.0)
                * Vec3::new(4.0, 4.0, 1.0);
            let d = (Vec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0).normalize();
            let expected = nearest(&prims, o, d, f32::INFINITY);
            assert_eq!(
                accel.intersect(o, d, f32::INFINITY).map(|h| (order[h.primitive as usize] as usize, h.t)),
                expected
            );
            assert_eq!(accel.occluded(o, d, f32::INFINITY), expected.is_some());
            hits += expected.is_some() as u32;
        }
        assert!(hits > 500, "{hits}");
    }
}
