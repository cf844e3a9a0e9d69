//! The acceleration structure: three 4-wide BVHs, over the triangles and over the quads
//! (leaves of up to eight triangles or four quads, packed four to a packet of SIMD lanes that
//! is tested at once) and over the spheres and cylinders (leaves of up to four, tested one by
//! one; a few quads or triangles whose boxes overlap, as a room's walls do, share one leaf
//! when the surface area heuristic finds that cheaper). obvhs builds each as a binary BVH
//! (PLOC plus reinsertion); it is collapsed here into 4-wide nodes whose child boxes are
//! tested in one SIMD step, with the children visited nearest first. obvhs's own CWBVH was
//! the first choice and reached 0.26–0.40× Embree's incoherent ray rate (docs/performance.md):
//! its 8-bit child boxes cost more to decode on a CPU than full-precision ones cost to load.
//!
//! Primitives are numbered in traversal order: triangles first, leaf by leaf and lane by
//! lane, then quads, then spheres and cylinders; the rest of the scene indexes its
//! per-primitive data by that number. Triangle packets hold vertex indices into the shared
//! positions the scene hands over (`Vertices`), and a hit reports them, so shading finds
//! per-vertex data without a per-triangle table of its own.

use crate::geometry::{self, Hit, Primitive, Quad4, Triangle4};
use glam::{Vec2, Vec3, Vec3A, Vec4};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::PlocBuilder;
use std::mem::MaybeUninit;
use std::time::Instant;

/// Spheres and cylinders per leaf, tested one by one.
const SHAPE_LEAF_SIZE: usize = 4;
/// Packets or shapes a leaf may reference: all its size field (bits 28–30, the size less
/// one) can hold.
const LEAF_MAX: usize = 8;
/// A child reference with this bit set is a leaf; bits 28–30 hold how many packets (triangles,
/// quads) or shapes (spheres, cylinders) it has, less one, and the low 28 the first.
const LEAF: u32 = 1 << 31;
const EMPTY: u32 = u32::MAX;
/// Traversal keeps this many deferred children on its stack without allocating; a BVH deep
/// enough to need more (possible only for pathological inputs) traverses with a heap stack.
const STACK: usize = 96;

/// Four child boxes, structure of arrays: `bounds[0..3]` the lower x, y, z and `bounds[3..6]`
/// the upper, one child per lane; empty slots have lower +∞ and upper −∞ and are never hit.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    bounds: [Vec4; 6],
    child: [u32; 4],
}

/// A 4-wide BVH; what its leaves hold is the owner's business.
#[derive(Debug)]
struct Bvh4 {
    nodes: Vec<Node>,
    root: u32,
    /// Stack entries traversal may need: 3 per level below the root.
    stack_needed: usize,
}

/// A ray prepared for box tests: reciprocal direction (finite, so 0·∞ never makes a NaN) and,
/// per axis, which of the node's bound arrays is met first.
struct BoxRay {
    o: [Vec4; 3],
    inv: [Vec4; 3],
    near: [usize; 3],
    far: [usize; 3],
}

impl BoxRay {
    fn new(o: Vec3, d: Vec3) -> Self {
        // One vector division for the three, each lane as the scalar one would round it.
        let d = Vec3A::from(d);
        let r = Vec3A::ONE / d;
        let inv = Vec3A::select(r.is_finite_mask(), r, Vec3A::splat(f32::MAX).copysign(d));
        // The sign bits pick lower or upper bounds per axis, without a branch or a modulo.
        let negative = inv.cmplt(Vec3A::ZERO).bitmask() as usize;
        let (ux, uy, uz) = (3 * (negative & 1), 3 * (negative >> 1 & 1), 3 * (negative >> 2 & 1));
        let (near, far) = ([ux, 1 + uy, 2 + uz], [3 - ux, 4 - uy, 5 - uz]);
        BoxRay { o: o.to_array().map(Vec4::splat), inv: inv.to_array().map(Vec4::splat), near, far }
    }
}

