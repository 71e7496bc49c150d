//! The arithmetic of every `.nbh` built-in function, in one place.
//!
//! Generated code calls these through `nbh_runtime::builtins` (which wraps the vector ones for
//! nalgebra types), the compiler's constant folder calls them directly, and the hal's gait calls
//! [`wrap_angle`]; so a constant `wrap_angle(PI)` folds to the very bits the robot computes.
//! Vectors are plain arrays here (`[x, y]`, `[x, y, z]`) so that this crate needs no dependency.
//!
//! Guarantees: nothing here panics or allocates, whatever the inputs: integer arithmetic wraps,
//! division by zero gives 0, `clamp` with crossed bounds returns the lower bound, NaN flows
//! through reals as IEEE 754 says. Results are deterministic on one platform; the transcendental
//! functions (`sin`, `exp`, ...) are the platform's `libm`, so a cross-compiled robot may differ
//! from the build machine in their last bit.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

use std::f64::consts::{PI, TAU};

/// Integer division that never panics: `x / 0 == 0`, `i64::MIN / -1` wraps.
#[inline]
pub fn int_div(x: i64, y: i64) -> i64 {
    if y == 0 { 0 } else { x.wrapping_div(y) }
}

/// Integer remainder that never panics: `x % 0 == 0`.
#[inline]
pub fn int_rem(x: i64, y: i64) -> i64 {
    if y == 0 { 0 } else { x.wrapping_rem(y) }
}

/// `min` of reals (IEEE `minNum`: a NaN argument gives the other one).
#[inline]
pub fn min(a: f64, b: f64) -> f64 {
    a.min(b)
}

/// `max` of reals (IEEE `maxNum`: a NaN argument gives the other one).
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    a.max(b)
}

#[inline]
pub fn int_min(a: i64, b: i64) -> i64 {
    a.min(b)
}

#[inline]
pub fn int_max(a: i64, b: i64) -> i64 {
    a.max(b)
}

/// `clamp` for reals without `f64::clamp`'s panic on crossed or NaN bounds: crossed bounds give
/// `lo`, a NaN `x` stays NaN.
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo || hi < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// `clamp` for ints; crossed bounds give `lo`.
#[inline]
pub fn int_clamp(x: i64, lo: i64, hi: i64) -> i64 {
    if x < lo || hi < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

#[inline]
pub fn abs(x: f64) -> f64 {
    x.abs()
}

/// `abs` of an int; `i64::MIN` wraps to itself.
#[inline]
pub fn int_abs(x: i64) -> i64 {
    x.wrapping_abs()
}

/// The sign of a real: −1, 0 or 1 (±0 stays ±0, NaN stays NaN), unlike `f64::signum`.
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

/// The sign of an int: −1, 0 or 1.
#[inline]
pub fn int_sign(x: i64) -> i64 {
    x.signum()
}

#[inline]
pub fn sqrt(x: f64) -> f64 {
    x.sqrt()
}

#[inline]
pub fn sin(x: f64) -> f64 {
    x.sin()
}

#[inline]
pub fn cos(x: f64) -> f64 {
    x.cos()
}

#[inline]
pub fn tan(x: f64) -> f64 {
    x.tan()
}

#[inline]
pub fn asin(x: f64) -> f64 {
    x.asin()
}

#[inline]
pub fn acos(x: f64) -> f64 {
    x.acos()
}

#[inline]
pub fn atan(x: f64) -> f64 {
    x.atan()
}

/// The angle of the point (x, y): `atan2(y, x)`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

#[inline]
pub fn exp(x: f64) -> f64 {
    x.exp()
}

/// The natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    x.ln()
}

#[inline]
pub fn floor(x: f64) -> f64 {
    x.floor()
}

/// Rounds half away from zero.
#[inline]
pub fn round(x: f64) -> f64 {
    x.round()
}

/// √(x² + y²) without overflow in between.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    x.hypot(y)
}

/// An angle in [−π, π): `wrap_angle(π) == −π`, and `x` is only ever moved by multiples of 2π
/// (up to the rounding of `x + π`).
#[inline]
pub fn wrap_angle(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(TAU) - PI;
    // `rem_euclid` rounds up to 2π for tiny negative remainders, which would give +π.
    if y >= PI { y - TAU } else { y }
}

