//! Elementary functions in f32, inline and without branches that go either way, where libm's
//! are calls: the exponential and logarithm of the Ashikhmin–Shirley lobe and its sampler,
//! the sines and cosines of the samplers' maps, the arc tangent of the lat-long map. Each is
//! Cephes' range reduction and minimax polynomial (Moshier), within a few ulps of the exact
//! value (the tests below measure it against f64). Written branch-free, they compile into
//! vectors when called lane by lane in a loop (`crate::brdf::AshikhminShirley8`'s), and a
//! lane gets the bits the scalar code gets: what the renderer's lanes need to match its
//! one-path specification bit for bit.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, LOG2_E, PI};
use std::ops::{Add, Mul, Sub};

/// sin a and cos a for |a| ≤ π/4, by the minimax polynomials of Cephes' `sinf` and `cosf`
/// (within about an ulp there), inline where libm's `sincosf` reduces any argument and is a
/// call: that call was 1.8 % of a bunny render's time (docs/steps.md). Generic over the
/// number type so that the lanes of `crate::lanes::F8` evaluate the same polynomials,
/// operation for operation.
#[inline(always)]
pub(crate) fn sin_cos_quarter<T>(a: T) -> (T, T)
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<Output = T> + From<f32>,
{
    let k = T::from;
    let z = a * a;
    let s = ((k(-1.951_529_6e-4) * z + k(8.332_161e-3)) * z - k(1.666_665_5e-1)) * z * a + a;
    let c = ((k(2.443_315_7e-5) * z - k(1.388_731_6e-3)) * z + k(4.166_664_6e-2)) * z * z - k(0.5) * z + k(1.0);
    (s, c)
}

/// (sin, cos) of π t / 2 for t in [0, 1]: past t = 1/2 the sine and cosine of the
/// complement's angle, exact as 1 − t is there, swapped.
#[inline(always)]
pub(crate) fn sin_cos_half_pi(t: f32) -> (f32, f32) {
    let complement = t > 0.5;
    let (s, c) = sin_cos_quarter(FRAC_PI_2 * if complement { 1.0 - t } else { t });
    if complement { (c, s) } else { (s, c) }
}

/// The bounds of e^x's normal results: below the smallest normal number (libm gives
/// subnormals down to e^-103.9), and above 2^127.5, past which the reduction's 2^n would
/// overflow (f32's largest is e^88.72; what lies between is not needed here).
const EXP_MAX: f32 = 88.376;
const EXP_MIN: f32 = -87.336_54;

/// x = n ln 2 + r with |r| ≤ ln 2 / 2 (x within the bounds above), and e^r − 1: Cephes'
/// `expf` reduction (ln 2 in two parts, the first, 355/512, exact in its product with n) and
/// polynomial (its constant term, 0.500000012 in Cephes' decimals, is 1/2 in f32).
#[inline(always)]
fn exp_reduced(x: f32) -> (i32, f32) {
    // Round to the nearest integer by the magic number 1.5·2^23, whose ulp is 1: its bits then
    // count in integers too.
    const MAGIC: f32 = 12_582_912.0;
    // Not `clamp`, which keeps a NaN: the integer arithmetic below wants a number (the callers
    // return the NaN themselves).
    #[allow(clippy::manual_clamp)]
    let x = x.max(EXP_MIN).min(EXP_MAX);
    let k = x * LOG2_E + MAGIC;
    let n = k.to_bits() as i32 - MAGIC.to_bits() as i32;
    let nf = k - MAGIC;
    let r = x - nf * 0.693_359_4 + nf * 2.121_944_4e-4;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r + 1.666_666_5e-1)
        * r
        + 0.5;
    (n, p * (r * r) + r)
}

/// 2^n for n in [−126, 127], from its bits.
#[inline(always)]
fn two_to(n: i32) -> f32 {
    f32::from_bits(((n + 127) as u32) << 23)
}