/// Slack on the far distance so that rounding in the slab test never culls a box the ray
/// touches (pbrt-v4's 1 + 2γ₃).
const FAR_SLACK: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl Node {
    /// The slots that hold a child.
    fn slots(&self) -> impl Iterator<Item = usize> + '_ {
        (0..4).filter(|&slot| self.child[slot] != EMPTY)
    }

    /// Slot `slot`'s box.
    fn child_box(&self, slot: usize) -> Aabb {
        let corner =
            |from: usize| Vec3A::new(self.bounds[from][slot], self.bounds[from + 1][slot], self.bounds[from + 2][slot]);
        Aabb::new(corner(0), corner(3))
    }

    /// Which children the ray's (0, tmax) overlaps (a 4-bit mask) and where it enters each.
    #[inline(always)]
    fn intersect(&self, r: &BoxRay, tmax: f32) -> (u32, Vec4) {
        let slab = |axis: usize| {
            let near = (self.bounds[r.near[axis]] - r.o[axis]) * r.inv[axis];
            let far = (self.bounds[r.far[axis]] - r.o[axis]) * r.inv[axis];
            (near, far)
        };
        let (x, y, z) = (slab(0), slab(1), slab(2));
        let t_enter = x.0.max(y.0).max(z.0).max(Vec4::ZERO);
        let t_exit = x.1.min(y.1).min(z.1).min(Vec4::splat(tmax)) * FAR_SLACK;
        (t_enter.cmple(t_exit).bitmask(), t_enter)
    }
}

impl Bvh4 {
    fn empty() -> Self {
        Bvh4 { nodes: Vec::new(), root: EMPTY, stack_needed: 0 }
    }

    /// Collapses a binary BVH with one primitive per leaf: every subtree of at most
    /// `leaf_size` primitives becomes a leaf (siblings sharing one where they fit and
    /// `merge_area` allows: see `Packet::MERGE_AREA`),
    /// made by `leaf` from the primitive indices; every other node takes the children of its
    /// larger children while they fit in four slots.
    fn collapse(bvh2: &Bvh2, leaf_size: usize, merge_area: f32, mut leaf: impl FnMut(&[u32]) -> u32) -> Self {
        let nodes2 = &bvh2.nodes;
        if nodes2.is_empty() {
            return Self::empty();
        }
        let children = |i: usize| [nodes2[i].first_index as usize, nodes2[i].first_index as usize + 1];
        // Primitives under each node, from a preorder walked backwards.
        let mut preorder = Vec::with_capacity(nodes2.len());
        let mut todo = vec![0usize];
        while let Some(i) = todo.pop() {
            preorder.push(i);
            if !nodes2[i].is_leaf() {
                todo.extend(children(i));
            }
        }
        let mut count = vec![0u32; nodes2.len()];
        for &i in preorder.iter().rev() {
            count[i] =
                if nodes2[i].is_leaf() { nodes2[i].prim_count } else { children(i).iter().map(|&c| count[c]).sum() };
        }
        let mut gathered = Vec::with_capacity(leaf_size);
        let mut make_leaf = |group: &[usize], leaf: &mut dyn FnMut(&[u32]) -> u32| {
            gathered.clear();
            let mut todo = group.to_vec();
            todo.reverse();
            while let Some(j) = todo.pop() {
                let n = &nodes2[j];
                if n.is_leaf() {
                    let first = n.first_index as usize;
                    gathered.extend_from_slice(&bvh2.primitive_indices[first..first + n.prim_count as usize]);
                } else {
                    todo.extend(children(j).into_iter().rev());
                }
            }
            leaf(&gathered)
        };
        if count[0] as usize <= leaf_size {
            return Bvh4 { nodes: Vec::new(), root: make_leaf(&[0], &mut leaf), stack_needed: 0 };
        }
        // Small subtrees side by side share a leaf (first fit, largest first) when the union's
        // area is at most `merge_area` times the sum of theirs.
        let pack = |small: &[usize]| {
            let mut sorted = small.to_vec();
            sorted.sort_by_key(|&k| std::cmp::Reverse(count[k]));
            let mut bins: Vec<(u32, Aabb, Vec<usize>)> = Vec::new();
            for k in sorted {
                let aabb = *nodes2[k].aabb();
                let fits = |(n, bin, _): &&mut (u32, Aabb, Vec<usize>)| {
                    (*n + count[k]) as usize <= leaf_size
                        && bin.union(&aabb).half_area() <= merge_area * (bin.half_area() + aabb.half_area())
                };
                match bins.iter_mut().find(|b| fits(b)) {
                    Some((n, bin, group)) => {
                        *n += count[k];
                        *bin = bin.union(&aabb);
                        group.push(k);
                    }
                    None => bins.push((count[k], aabb, vec![k])),
                }
            }
            bins.into_iter().map(|(_, _, group)| group).collect::<Vec<_>>()
        };
        let mut nodes = Vec::with_capacity(nodes2.len() / 3);
        let mut depth_max = 0;
        // (binary node, its 4-wide node's parent and slot, depth)
        let mut todo = vec![(0usize, usize::MAX, 0usize, 1usize)];
        while let Some((i, parent, slot, depth)) = todo.pop() {
            let index = nodes.len();
            if parent != usize::MAX {
                let p: &mut Node = &mut nodes[parent];
                p.child[slot] = index as u32;
            }
            depth_max = depth_max.max(depth);
            // Open subtrees too big for a leaf, largest area first, while the children still
            // fit in four slots (skipping those whose opening would not).
            let (mut big, mut small): (Vec<usize>, Vec<usize>) =
                children(i).into_iter().partition(|&k| count[k] as usize > leaf_size);
            let mut leaves = pack(&small);
            let mut tried = Vec::new();
            loop {
                let candidate = (0..big.len())
                    .filter(|&a| !tried.contains(&big[a]))
                    .max_by(|&a, &b| nodes2[big[a]].aabb().half_area().total_cmp(&nodes2[big[b]].aabb().half_area()));
                let Some(at) = candidate else { break };
                let mut big2 = big.clone();
                let k = big2.swap_remove(at);
                let mut small2 = small.clone();
                for c in children(k) {
                    if count[c] as usize > leaf_size { big2.push(c) } else { small2.push(c) }
                }
                let leaves2 = pack(&small2);
                if big2.len() + leaves2.len() > 4 {
                    tried.push(k);
                    continue;
                }
                (big, small, leaves) = (big2, small2, leaves2);
            }
            let mut node = Node {
                bounds: [
                    Vec4::INFINITY,
                    Vec4::INFINITY,
                    Vec4::INFINITY,
                    Vec4::NEG_INFINITY,
                    Vec4::NEG_INFINITY,
                    Vec4::NEG_INFINITY,
                ],
                child: [EMPTY; 4],
            };
            let groups = big.iter().map(std::slice::from_ref).chain(leaves.iter().map(Vec::as_slice));
            for (slot, group) in groups.enumerate() {
                for &k in group {
                    let aabb = nodes2[k].aabb();
                    for axis in 0..3 {
                        node.bounds[axis][slot] = node.bounds[axis][slot].min(aabb.min[axis]);
                        node.bounds[axis + 3][slot] = node.bounds[axis + 3][slot].max(aabb.max[axis]);
                    }
                }
                if slot < big.len() {
                    todo.push((group[0], index, slot, depth + 1));
                } else {
                    node.child[slot] = make_leaf(group, &mut leaf);
                }
            }
            // Children still to build link themselves in when they are popped.
            nodes.push(node);
        }
        Bvh4 { nodes, root: 0, stack_needed: 3 * depth_max + 1 }
    }

