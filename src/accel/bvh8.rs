//! The 8-wide BVH: nodes of eight child boxes tested four at a time in SIMD, and its
//! traversal, nearest child first. What a leaf holds is the owner's business (`super::packet`,
//! `Accel`'s spheres and cylinders); `collapse` builds it.

use super::wide::NodeTest;
use glam::{Vec3, Vec3A, Vec4};
use obvhs::aabb::Aabb;
use std::mem::MaybeUninit;

/// Packets or shapes a leaf may reference: all its size field (bits 28–30, the size less
/// one) can hold.
pub(super) const LEAF_MAX: usize = 8;
/// A child reference with this bit set is a leaf; bits 28–30 hold how many packets (triangles,
/// quads) or shapes (spheres, cylinders) it has, less one, and the low 28 the first.
pub(super) const LEAF: u32 = 1 << 31;
pub(super) const EMPTY: u32 = u32::MAX;
/// Traversal keeps this many deferred children on its stack without allocating; a BVH deep
/// enough to need more (possible only for pathological inputs) traverses with a heap stack.
/// 128 entries are 18 levels of `WIDTH - 1`; the 2M-triangle mesh's tree needs 78.
pub(super) const STACK: usize = 128;
/// Children a node holds. Eight, not four: a room's six walls and the boxes inside it fit
/// under one node, where four slots grouped two walls under a child whose box is the whole
/// room, which every ray from inside then entered (the closed Cornell box: 1,215.4M → 1,098.7M
/// instructions, docs/steps.md).
pub(super) const WIDTH: usize = 8;
/// A node's children in groups of four, one SIMD test each: glam's `Vec4`, for the SSE2 path;
/// AVX2 and AVX-512 test all eight in one vector (`wide::Avx2`). Written over `[f32; 8]`,
/// LLVM made one 256-bit test under AVX2 for as many instructions and no faster a render.
pub(super) const QUARTETS: usize = WIDTH / 4;

/// Eight child boxes, structure of arrays: `bounds[0..3]` the lower x, y, z and `bounds[3..6]`
/// the upper, one child per lane in groups of four; empty slots have lower +∞ and upper −∞
/// and are never hit.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Node {
    pub(super) bounds: [[Vec4; QUARTETS]; 6],
    pub(super) child: [u32; WIDTH],
}

/// An 8-wide BVH; what its leaves hold is the owner's business.
#[derive(Debug)]
pub(super) struct Bvh8 {
    pub(super) nodes: Vec<Node>,
    pub(super) root: u32,
    /// Stack entries traversal may need: `WIDTH - 1` per level below the root.
    pub(super) stack_needed: usize,
    /// For a tree that is one small leaf, as a scene's light quad is: its box in slot 0 of a
    /// node that a ray must enter before the leaf is tested (`guard_small_leaf`).
    pub(super) guard: Option<Box<Node>>,
}

/// A ray prepared for box tests: reciprocal direction (finite, so 0·∞ never makes a NaN) and,
/// per axis, which of the node's bound arrays is met first.
pub struct BoxRay {
    pub(super) o: [Vec4; 3],
    pub(super) inv: [Vec4; 3],
    pub(super) near: [usize; 3],
    pub(super) far: [usize; 3],
}

impl BoxRay {
    pub(super) fn new(o: Vec3, d: Vec3) -> Self {
        // One vector division for the three, each lane as the scalar one would round it.
        let d = Vec3A::from(d);
        let r = Vec3A::ONE / d;
        let inv = Vec3A::select(r.is_finite_mask(), r, Vec3A::splat(f32::MAX).copysign(d));
        // The sign bits pick lower or upper bounds per axis, from a table by octant: computed
        // per ray, the six indices were 2 % of the closed room's instructions.
        let Bounds { near, far } = OCTANT_BOUNDS[inv.cmplt(Vec3A::ZERO).bitmask() as usize];
        BoxRay { o: o.to_array().map(Vec4::splat), inv: inv.to_array().map(Vec4::splat), near, far }
    }
}

/// The bound arrays (`Node::bounds`' order) a ray meets first and last per axis.
#[derive(Clone, Copy)]
struct Bounds {
    near: [usize; 3],
    far: [usize; 3],
}