/// e^x: 0 below `EXP_MIN`, ∞ above `EXP_MAX`, NaN for NaN.
#[inline(always)]
pub(crate) fn exp(x: f32) -> f32 {
    let (n, p) = exp_reduced(x);
    let y = (1.0 + p) * two_to(n);
    let y = if x < EXP_MIN { 0.0 } else { y };
    let y = if x > EXP_MAX { f32::INFINITY } else { y };
    if x.is_nan() { x } else { y }
}

/// e^x − 1, accurate to the last digits near 0, where e^x − 1 cancels.
#[inline(always)]
pub(crate) fn exp_m1(x: f32) -> f32 {
    let (n, p) = exp_reduced(x);
    let scale = two_to(n);
    // 2^n (e^r − 1) + (2^n − 1): for n = 0, e^r − 1 itself.
    let y = p * scale + (scale - 1.0);
    let y = if x < EXP_MIN { -1.0 } else { y };
    let y = if x > EXP_MAX { f32::INFINITY } else { y };
    if x.is_nan() { x } else { y }
}

/// ln x: −∞ at 0, NaN below it, ∞ at ∞.
#[inline(always)]
pub(crate) fn ln(x: f32) -> f32 {
    // A subnormal is scaled into the normal numbers first, so that its exponent bits count.
    let subnormal = x < f32::MIN_POSITIVE;
    let xs = if subnormal { x * 8_388_608.0 } else { x };
    let bits = xs.to_bits();
    // x = m 2^e with m in [1/√2, √2): m − 1 for the polynomial.
    let e = ((bits >> 23) & 0xff) as i32 - 127 - if subnormal { 23 } else { 0 };
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let high = m > std::f32::consts::SQRT_2;
    let (m, e) = if high { (0.5 * m, e + 1) } else { (m, e) };
    let f = m - 1.0;
    let z = f * f;
    let p = ((((((((7.037_683_6e-2 * f - 1.151_461e-1) * f + 1.167_699_9e-1) * f - 1.242_014_1e-1) * f
        + 1.424_932_3e-1)
        * f
        - 1.666_805_8e-1)
        * f
        + 2.000_071_4e-1)
        * f
        - 2.499_999_4e-1)
        * f
        + 3.333_333e-1)
        * f
        * z;
    let ef = e as f32;
    let y = p + -2.121_944_4e-4 * ef + -0.5 * z;
    let y = f + y + 0.693_359_4 * ef;
    let y = if x == f32::INFINITY { x } else { y };
    let y = if x == 0.0 { f32::NEG_INFINITY } else { y };
    if x < 0.0 || x.is_nan() { f32::NAN } else { y }
}

/// ln(1 + x), accurate to the last digits near 0 (Goldberg's correction: the logarithm of
/// the rounded u = 1 + x, times x / (u − 1)).
#[inline(always)]
pub(crate) fn ln_1p(x: f32) -> f32 {
    let u = 1.0 + x;
    let y = ln(u) * (x / (u - 1.0));
    let y = if u == f32::INFINITY { u } else { y };
    if u == 1.0 { x } else { y }
}