    /// Walks the nodes `r` enters within its (0, tmax), nearest child first, handing each
    /// leaf to `leaf`, which may shorten `tmax` (a closer hit) and returns true to stop.
    #[inline(always)]
    fn traverse(&self, r: &BoxRay, tmax: &mut f32, mut leaf: impl FnMut(u32, &mut f32) -> bool) {
        if self.root == EMPTY {
            return;
        }
        // Entries are written before they are read (`top` counts them), so the stack need not
        // be cleared: zeroing it cost ~1 % of a render.
        let mut fixed = [MaybeUninit::<(u32, f32)>::uninit(); STACK];
        let mut heap;
        let stack: &mut [MaybeUninit<(u32, f32)>] = if self.stack_needed <= STACK {
            &mut fixed
        } else {
            heap = heap_stack(self.stack_needed);
            &mut heap
        };
        let mut top = 0;
        let mut current = self.root;
        loop {
            if current & LEAF != 0 {
                if leaf(current, tmax) {
                    return;
                }
            } else {
                let node = &self.nodes[current as usize];
                let (mut mask, t_enter) = node.intersect(r, *tmax);
                if mask != 0 {
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        current = node.child[first];
                        continue;
                    }
                    // Two or more: push them farthest first, keep the nearest.
                    let mut hits = [(0u32, 0f32); 4];
                    hits[0] = (node.child[first], t_enter[first]);
                    let mut n = 1;
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        let mut at = n;
                        while at > 0 && hits[at - 1].1 < t_enter[i] {
                            hits[at] = hits[at - 1];
                            at -= 1;
                        }
                        hits[at] = (node.child[i], t_enter[i]);
                        n += 1;
                    }
                    for &entry in &hits[..n - 1] {
                        stack[top] = MaybeUninit::new(entry);
                        top += 1;
                    }
                    current = hits[n - 1].0;
                    continue;
                }
            }
            // Pop the nearest deferred child the ray can still reach.
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // SAFETY: entries below `top` were written by the pushes above.
                let (child, t) = unsafe { stack[top].assume_init() };
                if t <= *tmax {
                    current = child;
                    break;
                }
            }
        }
    }

    /// The surface area heuristic's cost of a ray that enters the root's box, in tests: one
    /// per node and one per packet or shape of a leaf, each weighted by the odds that the ray
    /// enters its box (the box's area over the root's).
    fn sah_cost(&self) -> f32 {
        if self.root == EMPTY {
            return 0.0;
        }
        if self.root & LEAF != 0 {
            return leaf_range(self.root).1 as f32;
        }
        let root = &self.nodes[self.root as usize];
        let root_box = root.slots().map(|slot| root.child_box(slot)).fold(Aabb::empty(), |a, b| a.union(&b));
        let root_area = root_box.half_area().max(f32::MIN_POSITIVE);
        let (mut cost, mut todo) = (0.0, vec![(self.root, 1.0f32)]);
        while let Some((i, odds)) = todo.pop() {
            cost += odds;
            let node = &self.nodes[i as usize];
            for slot in node.slots() {
                let odds = (node.child_box(slot).half_area() / root_area).min(1.0);
                match node.child[slot] {
                    code if code & LEAF != 0 => cost += odds * leaf_range(code).1 as f32,
                    child => todo.push((child, odds)),
                }
            }
        }
        cost
    }

    fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice())
    }
}

