//! The `.nbh` built-in functions as Rust, for generated code.
//!
//! Guarantees: nothing here panics or allocates, whatever the inputs (integer arithmetic wraps,
//! division by zero gives 0, `clamp` with crossed bounds returns the lower bound, NaN flows
//! through reals as IEEE 754 says and is caught by the actuator guard); results are
//! deterministic on one binary.

use crate::value::{Pose2, Vec2, Vec3};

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

/// `clamp` for reals without `f64::clamp`'s panic on crossed or NaN bounds.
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
pub fn int_abs(x: i64) -> i64 {
    x.wrapping_abs()
}

/// `ramp(x, a, b)`: 0 at or before `a`, 1 at or after `b`, linear in between (`a > b` falls).
#[inline]
pub fn ramp(x: f64, a: f64, b: f64) -> f64 {
    if a == b {
        return if x >= b { 1.0 } else { 0.0 };
    }
    clamp((x - a) / (b - a), 0.0, 1.0)
}

/// An angle in [−π, π).
#[inline]
pub fn wrap_angle(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (x + PI).rem_euclid(TAU) - PI
}

#[inline]
pub fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

#[inline]
pub fn lerp2(a: Vec2, b: Vec2, t: f64) -> Vec2 {
    a + (b - a) * t
}

#[inline]
pub fn lerp3(a: Vec3, b: Vec3, t: f64) -> Vec3 {
    a + (b - a) * t
}

#[inline]
pub fn norm2(v: Vec2) -> f64 {
    v.x.hypot(v.y)
}

#[inline]
pub fn norm3(v: Vec3) -> f64 {
    (v.x * v.x + v.y * v.y + v.z * v.z).sqrt()
}

#[inline]
pub fn dot2(a: Vec2, b: Vec2) -> f64 {
    a.x * b.x + a.y * b.y
}

#[inline]
pub fn dot3(a: Vec3, b: Vec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `v` rotated by `angle` (counter-clockwise, radians).
#[inline]
pub fn rotate(v: Vec2, angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// The direction of `v`, `atan2(v.y, v.x)`.
#[inline]
pub fn angle(v: Vec2) -> f64 {
    v.y.atan2(v.x)
}

#[inline]
pub fn pose2_from(position: Vec2, theta: f64) -> Pose2 {
    Pose2::new(position.x, position.y, theta)
}

/// The sign of a real: −1, 0 or 1 (0 for ±0, NaN stays NaN), unlike `f64::signum`.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn never_panics_on_edges() {
        assert_eq!(int_div(7, 0), 0);
        assert_eq!(int_div(i64::MIN, -1), i64::MIN);
        assert_eq!(int_rem(7, 0), 0);
        assert_eq!(clamp(5.0, 1.0, 0.0), 1.0);
        assert_eq!(int_clamp(5, 3, 1), 3);
        assert_eq!(int_abs(i64::MIN), i64::MIN);
    }

    #[test]
    fn values() {
        assert_eq!(ramp(0.5, 0.0, 1.0), 0.5);
        assert_eq!(ramp(2.0, 0.0, 1.0), 1.0);
        assert_eq!(ramp(0.5, 1.0, 0.0), 0.5);
        assert_eq!(ramp(1.0, 1.0, 1.0), 1.0);
        assert!((wrap_angle(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        let r = rotate(Vec2::new(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert!(r.x.abs() < 1e-12 && (r.y - 1.0).abs() < 1e-12);
        assert_eq!(angle(Vec2::new(0.0, 2.0)), std::f64::consts::FRAC_PI_2);
    }
}
