//! Eight lanes of f32 (`F8`), of booleans (`M8`) and of 3-vectors (`V8`): the numbers of eight
//! paths in structure of arrays, for the interactions a wave takes eight at a time
//! (`crate::diffuse`). Each operation is the scalar one lane by lane, in the same order, as
//! glam's `Vec3` does it (its dot product left to right, `normalize` as a product with
//! 1 / length, `max` by `>`), so that a lane gets the bits the scalar code gets. The loops
//! compile to the render loop's vectors: 256-bit ones under AVX2 (`crate::isa`).

// Lane loops index every operand by the lane, one form for all of them.
#![allow(clippy::needless_range_loop)]

use glam::Vec3;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

pub const WIDTH: usize = 8;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F8(pub [f32; WIDTH]);

/// A lane's truth as all bits set or none, as the vector compares leave it: held as bytes,
/// each compare was packed to them and each select unpacked again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct M8(pub [u32; WIDTH]);

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V8 {
    pub x: F8,
    pub y: F8,
    pub z: F8,
}

macro_rules! lane_by_lane {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, r: F8) -> F8 {
                let mut o = [0.0; WIDTH];
                for l in 0..WIDTH {
                    o[l] = self.0[l] $op r.0[l];
                }
                F8(o)
            }
        }
    };
}
lane_by_lane!(Add, add, +);
lane_by_lane!(Sub, sub, -);
lane_by_lane!(Mul, mul, *);
lane_by_lane!(Div, div, /);

macro_rules! compare {
    ($f:ident, $op:tt) => {
        #[inline(always)]
        pub fn $f(self, r: F8) -> M8 {
            let mut o = [0; WIDTH];
            for l in 0..WIDTH {
                o[l] = M8::of(self.0[l] $op r.0[l]);
            }
            M8(o)
        }
    };
}

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        let mut o = self.0;
        for x in &mut o {
            *x = -*x;
        }
        F8(o)
    }
}

impl From<f32> for F8 {
    #[inline(always)]
    fn from(x: f32) -> F8 {
        F8([x; WIDTH])
    }
}

impl F8 {
    compare!(gt, >);
    compare!(ge, >=);
    compare!(lt, <);
    compare!(le, <=);
    compare!(eq, ==);

    #[inline(always)]
    pub fn splat(x: f32) -> F8 {
        F8([x; WIDTH])
    }

    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        let mut o = self.0;
        for x in &mut o {
            *x = x.sqrt();
        }
        F8(o)
    }

    #[inline(always)]
    pub fn abs(self) -> F8 {
        let mut o = self.0;
        for x in &mut o {
            *x = x.abs();
        }
        F8(o)
    }

    /// `f32::max` lane by lane (a NaN loses).
    #[inline(always)]
    pub fn max(self, r: F8) -> F8 {
        let mut o = self.0;
        for l in 0..WIDTH {
            o[l] = o[l].max(r.0[l]);
        }
        F8(o)
    }

    /// `f32::min` lane by lane (a NaN loses).
    #[inline(always)]
    pub fn min(self, r: F8) -> F8 {
        let mut o = self.0;
        for l in 0..WIDTH {
            o[l] = o[l].min(r.0[l]);
        }
        F8(o)
    }

    /// 1 with the sign of each lane (`1f32.copysign`).
    #[inline(always)]
    pub fn sign(self) -> F8 {
        let mut o = self.0;
        for x in &mut o {
            *x = 1f32.copysign(*x);
        }
        F8(o)
    }

    /// `f32::is_finite` as one compare of the magnitude (a NaN fails it).
    #[inline(always)]
    pub fn is_finite(self) -> M8 {
        self.abs().lt(F8::splat(f32::INFINITY))
    }

    #[inline(always)]
    pub fn is_infinite(self) -> M8 {
        self.abs().eq(F8::splat(f32::INFINITY))
    }

    /// `a` where `m`, else `b`.
    #[inline(always)]
    pub fn select(m: M8, a: F8, b: F8) -> F8 {
        let mut o = b.0;
        for l in 0..WIDTH {
            o[l] = f32::from_bits(m.0[l] & a.0[l].to_bits() | !m.0[l] & b.0[l].to_bits());
        }
        F8(o)
    }
}

impl M8 {
    #[inline(always)]
    pub fn of(b: bool) -> u32 {
        (b as u32).wrapping_neg()
    }

    #[inline(always)]
    pub fn splat(b: bool) -> M8 {
        M8([M8::of(b); WIDTH])
    }

    #[inline(always)]
    pub fn lane(&self, l: usize) -> bool {
        self.0[l] != 0
    }
}