/// A traversal stack of `n` entries for a tree deeper than the fixed one holds; out of line, so
/// that the common path does not carry a vector's set-up and drop (0.5 % of a bunny render's
/// instructions).
#[cold]
#[inline(never)]
fn heap_stack(n: usize) -> Vec<MaybeUninit<(u32, f32)>> {
    vec![MaybeUninit::uninit(); n]
}

/// Whether a ray's origin and direction are finite. The box test's min and max pass a NaN as
/// their other operand, so a NaN ray would enter a node's empty slots (whose codes are not
/// leaves) instead of missing.
#[inline(always)]
fn finite(o: Vec3, d: Vec3) -> bool {
    o.is_finite() && d.is_finite()
}

/// A leaf reference's first packet or shape and its size.
#[inline(always)]
fn leaf_range(code: u32) -> (usize, usize) {
    ((code & 0x0fff_ffff) as usize, ((code >> 28) & (LEAF_MAX as u32 - 1)) as usize + 1)
}

fn leaf_code(first: usize, size: usize) -> u32 {
    // Below 2^28 - 1, so that no leaf of 8 reads as `EMPTY`.
    debug_assert!(first < (1 << 28) - 1 && (1..=LEAF_MAX).contains(&size));
    LEAF | ((size as u32 - 1) << 28) | first as u32
}

/// A kind of primitive tested four at a time. `positions` are the shared vertex positions
/// that triangle packets index (quads keep their own data and ignore them).
trait Packet: Sized {
    /// Primitives a leaf holds at most, in packets of four.
    const LEAF_SIZE: usize;
    /// Sibling leaves share a packet when the union of their boxes has at most this times the
    /// sum of their areas. 1 is the surface area heuristic's own criterion (a ray meets a box
    /// with odds in proportion to its area, and a packet costs the same for one lane as for
    /// four); more trades rays for fuller packets.
    const MERGE_AREA: f32;
    /// Whether one packet may hold primitives of different groups, each primitive then
    /// keeping its own (4 bytes each); otherwise a packet holds one group's and records it.
    const MIXES_GROUPS: bool;
    /// What one lane is packed from.
    type Lane: Copy;
    /// What the test needs of a ray beyond its origin and direction, made when the ray first
    /// reaches a leaf: most rays of a scene miss most of its kinds of primitive.
    type Prepared;
    fn pack(lanes: &[Self::Lane]) -> Self;
    fn unpack(&self, positions: &[Vec3], lane: usize) -> Primitive;
    fn prepare(ray: &geometry::Ray) -> Self::Prepared;
    /// The nearest lane hit, its t and its surface coordinates (`Hit::uv`). Unused lanes
    /// repeat the last primitive, so they are never nearer than it and need no mask.
    fn intersect(
        &self,
        positions: &[Vec3],
        ray: &geometry::Ray,
        prepared: &Self::Prepared,
        tmax: f32,
    ) -> Option<(usize, f32, Vec2)>;
}