/// atan2(y, x) for finite arguments, in [−π, π] (0 for 0/0), inline: libm's `atan2f` (with
/// the `atanf` it calls, ~130 instructions) was 14 % of a render under an environment map,
/// whose every look-up takes two (docs/steps.md). The quotient's arc tangent by the range
/// reduction and minimax polynomial of Cephes' `atanf` (relative error within 2·10⁻⁷ there,
/// as libm's is within an ulp), the quadrant restored from the signs.
#[inline(always)]
pub(crate) fn atan2(y: f32, x: f32) -> f32 {
    if x == 0.0 && y == 0.0 {
        return 0.0;
    }
    // |y/x| into [0, tan π/8]: atan a = π/2 − atan(1/a) above tan 3π/8, and
    // π/4 + atan((a − 1)/(a + 1)) above tan π/8.
    let a = (y / x).abs();
    let (base, r) = if a > 2.414_213_6 {
        (FRAC_PI_2, -1.0 / a)
    } else if a > 0.414_213_57 {
        (FRAC_PI_4, (a - 1.0) / (a + 1.0))
    } else {
        (0.0, a)
    };
    let z = r * r;
    let atan_a = base + (((8.053_744_5e-2 * z - 1.387_768_6e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * r + r;
    // atan(y/x) has the quotient's sign; x < 0 turns it by π toward y's side.
    let t = if x < 0.0 { PI - atan_a } else { atan_a };
    t.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The largest error of `f` against `exact` over `xs`, in units of f32's spacing at the
    /// exact value (its ulp, or the smallest normal's where the value is below it).
    fn worst_ulps(xs: impl Iterator<Item = f32>, f: impl Fn(f32) -> f32, exact: impl Fn(f64) -> f64) -> f64 {
        xs.map(|x| {
            let e = exact(x as f64);
            let ulp = (e.abs().max(f32::MIN_POSITIVE as f64) as f32).to_bits();
            let spacing = (f32::from_bits(ulp + 1) - f32::from_bits(ulp)) as f64;
            ((f(x) as f64 - e) / spacing).abs()
        })
        .fold(0.0, f64::max)
    }

    /// Random arguments over `range`: half of them evenly, half by the logarithm of their
    /// magnitude (down to 1e-12 of it), where the small values' last digits are at stake.
    fn arguments(range: std::ops::Range<f32>, seed: u64) -> impl Iterator<Item = f32> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..200_000).map(move |k| {
            let x = rng.random_range(range.clone());
            if k % 2 == 0 { x } else { x.signum() * 10f32.powf(rng.random_range(-12.0..0.0)) * x.abs().max(1.0) }
        })
    }

    /// Within 2 ulp of 1 (2.4e-7) of the true sine and cosine over the whole quarter range,
    /// and exact at 0.
    #[test]
    fn sin_cos_quarter_matches_f64_trigonometry() {
        let n = 100_000;
        let mut worst = 0.0f64;
        for k in -n..=n {
            let a = FRAC_PI_4 * k as f32 / n as f32;
            let (s, c) = sin_cos_quarter(a);
            let (s64, c64) = (a as f64).sin_cos();
            worst = worst.max((s as f64 - s64).abs()).max((c as f64 - c64).abs());
        }
        assert!(worst < 2.4e-7, "{worst:e}");
        assert_eq!(sin_cos_quarter(0.0), (0.0, 1.0));
    }

    /// Over the quarter turn, within 2.4e-7 as `sin_cos_quarter` is, and exact at both ends.
    /// (Broken on purpose, the complement's sine and cosine left unswapped, this fails.)
    #[test]
    fn sin_cos_half_pi_matches_f64_trigonometry() {
        let n = 100_000;
        let mut worst = 0.0f64;
        for k in 0..=n {
            let t = k as f32 / n as f32;
            let (s, c) = sin_cos_half_pi(t);
            let (s64, c64) = (std::f64::consts::FRAC_PI_2 * t as f64).sin_cos();
            worst = worst.max((s as f64 - s64).abs()).max((c as f64 - c64).abs());
        }
        assert!(worst < 2.4e-7, "{worst:e}");
        assert_eq!(sin_cos_half_pi(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_half_pi(1.0), (1.0, 0.0));
    }

    /// e^x within 2 ulps over the whole normal range, exact at 0, and its limits. (Broken on
    /// purpose, the reduction's second part of ln 2 left out, this fails.)
    #[test]
    fn exp_is_within_two_ulps() {
        let worst = worst_ulps(arguments(EXP_MIN..EXP_MAX, 1), exp, f64::exp);
        assert!(worst <= 2.0, "{worst} ulps");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp(-200.0), 0.0);
        assert_eq!(exp(f32::INFINITY), f32::INFINITY);
        assert_eq!(exp(100.0), f32::INFINITY);
        assert!(exp(f32::NAN).is_nan());
    }

    /// e^x − 1 within 2 ulps of its value, however small: at x = 1e-12 it is x, where
    /// e^x − 1 in f32 is 0. (Broken on purpose, computed as `exp(x) - 1.0`, this fails.)
    #[test]
    fn exp_m1_is_within_two_ulps_near_zero_too() {
        let worst = worst_ulps(arguments(-30.0..EXP_MAX, 2), exp_m1, f64::exp_m1);
        assert!(worst <= 2.0, "{worst} ulps");
        assert_eq!(exp_m1(0.0), 0.0);
        assert_eq!(exp_m1(-1e-12), -1e-12);
        assert_eq!(exp_m1(f32::NEG_INFINITY), -1.0);
        assert_eq!(exp_m1(f32::INFINITY), f32::INFINITY);
        assert!(exp_m1(f32::NAN).is_nan());
    }

    /// ln x within 2 ulps over every magnitude, subnormals included, and its limits.
    /// (Broken on purpose, the subnormals' exponent left unadjusted, this fails.)
    #[test]
    fn ln_is_within_two_ulps() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let xs = (0..200_000).map(|_| f32::from_bits(rng.random_range(1..f32::INFINITY.to_bits())));
        let worst = worst_ulps(xs, ln, f64::ln);
        assert!(worst <= 2.0, "{worst} ulps");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f32::NEG_INFINITY);
        assert_eq!(ln(f32::INFINITY), f32::INFINITY);
        assert!(ln(-1.0).is_nan() && ln(f32::NAN).is_nan());
    }

    /// ln(1 + x) within 3 ulps of its value over (−1, ∞), however small x. (Broken on purpose,
    /// computed as `ln(1.0 + x)`, this fails.)
    #[test]
    fn ln_1p_is_within_three_ulps_near_zero_too() {
        let worst = worst_ulps(arguments(-1.0..1e6, 4).filter(|&x| x > -1.0), ln_1p, f64::ln_1p);
        assert!(worst <= 3.0, "{worst} ulps");
        assert_eq!(ln_1p(0.0), 0.0);
        assert_eq!(ln_1p(-1e-12), -1e-12);
        assert_eq!(ln_1p(-1.0), f32::NEG_INFINITY);
        assert_eq!(ln_1p(f32::INFINITY), f32::INFINITY);
    }

    /// The inline atan2 against f64's on random arguments of every sign and scale and on the
    /// axes and their signed zeros: within 4·10⁻⁷ rad of the exact angle everywhere, and the
    /// exact quadrant angles on the axes. The bound: near ±π an ulp is 2.4·10⁻⁷, and there the
    /// angle is π − atan(|y/x|), whose f32 π is 8.7·10⁻⁸ off and whose difference rounds
    /// once more (2.8·10⁻⁷ at worst over these 200,000; libm's `atan2f` is within an ulp).
    /// (Broken on purpose, the quadrant turn for x < 0 left out or the middle reduction
    /// without its π/4, this fails.)
    #[test]
    fn atan2_is_libm_s_to_within_its_rounding() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(2);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let scale = |rng: &mut rand::rngs::StdRng| 10f32.powf(rng.random_range(-6.0..6.0));
            let (mut y, mut x) = (rng.random_range(-1.0f32..1.0), rng.random_range(-1.0f32..1.0));
            if k % 2 == 0 {
                (y, x) = (y * scale(&mut rng), x * scale(&mut rng));
            }
            let exact = (y as f64).atan2(x as f64);
            worst = worst.max((atan2(y, x) as f64 - exact).abs());
        }
        assert!(worst < 4e-7, "worst error {worst:e} rad");
        for (y, x, angle) in [
            (0.0, 1.0, 0.0),
            (-0.0, 1.0, -0.0),
            (1.0, 0.0, FRAC_PI_2),
            (-1.0, 0.0, -FRAC_PI_2),
            (1.0, -0.0, FRAC_PI_2),
            (0.0, -1.0, PI),
            (-0.0, -1.0, -PI),
            (0.0, 0.0, 0.0),
        ] {
            assert_eq!(atan2(y, x).to_bits(), angle.to_bits(), "atan2({y}, {x})");
        }
    }
}
