//! Up to four triangles in SIMD lanes, tested against one ray at once.

use super::packet::{LaneHit, Packet, nearest_lane};
use crate::geometry::{Primitive, Shear, TestRay, intersect_triangle};
use glam::{Vec2, Vec3, Vec4};

/// Up to four triangles in SIMD lanes, as the indices of their vertices in the mesh's shared
/// positions ([vertex][lane]), tested against one ray at once by the same watertight test,
/// step for step, as `intersect_triangle`: the lanes give bit-identical t. Unused lanes
/// repeat the last triangle. Indices rather than vertex copies: 48 bytes a packet instead of
/// 144, and the shading data's look-up for free; gathering the vertices costs ~5–10 % of the
/// ray rate on the bench scenes (docs/steps.md).
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Triangle4 {
    index: [[u32; 4]; 3],
}

impl Triangle4 {
    /// Packs 1 to 4 triangles, given by vertex indices.
    pub fn new(triangles: &[[u32; 3]]) -> Self {
        let lane = |i: usize| triangles[i.min(triangles.len() - 1)];
        Self { index: std::array::from_fn(|k| std::array::from_fn(|i| lane(i)[k])) }
    }

    /// Lane `lane`'s vertex indices. (Written out: `array::map`'s closure, left out of
    /// line, ran as SSE2 code under every render loop, `crate::isa`.)
    #[inline(always)]
    pub fn vertex_index(&self, lane: usize) -> [u32; 3] {
        [self.index[0][lane], self.index[1][lane], self.index[2][lane]]
    }

    #[inline(always)]
    pub fn triangle(&self, positions: &[Vec3], lane: usize) -> [Vec3; 3] {
        let [a, b, c] = self.vertex_index(lane);
        [positions[a as usize], positions[b as usize], positions[c as usize]]
    }

    /// Vertex `k` of the four lanes, along the axes (kx, ky, kz): each coordinate loaded from
    /// its place in memory, so the permutation costs no instruction. (Written lane by lane:
    /// gathering with `array::map` compiled to code that cost the bunny 20 % of its ray rate,
    /// and with `array::from_fn`, whose closure LLVM left out of line in some callers, 11 %
    /// more instructions on the closed room's rays.)
    #[inline(always)]
    fn gather(&self, positions: &[Vec3], k: usize, [kx, ky, kz]: [usize; 3]) -> [Vec4; 3] {
        let i = self.index[k];
        let p: [&[f32; 3]; 4] = [
            positions[i[0] as usize].as_ref(),
            positions[i[1] as usize].as_ref(),
            positions[i[2] as usize].as_ref(),
            positions[i[3] as usize].as_ref(),
        ];
        [
            Vec4::new(p[0][kx], p[1][kx], p[2][kx], p[3][kx]),
            Vec4::new(p[0][ky], p[1][ky], p[2][ky], p[3][ky]),
            Vec4::new(p[0][kz], p[1][kz], p[2][kz], p[3][kz]),
        ]
    }