impl BitAnd for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitand(self, r: M8) -> M8 {
        let mut o = self.0;
        for l in 0..WIDTH {
            o[l] &= r.0[l];
        }
        M8(o)
    }
}

impl BitOr for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitor(self, r: M8) -> M8 {
        let mut o = self.0;
        for l in 0..WIDTH {
            o[l] |= r.0[l];
        }
        M8(o)
    }
}

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        let mut o = self.0;
        for x in &mut o {
            *x = !*x;
        }
        M8(o)
    }
}

impl Add for V8 {
    type Output = V8;
    #[inline(always)]
    fn add(self, r: V8) -> V8 {
        V8 { x: self.x + r.x, y: self.y + r.y, z: self.z + r.z }
    }
}

impl Sub for V8 {
    type Output = V8;
    #[inline(always)]
    fn sub(self, r: V8) -> V8 {
        V8 { x: self.x - r.x, y: self.y - r.y, z: self.z - r.z }
    }
}

impl Neg for V8 {
    type Output = V8;
    #[inline(always)]
    fn neg(self) -> V8 {
        V8 { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// Each lane's vector times its lane's number, as `Vec3 * f32`.
impl Mul<F8> for V8 {
    type Output = V8;
    #[inline(always)]
    fn mul(self, s: F8) -> V8 {
        V8 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
}

/// Component by component, as `Vec3 * Vec3`.
impl Mul for V8 {
    type Output = V8;
    #[inline(always)]
    fn mul(self, r: V8) -> V8 {
        V8 { x: self.x * r.x, y: self.y * r.y, z: self.z * r.z }
    }
}

impl Div<F8> for V8 {
    type Output = V8;
    #[inline(always)]
    fn div(self, s: F8) -> V8 {
        V8 { x: self.x / s, y: self.y / s, z: self.z / s }
    }
}

impl V8 {
    pub const ZERO: V8 = V8 { x: F8([0.0; WIDTH]), y: F8([0.0; WIDTH]), z: F8([0.0; WIDTH]) };

    #[inline(always)]
    pub fn splat(v: Vec3) -> V8 {
        V8 { x: F8::splat(v.x), y: F8::splat(v.y), z: F8::splat(v.z) }
    }

    #[inline(always)]
    pub fn get(&self, l: usize) -> Vec3 {
        Vec3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }

    #[inline(always)]
    pub fn set(&mut self, l: usize, v: Vec3) {
        (self.x.0[l], self.y.0[l], self.z.0[l]) = (v.x, v.y, v.z);
    }

    #[inline(always)]
    pub fn dot(self, r: V8) -> F8 {
        self.x * r.x + self.y * r.y + self.z * r.z
    }

    #[inline(always)]
    pub fn length_squared(self) -> F8 {
        self.dot(self)
    }

    #[inline(always)]
    pub fn length(self) -> F8 {
        self.dot(self).sqrt()
    }

    #[inline(always)]
    pub fn cross(self, r: V8) -> V8 {
        V8 { x: self.y * r.z - r.y * self.z, y: self.z * r.x - r.z * self.x, z: self.x * r.y - r.x * self.y }
    }

    #[inline(always)]
    pub fn normalize(self) -> V8 {
        self * (F8::splat(1.0) / self.length())
    }

    #[inline(always)]
    pub fn abs(self) -> V8 {
        V8 { x: self.x.abs(), y: self.y.abs(), z: self.z.abs() }
    }

    /// Component by component by `>`, as glam's `Vec3::max`.
    #[inline(always)]
    pub fn max(self, r: V8) -> V8 {
        V8 {
            x: F8::select(self.x.gt(r.x), self.x, r.x),
            y: F8::select(self.y.gt(r.y), self.y, r.y),
            z: F8::select(self.z.gt(r.z), self.z, r.z),
        }
    }

    /// As glam's `Vec3::max_element`: max(max(x, y), z) by `>`.
    #[inline(always)]
    pub fn max_element(self) -> F8 {
        let xy = F8::select(self.x.gt(self.y), self.x, self.y);
        F8::select(xy.gt(self.z), xy, self.z)
    }

    /// Whether every component is zero, as `Vec3 == Vec3::ZERO`.
    #[inline(always)]
    pub fn is_zero(self) -> M8 {
        let zero = F8::splat(0.0);
        self.x.eq(zero) & self.y.eq(zero) & self.z.eq(zero)
    }

    #[inline(always)]
    pub fn select(m: M8, a: V8, b: V8) -> V8 {
        V8 { x: F8::select(m, a.x, b.x), y: F8::select(m, a.y, b.y), z: F8::select(m, a.z, b.z) }
    }
}