/// Mesh triangles merge whatever the areas: neighbours in a mesh are small beside the mesh,
/// and merging by the heuristic alone measured no faster on the bunny and the 2M mesh while
/// costing 2–4 bytes a triangle (fuller packets: 84 % against 79 %).
impl Packet for Triangle4 {
    /// Two packets: against one, 17–19 % fewer bytes a triangle (fewer nodes) at the same
    /// speed (docs/performance.md).
    const LEAF_SIZE: usize = 8;
    const MERGE_AREA: f32 = f32::INFINITY;
    /// A mesh is one group, so its packets almost never span two: a group per packet is about
    /// 1 byte a triangle instead of 4.
    const MIXES_GROUPS: bool = false;
    /// The triangle's vertex indices.
    type Lane = [u32; 3];
    type Prepared = geometry::Shear;
    fn pack(lanes: &[[u32; 3]]) -> Self {
        Triangle4::new(lanes)
    }
    fn unpack(&self, positions: &[Vec3], lane: usize) -> Primitive {
        Primitive::Triangle(self.triangle(positions, lane))
    }
    #[inline(always)]
    fn prepare(ray: &geometry::Ray) -> geometry::Shear {
        geometry::Shear::new(ray)
    }
    #[inline(always)]
    fn intersect(
        &self,
        positions: &[Vec3],
        ray: &geometry::Ray,
        shear: &geometry::Shear,
        tmax: f32,
    ) -> Option<(usize, f32, Vec2)> {
        Triangle4::intersect(self, positions, ray, shear, tmax)
    }
}

/// Quads are walls and floors, as large as the scene: merging opposite walls made a leaf the
/// size of the Cornell box, which every ray then tested (its rays 1.25–1.3× faster with the
/// heuristic's criterion).
impl Packet for Quad4 {
    const LEAF_SIZE: usize = 4;
    const MERGE_AREA: f32 = 1.0;
    /// A scene's quads are mostly a shape each (the Cornell box's 16): kept apart, every one
    /// had a packet of its own, 3 lanes of 4 wasted (mixing them: its render 1.09–1.13× faster).
    const MIXES_GROUPS: bool = true;
    /// (corner, edge1, edge2).
    type Lane = [Vec3; 3];
    type Prepared = ();
    fn pack(lanes: &[[Vec3; 3]]) -> Self {
        Quad4::new(lanes)
    }
    fn unpack(&self, _: &[Vec3], lane: usize) -> Primitive {
        let [corner, edge1, edge2] = self.quad(lane);
        Primitive::Quad { corner, edge1, edge2 }
    }
    fn prepare(_: &geometry::Ray) {}
    #[inline(always)]
    fn intersect(&self, _: &[Vec3], ray: &geometry::Ray, _: &(), tmax: f32) -> Option<(usize, f32, Vec2)> {
        Quad4::intersect(self, ray, tmax)
    }
}