    /// The nearest triangle hit in (0, tmax): its lane, t and barycentrics (b1, b2); the
    /// first of equals, so a repeated triangle never shadows its original.
    // Inlined into the traversals, so that each instruction-set copy of the render loop
    // (`isa`) has its own: out of line it was compiled for SSE2 alone.
    #[inline(always)]
    pub fn intersect(&self, positions: &[Vec3], ray: &TestRay, shear: &Shear, tmax: f32) -> Option<LaneHit> {
        // The axes permuted as the vertices are gathered, where a copy of the test per
        // permutation, dispatched through a jump table, took an indirect branch a packet whose
        // target each ray's direction picks (docs/steps.md).
        let [kx, ky, kz] = Shear::AXES[shear.case as usize];
        let axes = [kx as usize, ky as usize, kz as usize];
        let (o, s) = (ray.o.to_array(), shear.s);
        let (ox, oy, oz) = (o[axes[0]], o[axes[1]], o[axes[2]]);
        let rel = |p: [Vec4; 3]| {
            let qz = p[2] - Vec4::splat(oz);
            (
                p[0] - Vec4::splat(ox) - Vec4::splat(s.x) * qz,
                p[1] - Vec4::splat(oy) - Vec4::splat(s.y) * qz,
                Vec4::splat(s.z) * qz,
            )
        };
        let (a, b, c) = (
            rel(self.gather(positions, 0, axes)),
            rel(self.gather(positions, 1, axes)),
            rel(self.gather(positions, 2, axes)),
        );
        let e0 = b.0 * c.1 - b.1 * c.0;
        let e1 = c.0 * a.1 - c.1 * a.0;
        let e2 = a.0 * b.1 - a.1 * b.0;
        let zero = Vec4::ZERO;
        if (e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)).any() {
            // An edge through the ray exactly: the scalar test redoes it in f64.
            return (0..4)
                .filter_map(|i| {
                    let hit = intersect_triangle(self.triangle(positions, i), ray, shear)?;
                    Some(LaneHit { lane: i, t: hit.t, uv: hit.b })
                })
                .filter(|h| h.t < tmax)
                .min_by(|x, y| x.t.total_cmp(&y.t));
        }
        let negative = e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero);
        let positive = e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero);
        let det = e0 + e1 + e2;
        let t = (e0 * a.2 + e1 * b.2 + e2 * c.2) / det;
        // t > 0 and t < tmax also reject det = 0 (t = ±inf or NaN) and non-finite t.
        let hit = !(negative & positive) & t.cmpgt(zero) & t.cmplt(Vec4::splat(tmax.min(f32::MAX)));
        // Lanes read from arrays: a `Vec4` indexed at run time is a jump table over its lanes,
        // whose indirect branch mispredicts at random (docs/steps.md).
        let (t, e1, e2, det) = (t.to_array(), e1.to_array(), e2.to_array(), det.to_array());
        let i = nearest_lane(hit.bitmask(), &t)?;
        Some(LaneHit { lane: i, t: t[i], uv: Vec2::new(e1[i] / det[i], e2[i] / det[i]) })
    }
}

/// Triangles merge by the heuristic's criterion, as quads do: a room of a few large triangles
/// (the closed Cornell box of OBJ walls) had leaves as large as the room, and every ray tested
/// 7.9 packets of its 12. With the criterion, and no subtree that fails it made one leaf
/// (`Bvh8::collapse`), the box costs 1,330M instructions against 3,194M and the bunny 327.5M
/// against 346.7M (callgrind, 128², 4 spp, 1 thread), for more bytes a triangle (the bunny's
/// 32.6 → 50.0).
impl Packet for Triangle4 {
    /// Two packets: against one, 17–19 % fewer bytes a triangle (fewer nodes) at the same
    /// speed (docs/steps.md).
    const LEAF_SIZE: usize = 8;
    const MERGE_AREA: f32 = 1.0;
    /// A mesh is one group, so its packets almost never span two: a group per packet is about
    /// 1 byte a triangle instead of 4.
    const MIXES_GROUPS: bool = false;
    /// The triangle's vertex indices.
    type Lane = [u32; 3];
    type Prepared = Shear;
    fn pack(lanes: &[[u32; 3]]) -> Self {
        Triangle4::new(lanes)
    }
    fn unpack(&self, positions: &[Vec3], lane: usize) -> Primitive {
        Primitive::Triangle(self.triangle(positions, lane))
    }
    #[inline(always)]
    fn prepare(ray: &TestRay) -> Shear {
        Shear::new(ray)
    }
    #[inline(always)]
    fn intersect(&self, positions: &[Vec3], ray: &TestRay, shear: &Shear, tmax: f32) -> Option<LaneHit> {
        Triangle4::intersect(self, positions, ray, shear, tmax)
    }
}
