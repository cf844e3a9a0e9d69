//! The node test in the host's widest vectors: a BVH node's eight child boxes in one 256-bit
//! test where the CPU has AVX2, in two 128-bit halves elsewhere. The render loop's copy for
//! each instruction set (`crate::isa`) names its test by type (`NodeTest`), since code that
//! uses 256-bit intrinsics must not run, or even be inlined, where the CPU lacks them.
//!
//! Both compute the same bits, operation for operation (`Node::intersect`'s sums, products,
//! minima and maxima, each exactly rounded), so a ray visits the same nodes under either.
//! glam's `Vec4` has no 256-bit form, and the same test over `[f32; 8]` left LLVM to gather
//! the mask lane by lane (docs/steps.md): hence the intrinsics.

use super::bvh8::{BoxRay, Node, WIDTH};

/// How a traversal tests a node's children against a ray: which the ray's (0, tmax) overlaps
/// (a mask, bit i for slot i) and where it enters each. (`Node` and `BoxRay` are public in
/// name only: their module is private to `accel`.)
pub trait NodeTest: Copy {
    fn test(self, node: &Node, r: &BoxRay, tmax: f32) -> (u32, [f32; WIDTH]);
}

/// The test in 128-bit halves, for any CPU (`Node::intersect`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Halves;

impl NodeTest for Halves {
    #[inline(always)]
    fn test(self, node: &Node, r: &BoxRay, tmax: f32) -> (u32, [f32; WIDTH]) {
        node.intersect(r, tmax)
    }
}

/// The test in one 256-bit vector. Made only where the CPU has AVX2 (`Avx2::new`), so that
/// holding one is the proof its intrinsics may run.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    /// The test, if this CPU has AVX2.
    pub fn new() -> Option<Self> {
        is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }

    /// The test, for a caller that has checked the CPU already.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    pub unsafe fn new_unchecked() -> Self {
        Avx2(())
    }
}

#[cfg(target_arch = "x86_64")]
impl NodeTest for Avx2 {
    #[inline(always)]
    fn test(self, node: &Node, r: &BoxRay, tmax: f32) -> (u32, [f32; WIDTH]) {
        use std::arch::x86_64::*;
        // SAFETY: an `Avx2` exists only on a CPU with AVX2 (`Avx2::new`). Each bound array is
        // eight consecutive f32 (two `Vec4`s), read unaligned.
        unsafe {
            let bounds = node.bounds.as_ptr() as *const f32;
            let plane = |k: usize| _mm256_loadu_ps(bounds.add(WIDTH * k));
            let slab = |axis: usize| {
                let (o, inv) = (_mm256_set1_ps(r.o[axis].x), _mm256_set1_ps(r.inv[axis].x));
                let near = _mm256_mul_ps(_mm256_sub_ps(plane(r.near[axis]), o), inv);
                let far = _mm256_mul_ps(_mm256_sub_ps(plane(r.far[axis]), o), inv);
                (near, far)
            };
            let (x, y, z) = (slab(0), slab(1), slab(2));
            // The same order of operands as `Node::intersect`'s `max` and `min`, whose
            // instructions these are, so that NaNs (which finite rays never make) would too.
            let t_enter = _mm256_max_ps(_mm256_max_ps(_mm256_max_ps(x.0, y.0), z.0), _mm256_setzero_ps());
            let t_exit = _mm256_mul_ps(
                _mm256_min_ps(_mm256_min_ps(_mm256_min_ps(x.1, y.1), z.1), _mm256_set1_ps(tmax)),
                _mm256_set1_ps(super::bvh8::FAR_SLACK),
            );
            let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(t_enter, t_exit)) as u32;
            let mut enter = [0.0; WIDTH];
            _mm256_storeu_ps(enter.as_mut_ptr(), t_enter);
            (mask, enter)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use rand::{Rng, SeedableRng};

    /// Both tests give the same mask and the same entry distances, bit for bit, on random
    /// boxes and rays, among them empty slots, flat boxes, rays along an axis (a reciprocal
    /// clamped to ±f32::MAX), origins on a box's plane and rays through a box's edge. (Broken
    /// on purpose, the vector test's far slack left out or its planes swapped, this fails.)
    #[test]
    fn the_256_bit_node_test_is_the_128_bit_one() {
        let Some(avx2) = Avx2::new() else { return };
        let mut rng = rand::rngs::StdRng::seed_from_u64(25);
        let coordinate = |rng: &mut rand::rngs::StdRng| -> f32 {
            match rng.random_range(0..8) {
                0 => 0.0,
                1 => 1.0,
                _ => rng.random_range(-2.0..2.0),
            }
        };
        for _ in 0..20_000 {
            let mut node = Node::empty();
            for slot in 0..WIDTH {
                if rng.random_range(0..4) == 0 {
                    continue;
                }
                for axis in 0..3 {
                    let (a, b) = (coordinate(&mut rng), coordinate(&mut rng));
                    *node.bound_mut(axis, slot) = a.min(b);
                    *node.bound_mut(3 + axis, slot) = a.max(b);
                }
            }
            let o = Vec3::new(coordinate(&mut rng), coordinate(&mut rng), coordinate(&mut rng));
            let mut d = Vec3::new(coordinate(&mut rng), coordinate(&mut rng), coordinate(&mut rng));
            if rng.random_range(0..2) == 0 && node.child_box(0).min.x.is_finite() {
                // Through a point on an edge of slot 0's box, where entry and exit meet and
                // only the far slack keeps it hit.
                let (lo, hi) = (Vec3::from(node.child_box(0).min), Vec3::from(node.child_box(0).max));
                let mut q = lo + (hi - lo) * rng.random::<f32>();
                q.x = if rng.random() { lo.x } else { hi.x };
                q.y = if rng.random() { lo.y } else { hi.y };
                d = q - o;
            }
            let tmax = if rng.random_range(0..2) == 0 { f32::INFINITY } else { rng.random_range(0.0..4.0) };
            let r = BoxRay::new(o, d);
            let (a, b) = (Halves.test(&node, &r, tmax), avx2.test(&node, &r, tmax));
            assert_eq!(a.0, b.0, "masks, ray {o} {d}");
            for slot in 0..WIDTH {
                assert_eq!(a.1[slot].to_bits(), b.1[slot].to_bits(), "slot {slot}, ray {o} {d}");
            }
        }
    }
}