/// `ramp(x, a, b)`: 0 at or before `a`, 1 at or after `b`, linear in between (`a > b` falls);
/// `a == b` is a step at `b`.
#[inline]
pub fn ramp(x: f64, a: f64, b: f64) -> f64 {
    if a == b {
        return if x >= b { 1.0 } else { 0.0 };
    }
    clamp((x - a) / (b - a), 0.0, 1.0)
}

/// `a + (b − a)·t`; `t` is not clamped.
#[inline]
pub fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

/// [`lerp`] per component.
#[inline]
pub fn lerp2(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [lerp(a[0], b[0], t), lerp(a[1], b[1], t)]
}

/// [`lerp`] per component.
#[inline]
pub fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [lerp(a[0], b[0], t), lerp(a[1], b[1], t), lerp(a[2], b[2], t)]
}

/// The length of a `vec2`.
#[inline]
pub fn norm2(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// The length of a `vec3`.
#[inline]
pub fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[inline]
pub fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[inline]
pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `v` rotated by `angle` (counter-clockwise, radians).
#[inline]
pub fn rotate(v: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The direction of `v`, `atan2(v.y, v.x)`.
#[inline]
pub fn angle(v: [f64; 2]) -> f64 {
    v[1].atan2(v[0])
}

/// `real(i)`: the nearest real (ints beyond 2⁵³ round).
#[inline]
pub fn to_real(i: i64) -> f64 {
    i as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn never_panics_on_edges() {
        assert_eq!(int_div(7, 0), 0);
        assert_eq!(int_div(i64::MIN, -1), i64::MIN);
        assert_eq!(int_rem(7, 0), 0);
        assert_eq!(int_rem(i64::MIN, -1), 0);
        assert_eq!(clamp(5.0, 1.0, 0.0), 1.0);
        assert_eq!(int_clamp(5, 3, 1), 3);
        assert_eq!(int_abs(i64::MIN), i64::MIN);
        assert!(clamp(f64::NAN, 0.0, 1.0).is_nan());
    }

    #[test]
    fn values() {
        assert_eq!(ramp(0.5, 0.0, 1.0), 0.5);
        assert_eq!(ramp(2.0, 0.0, 1.0), 1.0);
        assert_eq!(ramp(0.5, 1.0, 0.0), 0.5);
        assert_eq!(ramp(1.0, 1.0, 1.0), 1.0);
        assert_eq!(ramp(0.9, 1.0, 1.0), 0.0);
        let r = rotate([1.0, 0.0], std::f64::consts::FRAC_PI_2);
        assert!(r[0].abs() < 1e-12 && (r[1] - 1.0).abs() < 1e-12);
        assert_eq!(angle([0.0, 2.0]), std::f64::consts::FRAC_PI_2);
        assert_eq!(sign(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(sign(-3.0), -1.0);
        assert!(sign(f64::NAN).is_nan());
    }

    #[test]
    fn wrap_angle_is_in_minus_pi_to_pi() {
        assert_eq!(wrap_angle(PI), -PI);
        assert_eq!(wrap_angle(-PI), -PI);
        assert!((wrap_angle(3.0 * PI) + PI).abs() < 1e-12);
        assert_eq!(wrap_angle(0.0), 0.0);
        // Just below −π, x + π is a tiny negative number whose remainder rounds up to 2π.
        let below = f64::from_bits((-PI).to_bits() + 1);
        assert_eq!(((below + PI).rem_euclid(TAU) - PI), PI, "the rounding this function corrects");
        assert_eq!(wrap_angle(below), -PI);
        let mut x = -1e6;
        while x < 1e6 {
            let y = wrap_angle(x);
            assert!((-PI..PI).contains(&y), "wrap_angle({x}) = {y}");
            x += 0.618_033_988_7 * 31.0;
        }
        assert!(wrap_angle(f64::NAN).is_nan());
        assert!(wrap_angle(f64::INFINITY).is_nan());
    }
}
