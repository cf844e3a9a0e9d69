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

    /// Vertex `k` of the four lanes, axis by axis. (Written lane by lane: gathering with
    /// `array::map` compiled to code that cost the bunny 20 % of its ray rate, and with
    /// `array::from_fn`, whose closure LLVM left out of line in some callers, 11 % more
    /// instructions on the closed room's rays.)
    #[inline(always)]
    fn gather(&self, positions: &[Vec3], k: usize) -> [Vec4; 3] {
        let i = self.index[k];
        let p =
            [positions[i[0] as usize], positions[i[1] as usize], positions[i[2] as usize], positions[i[3] as usize]];
        [
            Vec4::new(p[0].x, p[1].x, p[2].x, p[3].x),
            Vec4::new(p[0].y, p[1].y, p[2].y, p[3].y),
            Vec4::new(p[0].z, p[1].z, p[2].z, p[3].z),
        ]
    }

    /// The nearest triangle hit in (0, tmax): its lane, t and barycentrics (b1, b2); the
    /// first of equals, so a repeated triangle never shadows its original.
    // Inlined into the traversals, so that each instruction-set copy of the render loop
    // (`isa`) has its own: out of line it was compiled for SSE2 alone. (It had been out of line
    // because, before the per-permutation copies below, inlining cost instructions.)
    #[inline(always)]
    pub fn intersect(&self, positions: &[Vec3], ray: &TestRay, shear: &Shear, tmax: f32) -> Option<LaneHit> {
        // One copy per axis permutation, as `intersect_triangle` has, so that the gathered
        // coordinates stay in registers: indexed by run-time axes they went through the stack,
        // and the test took 329 instructions a call on the closed Cornell box.
        // The arms in `Shear::AXES`'s order.
        match shear.case {
            0 => self.woop::<1, 2, 0>(positions, ray, shear, tmax),
            1 => self.woop::<2, 1, 0>(positions, ray, shear, tmax),
            2 => self.woop::<2, 0, 1>(positions, ray, shear, tmax),
            3 => self.woop::<0, 2, 1>(positions, ray, shear, tmax),
            4 => self.woop::<0, 1, 2>(positions, ray, shear, tmax),
            _ => self.woop::<1, 0, 2>(positions, ray, shear, tmax),
        }
    }

    /// `intersect` for the axes (KX, KY, KZ): the same watertight test, step for step, as
    /// `geometry::woop`, in four lanes.
    #[inline(always)]
    fn woop<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        positions: &[Vec3],
        ray: &TestRay,
        shear: &Shear,
        tmax: f32,
    ) -> Option<LaneHit> {
        let (o, s) = (ray.o.to_array(), shear.s);
        let rel = |p: &[Vec4; 3]| {
            let qz = p[KZ] - Vec4::splat(o[KZ]);
            (
                p[KX] - Vec4::splat(o[KX]) - Vec4::splat(s.x) * qz,
                p[KY] - Vec4::splat(o[KY]) - Vec4::splat(s.y) * qz,
                Vec4::splat(s.z) * qz,
            )
        };
        let (a, b, c) =
            (rel(&self.gather(positions, 0)), rel(&self.gather(positions, 1)), rel(&self.gather(positions, 2)));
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