/// `Bounds` by octant: bit a of the index set where the direction's axis a is negative, whose
/// ray meets the upper bound (array 3 + a) first.
const OCTANT_BOUNDS: [Bounds; 8] = {
    let mut table = [Bounds { near: [0; 3], far: [0; 3] }; 8];
    let mut octant = 0;
    while octant < 8 {
        let mut axis = 0;
        while axis < 3 {
            let upper = 3 * (octant >> axis & 1);
            table[octant].near[axis] = axis + upper;
            table[octant].far[axis] = axis + 3 - upper;
            axis += 1;
        }
        octant += 1;
    }
    table
};

/// Slack on the far distance so that rounding in the slab test never culls a box the ray
/// touches (pbrt-v4's 1 + 2γ₃).
pub(super) const FAR_SLACK: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl Node {
    /// The slots that hold a child.
    pub(super) fn slots(&self) -> impl Iterator<Item = usize> + '_ {
        (0..WIDTH).filter(|&slot| self.child[slot] != EMPTY)
    }

    /// A node with every slot empty.
    pub(super) fn empty() -> Self {
        let (lower, upper) = ([Vec4::INFINITY; QUARTETS], [Vec4::NEG_INFINITY; QUARTETS]);
        Node { bounds: [lower, lower, lower, upper, upper, upper], child: [EMPTY; WIDTH] }
    }

    /// Bound `k` (`bounds`' order) of slot `slot`.
    pub(super) fn bound(&self, k: usize, slot: usize) -> f32 {
        self.bounds[k][slot / 4][slot % 4]
    }

    pub(super) fn bound_mut(&mut self, k: usize, slot: usize) -> &mut f32 {
        &mut self.bounds[k][slot / 4][slot % 4]
    }

    /// Slot `slot`'s box.
    pub(super) fn child_box(&self, slot: usize) -> Aabb {
        let corner =
            |from: usize| Vec3A::new(self.bound(from, slot), self.bound(from + 1, slot), self.bound(from + 2, slot));
        Aabb::new(corner(0), corner(3))
    }

    /// Which children the ray's (0, tmax) overlaps (a mask, bit i for slot i) and where it
    /// enters each (`wide::Halves`; `wide::Avx2` computes the same in one vector).
    #[inline(always)]
    pub(super) fn intersect(&self, r: &BoxRay, tmax: f32) -> (u32, [f32; WIDTH]) {
        let (mut mask, mut enter) = (0, [0.0; WIDTH]);
        for q in 0..QUARTETS {
            let slab = |axis: usize| {
                let near = (self.bounds[r.near[axis]][q] - r.o[axis]) * r.inv[axis];
                let far = (self.bounds[r.far[axis]][q] - r.o[axis]) * r.inv[axis];
                (near, far)
            };
            let (x, y, z) = (slab(0), slab(1), slab(2));
            let t_enter = x.0.max(y.0).max(z.0).max(Vec4::ZERO);
            let t_exit = x.1.min(y.1).min(z.1).min(Vec4::splat(tmax)) * FAR_SLACK;
            mask |= t_enter.cmple(t_exit).bitmask() << (4 * q);
            t_enter.write_to_slice(&mut enter[4 * q..4 * q + 4]);
        }
        (mask, enter)
    }
}

impl Bvh8 {
    pub(super) fn empty() -> Self {
        Bvh8 { nodes: Vec::new(), root: EMPTY, stack_needed: 0, guard: None }
    }

    /// Walks the nodes `r` enters within its (0, tmax), nearest child first, each tested by
    /// `wide`, handing each leaf to `leaf`, which may shorten `tmax` (a closer hit) and
    /// returns true to stop.
    #[inline(always)]
    pub(super) fn traverse(&self, wide: impl NodeTest, r: &BoxRay, tmax: &mut f32, leaf: &mut impl Leaf) {
        if self.root == EMPTY {
            return;
        }
        if self.root & LEAF != 0 {
            // A tree that is one leaf needs no stack; a small one is behind its box.
            if self.guard.as_ref().is_none_or(|guard| wide.test(guard, r, *tmax).0 != 0) {
                leaf.visit(self.root, tmax);
            }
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
                if leaf.visit(current, tmax) {
                    return;
                }
            } else {
                let node = &self.nodes[current as usize];
                let (mut mask, t_enter) = wide.test(node, r, *tmax);
                if mask != 0 {
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        current = node.child[first];
                        continue;
                    }
                    // Two or more: push them farthest first, keep the nearest.
                    let mut hits = [(0u32, 0f32); WIDTH];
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

    pub(super) fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice()) + self.guard.as_ref().map_or(0, |_| size_of::<Node>())
    }