/// One kind of primitive in packets under its own 4-wide BVH.
struct Packed<P> {
    bvh: Bvh4,
    packets: Vec<P>,
    /// The vertex positions triangle packets index; empty for quads.
    positions: Vec<Vec3>,
    /// Per packet: its first primitive number (its lanes follow on) and its first lane's
    /// group, which is every lane's unless `P::MIXES_GROUPS`.
    info: Vec<PacketInfo>,
    /// With `P::MIXES_GROUPS`, each primitive's group, by number from this set's first.
    groups: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
struct PacketInfo {
    first: u32,
    group: u32,
}

impl<P: Packet> Packed<P> {
    /// Packs this kind's primitives, `primitives[index[k]]` packed from `data[k]`, numbering
    /// them from `order.len()` on and appending their input indices to `order`. Unless
    /// `P::MIXES_GROUPS`, a packet holds one group's primitives only, so a leaf whose
    /// primitives span groups takes a packet each.
    ///
    /// A few primitives whose boxes overlap, as the Cornell box's walls do, cost less tested
    /// all at once than through a tree, whose every node a ray from inside enters: they go in
    /// one leaf when the surface area heuristic says so (`Bvh4::sah_cost`; the Cornell box's 16
    /// quads: 5.0 tests through the tree against 4 packets, 7 % fewer instructions in a render).
    fn build(
        primitives: &[Primitive],
        groups: &[u32],
        index: &[u32],
        data: &[P::Lane],
        positions: Vec<Vec3>,
        order: &mut Vec<u32>,
    ) -> Self {
        let kind: Vec<Primitive> = index.iter().map(|&i| primitives[i as usize]).collect();
        let group = |k: u32| groups[index[k as usize] as usize];
        let bvh2 = build_bvh2(&kind);
        let base = order.len() as u32;
        let (mut packed, mut numbered) = Self::pack(&bvh2, P::LEAF_SIZE, P::MERGE_AREA, &group, index, data, base);
        if (1..=4 * LEAF_MAX).contains(&kind.len()) {
            let mut by_group: Vec<u32> = (0..kind.len() as u32).map(group).collect();
            by_group.sort_unstable();
            let one_leaf: usize =
                by_group.chunk_by(|a, b| P::MIXES_GROUPS || a == b).map(|run| run.len().div_ceil(4)).sum();
            if one_leaf <= LEAF_MAX && (one_leaf as f32) < packed.bvh.sah_cost() {
                (packed, numbered) = Self::pack(&bvh2, kind.len(), f32::INFINITY, &group, index, data, base);
            }
        }
        order.extend(numbered);
        Packed { positions, ..packed }
    }

    /// `build`'s packing under the 4-wide collapse with `leaf_size` and `merge_area`: the
    /// packets, numbered from `base`, and their primitives' input indices in that order.
    fn pack(
        bvh2: &Bvh2,
        leaf_size: usize,
        merge_area: f32,
        group: &dyn Fn(u32) -> u32,
        index: &[u32],
        data: &[P::Lane],
        base: u32,
    ) -> (Self, Vec<u32>) {
        let (mut packets, mut info, mut order) = (Vec::new(), Vec::new(), Vec::new());
        let mut lane_groups = Vec::new();
        let mut leaf_prims = Vec::with_capacity(leaf_size);
        let bvh = Bvh4::collapse(bvh2, leaf_size, merge_area, |leaf| {
            leaf_prims.clear();
            leaf_prims.extend_from_slice(leaf);
            leaf_prims.sort_by_key(|&k| group(k));
            let start = packets.len();
            for run in
                leaf_prims.chunk_by(|&a, &b| P::MIXES_GROUPS || group(a) == group(b)).flat_map(|run| run.chunks(4))
            {
                info.push(PacketInfo { first: base + order.len() as u32, group: group(run[0]) });
                if P::MIXES_GROUPS {
                    lane_groups.extend(run.iter().map(|&k| group(k)));
                }
                order.extend(run.iter().map(|&k| index[k as usize]));
                let lanes: Vec<P::Lane> = run.iter().map(|&k| data[k as usize]).collect();
                packets.push(P::pack(&lanes));
            }
            leaf_code(start, packets.len() - start)
        });
        (Packed { bvh, packets, positions: Vec::new(), info, groups: lane_groups }, order)
    }

    /// The group of lane `lane` of packet `packet`.
    fn group(&self, packet: u32, lane: u8) -> u32 {
        let info = self.info[packet as usize];
        if P::MIXES_GROUPS {
            self.groups[(info.first - self.info[0].first) as usize + lane as usize]
        } else {
            info.group
        }
    }

    /// The nearest hit closer than `t_best`, as (packet, lane, uv), shortening `t_best`.
    #[inline(always)]
    fn intersect(&self, r: &BoxRay, ray: &geometry::Ray, t_best: &mut f32) -> Option<(u32, u8, Vec2)> {
        let mut best = None;
        let mut prepared = None;
        self.bvh.traverse(r, t_best, |code, t_best| {
            let prepared = prepared.get_or_insert_with(|| P::prepare(ray));
            let (first, count) = leaf_range(code);
            for packet in first..first + count {
                if let Some((lane, t, uv)) = self.packets[packet].intersect(&self.positions, ray, prepared, *t_best) {
                    *t_best = t;
                    best = Some((packet as u32, lane as u8, uv));
                }
            }
            false
        });
        best
    }

