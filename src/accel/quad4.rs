//! Up to four parallelograms in SIMD lanes, tested against one ray at once.

use super::packet::{LaneHit, Packet, nearest_lane};
use crate::geometry::{Hit, Primitive, TestRay, quad_axes, quad_normal_and_offset, quad_point};
use glam::{Vec2, Vec3, Vec4};

/// Up to four parallelograms in SIMD lanes, tested as `intersect_quad` tests one, operation
/// for operation (so bit-identical), with the normal and its scaled inverse stored rather than
/// recomputed per ray. Unused lanes repeat the last quad.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Quad4 {
    corner: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    /// e1 × e2, and the axes `quad_axes` makes of it: a point's (s, t) is its offset from the
    /// corner dotted with them.
    n: [Vec4; 3],
    s_axis: [Vec4; 3],
    t_axis: [Vec4; 3],
    /// A hit's unit normal and offset (`quad_hit`'s), which every point of a quad shares.
    ng: [Vec4; 3],
    offset: Vec4,
}

type V4 = [Vec4; 3];

/// Lane `lane` of `v`, each coordinate loaded from its place: a `Vec4` indexed at run time is a
/// jump table over its lanes (`Triangle4::intersect`).
#[inline(always)]
fn at(v: &V4, lane: usize) -> Vec3 {
    Vec3::new(v[0].as_ref()[lane], v[1].as_ref()[lane], v[2].as_ref()[lane])
}

#[inline(always)]
fn dot4(a: &V4, b: &V4) -> Vec4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Quad4 {
    /// Packs 1 to 4 quads, given as (corner, edge1, edge2).
    pub fn new(quads: &[[Vec3; 3]]) -> Self {
        let lane = |i: usize| quads[i.min(quads.len() - 1)];
        let pack = |f: &dyn Fn([Vec3; 3]) -> Vec3| -> V4 {
            std::array::from_fn(|axis| Vec4::from_array(std::array::from_fn(|i| f(lane(i))[axis])))
        };
        Self {
            corner: pack(&|q| q[0]),
            e1: pack(&|q| q[1]),
            e2: pack(&|q| q[2]),
            n: pack(&|q| q[1].cross(q[2])),
            s_axis: pack(&|q| quad_axes(q[1], q[2], q[1].cross(q[2]))[0]),
            t_axis: pack(&|q| quad_axes(q[1], q[2], q[1].cross(q[2]))[1]),
            ng: pack(&|q| quad_normal_and_offset(q).0),
            offset: Vec4::from_array(std::array::from_fn(|i| quad_normal_and_offset(lane(i)).1)),
        }
    }

    /// Lane `lane`'s hit at (s, t), as `quad_hit` makes it, its normal and offset stored.
    #[inline]
    pub fn hit(&self, lane: usize, st: Vec2) -> Hit {
        Hit { p: quad_point(self.quad(lane), st), ng: at(&self.ng, lane), uv: st, offset: self.offset.as_ref()[lane] }
    }

    /// Lane `lane` as (corner, edge1, edge2).
    pub fn quad(&self, lane: usize) -> [Vec3; 3] {
        [at(&self.corner, lane), at(&self.e1, lane), at(&self.e2, lane)]
    }

    /// The nearest quad hit in (0, tmax): its lane, t and (s, t); the first of equals.
    #[inline]
    pub fn intersect(&self, ray: &TestRay, tmax: f32) -> Option<LaneHit> {
        let o: V4 = ray.o.to_array().map(Vec4::splat);
        let d: V4 = ray.d.to_array().map(Vec4::splat);
        let denom = dot4(&self.n, &d);
        let to_corner: V4 = std::array::from_fn(|i| self.corner[i] - o[i]);
        let t = dot4(&self.n, &to_corner) / denom;
        // denom = 0 gives t = ±∞ or NaN, rejected here as `intersect_quad` rejects it first.
        let ahead = t.cmpgt(Vec4::ZERO) & t.cmplt(Vec4::splat(tmax));
        let mask = ahead.bitmask();
        if mask == 0 {
            return None;
        }
        let q: V4 = std::array::from_fn(|i| o[i] + t * d[i] - self.corner[i]);
        let (s, u) = (dot4(&q, &self.s_axis), dot4(&q, &self.t_axis));
        let inside = |x: Vec4| x.cmpge(Vec4::ZERO) & x.cmple(Vec4::ONE);
        let mask = mask & (inside(s) & inside(u)).bitmask();
        // Lanes read from arrays, as in `Triangle4::intersect`.
        let (t, s, u) = (t.to_array(), s.to_array(), u.to_array());
        let i = nearest_lane(mask, &t)?;
        Some(LaneHit { lane: i, t: t[i], uv: Vec2::new(s[i], u[i]) })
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
    fn prepare(_: &TestRay) {}
    #[inline(always)]
    fn intersect(&self, _: &[Vec3], ray: &TestRay, _: &(), tmax: f32) -> Option<LaneHit> {
        Quad4::intersect(self, ray, tmax)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Quads whose edges pass ~1e10, where |e1 × e2|² overflows f32: hit inside, missed
    /// outside, by the scalar test and the packet alike (both read 0 for the reciprocal
    /// normal before it was scaled, and took every point of the plane for inside). From
    /// ~1e13 the plane distance n·(corner − o) overflows too; scene files stop at
    /// `MAX_EXTENT` long before either.
    #[test]
    fn huge_quads_are_hit_only_inside() {
        for size in [1e10f32, 1e11] {
            let q = [Vec3::new(-size, -size, 0.0), Vec3::X * 2.0 * size, Vec3::Y * 2.0 * size];
            let quad = Primitive::Quad { corner: q[0], edge1: q[1], edge2: q[2] };
            let packet = Quad4::new(&[q]);
            let d = -Vec3::Z;
            let (inside, outside) =
                (TestRay::new(Vec3::new(0.5 * size, 0.0, size), d), TestRay::new(Vec3::new(1.5 * size, 0.0, size), d));
            assert_eq!(quad.intersect(&inside, 0.0, f32::MAX), size, "{size}");
            assert_eq!(quad.intersect(&outside, 0.0, f32::MAX), f32::INFINITY, "{size}");
            let LaneHit { t, uv, .. } =
                packet.intersect(&inside, f32::MAX).unwrap_or_else(|| panic!("{size}: the packet misses"));
            assert!(t == size && (uv - Vec2::new(0.75, 0.5)).abs().max_element() < 1e-6, "{size}: {t} {uv}");
            assert_eq!(packet.intersect(&outside, f32::MAX), None, "{size}");
        }
    }
}
