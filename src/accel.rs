//! The acceleration structure: one obvhs CWBVH over every primitive, triangles and analytic
//! shapes alike, with the primitives reordered once into BVH order so that traversal indexes
//! them directly.

use crate::geometry::{self, Primitive};
use glam::Vec3;
use obvhs::cwbvh::{CwBvh, builder::build_cwbvh};
use obvhs::ray::{Ray, RayHit};
use obvhs::BvhBuildParams;
use std::time::{Duration, Instant};

pub struct Accel {
    bvh: CwBvh,
    /// The primitives in BVH order.
    pub primitives: Vec<Primitive>,
    pub build_seconds: f64,
}

/// The closest hit: the primitive's index in BVH order and the ray parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intersection {
    pub primitive: u32,
    pub t: f32,
}

impl Accel {
    /// Builds over `primitives`; returns the structure and, for each primitive in BVH order,
    /// its index in the input.
    pub fn build(primitives: &[Primitive]) -> (Self, Vec<u32>) {
        let start = Instant::now();
        let mut bvh = if primitives.is_empty() {
            CwBvh::default()
        } else {
            build_cwbvh(primitives, BvhBuildParams::medium_build(), &mut Duration::default())
        };
        // Traversal indexes the reordered primitives directly, so the BVH's own index map is
        // not kept: 4 bytes a primitive.
        let order = std::mem::take(&mut bvh.primitive_indices);
        let primitives = order.iter().map(|&i| primitives[i as usize]).collect();
        let accel = Accel { bvh, primitives, build_seconds: start.elapsed().as_secs_f64() };
        (accel, order)
    }

    /// The nearest intersection along o + t·d with t in (0, tmax).
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<Intersection> {
        if self.primitives.is_empty() {
            return None;
        }
        let (ray, prepared) = (obvhs_ray(o, d, tmax), geometry::Ray::new(o, d));
        let mut hit = RayHit::none();
        let found = self.bvh.ray_traverse(ray, &mut hit, |r, i| self.primitives[i].intersect(&prepared, r.tmin, r.tmax));
        found.then_some(Intersection { primitive: hit.primitive_id, t: hit.t })
    }

    /// Whether anything lies along o + t·d for t in (0, tmax); stops at the first hit.
    #[inline]
    pub fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool {
        if self.primitives.is_empty() {
            return false;
        }
        let (ray, prepared) = (obvhs_ray(o, d, tmax), geometry::Ray::new(o, d));
        !self.bvh.ray_traverse_miss(ray, |r, i| self.primitives[i].intersect(&prepared, r.tmin, r.tmax))
    }

    /// Bytes held by the BVH nodes and the primitives.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.bvh.nodes.as_slice()) + self.primitives.len() * std::mem::size_of::<Primitive>()
    }
}

/// obvhs 0.4 picks each slab's near plane by `direction < 0` but inverts -0.0 to a huge
/// *negative* number (`signum(-0.0) = -1`), so a ray with a -0.0 component (e.g. -Vec3::Z)
/// missed everything. Adding +0.0 turns -0.0 into +0.0 and changes nothing else.
fn obvhs_ray(o: Vec3, d: Vec3, tmax: f32) -> Ray {
    Ray::new(o.into(), (d + Vec3::ZERO).into(), 0.0, tmax)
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
        let (accel, order) = Accel::build(&prims);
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
            let (accel, _) = Accel::build(&[Primitive::Sphere { center: -2.0 * axis, radius: 0.5 }]);
            assert!(accel.intersect(Vec3::ZERO, -axis, f32::MAX).is_some(), "{}", -axis);
            assert!(accel.occluded(Vec3::ZERO, -axis, f32::MAX));
        }
    }
}