    #[inline(always)]
    fn occluded(&self, r: &BoxRay, ray: &geometry::Ray, tmax: f32) -> bool {
        let (mut hit, mut prepared) = (false, None);
        self.bvh.traverse(r, &mut { tmax }, |code, t| {
            let prepared = prepared.get_or_insert_with(|| P::prepare(ray));
            let (first, count) = leaf_range(code);
            hit = self.packets[first..first + count]
                .iter()
                .any(|p| p.intersect(&self.positions, ray, prepared, *t).is_some());
            hit
        });
        hit
    }

    /// Primitive number `id`, which this set must hold.
    fn primitive(&self, id: u32) -> Primitive {
        let packet = self.info.partition_point(|i| i.first <= id) - 1;
        self.packets[packet].unpack(&self.positions, (id - self.info[packet].first) as usize)
    }

    /// Each primitive's packet and lane, by number, up to number `end` (this set's last + 1).
    fn lanes(&self, end: u32) -> impl Iterator<Item = (&P, usize)> + '_ {
        self.info.iter().enumerate().flat_map(move |(p, info)| {
            let next = self.info.get(p + 1).map_or(end, |i| i.first);
            (0..(next - info.first) as usize).map(move |lane| (&self.packets[p], lane))
        })
    }

    fn primitives(&self, end: u32) -> impl Iterator<Item = Primitive> + '_ {
        self.lanes(end).map(|(packet, lane)| packet.unpack(&self.positions, lane))
    }

    fn memory_bytes(&self) -> usize {
        self.bvh.memory_bytes()
            + std::mem::size_of_val(self.packets.as_slice())
            + std::mem::size_of_val(self.positions.as_slice())
            + std::mem::size_of_val(self.info.as_slice())
            + std::mem::size_of_val(self.groups.as_slice())
    }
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
    shapes: Bvh4,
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

#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    Triangle { packet: u32, lane: u8 },
    Quad { packet: u32, lane: u8 },
    Analytic(u32),
}

fn build_bvh2(primitives: &[Primitive]) -> Bvh2 {
    let params = BvhBuildParams::medium_build();
    let mut bvh2 = PlocBuilder::with_capacity(primitives.len()).build(
        params.ploc_search_distance,
        primitives,
        (0..primitives.len() as u32).collect(),
        params.sort_precision,
        params.search_depth_threshold,
    );
    ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
    bvh2
}

impl Accel {
    /// Builds over `primitives`, each in group `groups[i]` (the scene's shape: what
    /// `group` answers for a hit, kept per packet for triangles), the triangles
    /// among them stored as `vertices` index them; returns the structure and, for each
    /// primitive number, its index in the input.
    pub fn build(primitives: &[Primitive], groups: &[u32], vertices: Vertices) -> (Self, Vec<u32>) {
        let start = Instant::now();
        let mut order = Vec::with_capacity(primitives.len());
        let of_kind = |is: fn(&Primitive) -> bool| -> Vec<u32> {
            (0..primitives.len() as u32).filter(|&i| is(&primitives[i as usize])).collect()
        };
        let index = of_kind(|p| matches!(p, Primitive::Triangle(_)));
        assert_eq!(index.len(), vertices.index.len(), "one vertex triple per triangle");
        let n = vertices.positions.len();
        assert!(vertices.index.iter().flatten().all(|&i| (i as usize) < n), "vertex indices within the positions");
        let triangles = Packed::build(primitives, groups, &index, &vertices.index, vertices.positions, &mut order);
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
        let quads = Packed::build(primitives, groups, &index, &data, Vec::new(), &mut order);
        let analytic_from = order.len() as u32;
        let index = of_kind(|p| matches!(p, Primitive::Sphere { .. } | Primitive::Cylinder { .. }));
        let others: Vec<Primitive> = index.iter().map(|&i| primitives[i as usize]).collect();
        let mut analytic = Vec::with_capacity(others.len());
        let shapes = Bvh4::collapse(&build_bvh2(&others), SHAPE_LEAF_SIZE, 1.0, |leaf| {
            let first = analytic.len();
            analytic.extend(leaf.iter().map(|&i| others[i as usize]));
            order.extend(leaf.iter().map(|&i| index[i as usize]));
            leaf_code(first, leaf.len())
        });
        let analytic_group = order[analytic_from as usize..].iter().map(|&i| groups[i as usize]).collect();
        let build_seconds = start.elapsed().as_secs_f64();
        (Accel { triangles, quads, shapes, analytic, analytic_group, quads_from, analytic_from, build_seconds }, order)
    }