    /// Puts a tree that is one leaf behind a box test when its box (`leaf_box`) is small
    /// beside the scene's (`scene_box`): a light quad under a room's ceiling or above a mesh,
    /// a leaf every ray tested, where most rays miss its box. A ray enters a box with odds in
    /// proportion to its area (the surface area heuristic's assumption); one box test costs
    /// about half a packet's, so below half the scene's area the test saves more than it
    /// costs. A room of quads that is its own scene keeps testing its leaf at once.
    pub(super) fn guard_small_leaf(&mut self, leaf_box: Aabb, scene_box: Aabb) {
        if self.root == EMPTY || self.root & LEAF == 0 || leaf_box.half_area() >= 0.5 * scene_box.half_area() {
            return;
        }
        let mut guard = Node::empty();
        for k in 0..3 {
            *guard.bound_mut(k, 0) = leaf_box.min[k];
            *guard.bound_mut(3 + k, 0) = leaf_box.max[k];
        }
        guard.child[0] = self.root;
        self.guard = Some(Box::new(guard));
    }
}

/// What a traversal does at each leaf it reaches (`Bvh8::traverse`). A trait, not a closure,
/// for its `#[inline(always)]`: LLVM left the closures out of line, and so compiled for the
/// baseline instruction set under every render loop's (`isa`).
pub(super) trait Leaf {
    /// Tests the leaf `code` (`leaf_range`) against the ray within (0, tmax), shortening
    /// `tmax` to a closer hit; true to end the traversal.
    fn visit(&mut self, code: u32, tmax: &mut f32) -> bool;
}

/// A traversal stack of `n` entries for a tree deeper than the fixed one holds; out of line, so
/// that the common path does not carry a vector's set-up and drop (0.5 % of a bunny render's
/// instructions).
#[cold]
#[inline(never)]
fn heap_stack(n: usize) -> Vec<MaybeUninit<(u32, f32)>> {
    vec![MaybeUninit::uninit(); n]
}

/// A leaf reference's first packet or shape and its size.
#[inline(always)]
pub(super) fn leaf_range(code: u32) -> (usize, usize) {
    ((code & 0x0fff_ffff) as usize, ((code >> 28) & (LEAF_MAX as u32 - 1)) as usize + 1)
}

pub(super) fn leaf_code(first: usize, size: usize) -> u32 {
    // Below 2^28 - 1, so that no leaf of 8 reads as `EMPTY`.
    debug_assert!(first < (1 << 28) - 1 && (1..=LEAF_MAX).contains(&size));
    LEAF | ((size as u32 - 1) << 28) | first as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ray meets a box's lower bound first along an axis it travels up, and its upper bound
    /// first along one it travels down (−0 included, whose reciprocal is −∞, clamped to
    /// −f32::MAX), in every octant.
    #[test]
    fn each_octant_meets_the_near_bounds_first() {
        for octant in 0..8 {
            for zero in [false, true] {
                let component = |axis: usize| {
                    let down = octant >> axis & 1 == 1;
                    match (zero, down) {
                        (true, true) => -0.0,
                        (true, false) => 0.0,
                        (false, true) => -0.5,
                        (false, false) => 0.5,
                    }
                };
                let r = BoxRay::new(Vec3::ZERO, Vec3::new(component(0), component(1), component(2)));
                for axis in 0..3 {
                    let down = octant >> axis & 1 == 1;
                    let (near, far) = if down { (3 + axis, axis) } else { (axis, 3 + axis) };
                    assert_eq!((r.near[axis], r.far[axis]), (near, far), "octant {octant}, axis {axis}, zero {zero}");
                }
            }
        }
    }
}