    /// The nearest intersection along o + t·d with t in (0, tmax); none for a ray with a
    /// non-finite component.
    // Inlined into the path loop: called, it returned the intersection through memory in
    // 4-byte stores that the loop read back 8 and 16 bytes at a time, a stalled load
    // (integrator.rs says more; docs/performance.md has the measurement).
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        if !finite(o, d) {
            return None;
        }
        let (r, ray) = (BoxRay::new(o, d), geometry::Ray::new(o, d));
        let mut t = tmax;
        let (mut slot, mut uv) = (None, Vec2::ZERO);
        if let Some((packet, lane, st)) = self.quads.intersect(&r, &ray, &mut t) {
            (slot, uv) = (Some(Slot::Quad { packet, lane }), st);
        }
        self.shapes.traverse(&r, &mut t, |code, t| {
            let (first, size) = leaf_range(code);
            for (k, p) in self.analytic[first..first + size].iter().enumerate() {
                let tp = p.intersect(&ray, 0.0, *t);
                if tp < *t {
                    *t = tp;
                    slot = Some(Slot::Analytic((first + k) as u32));
                }
            }
            false
        });
        if let Some((packet, lane, b)) = self.triangles.intersect(&r, &ray, &mut t) {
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
    #[inline]
    pub fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool {
        if !finite(o, d) {
            return false;
        }
        let (r, ray) = (BoxRay::new(o, d), geometry::Ray::new(o, d));
        if self.quads.occluded(&r, &ray, tmax) {
            return true;
        }
        let mut hit = false;
        self.shapes.traverse(&r, &mut { tmax }, |code, t| {
            let (first, size) = leaf_range(code);
            hit = self.analytic[first..first + size].iter().any(|p| p.intersect(&ray, 0.0, *t) < *t);
            hit
        });
        hit || self.triangles.occluded(&r, &ray, tmax)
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

    /// How many 4-wide nodes and how many packets (triangles and quads) the structure holds.
    pub fn layout(&self) -> (usize, usize) {
        let nodes = self.triangles.bvh.nodes.len() + self.quads.bvh.nodes.len() + self.shapes.nodes.len();
        (nodes, self.triangles.packets.len() + self.quads.packets.len())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_nearest_of_mixed_primitives_and_stops_shadow_rays() {
        let prims = [
            Primitive::Sphere { center: Vec3::new(0.0, 0.0, -5.0), radius: 1.0 },
            Primitive::Sphere { center: Vec3::new(0.0, 0.0, -10.0), radius: 1.0 },
            Primitive::Quad { corner: Vec3::new(-1.0, -1.0, -2.0), edge1: Vec3::X * 0.5, edge2: Vec3::Y * 0.5 },
            Primitive::Triangle([Vec3::new(2.0, 0.0, -3.0), Vec3::new(4.0, 0.0, -3.0), Vec3::new(3.0, 2.0, -3.0)]),
        ];
        let (accel, order) = Accel::build(&prims, &[0; 4], Vertices::unshared(&prims));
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
            let (accel, _) =
                Accel::build(&[Primitive::Sphere { center: -2.0 * axis, radius: 0.5 }], &[0], Vertices::default());
            assert!(accel.intersect(Vec3::ZERO, -axis, f32::MAX).is_some(), "{}", -axis);
            assert!(accel.occluded(Vec3::ZERO, -axis, f32::MAX));
        }
    }

    /// Brute force over `prims`: the nearest t in (0, tmax) and which primitive.
    fn nearest(prims: &[Primitive], o: Vec3, d: Vec3, tmax: f32) -> Option<(usize, f32)> {
        let ray = geometry::Ray::new(o, d);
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
            let (accel, order) = Accel::build(&prims, &groups, vertices.clone());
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
            assert!(
                accel.quads.packets.len() < 7,
                "the 7 quads of 3 groups share packets: {}",
                accel.quads.packets.len()
            );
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
            let (accel, order) = Accel::build(&prims, &vec![0; prims.len()], Vertices::default());
            assert_eq!(accel.quads.bvh.root & LEAF != 0, one_leaf, "root {:x}", accel.quads.bvh.root);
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
        let (accel, _) = Accel::build(&prims, &vec![0; prims.len()], vertices);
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
        let (accel, order) = Accel::build(&prims, &vec![0; prims.len()], Vertices::unshared(&prims));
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
