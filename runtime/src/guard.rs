//! Keeps non-finite values away from physical actuators (semantics §5).
//!
//! Guarantees: [`guard_finite`] returns `new` only if every component is finite; otherwise it
//! returns `prev` and counts one fault. No allocation, no panics.

use crate::value::{Pose2, Vec2, Vec3};

/// The number of non-finite actuator values held back, reported by `Program::faults`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultCounter {
    count: u64,
}

impl FaultCounter {
    /// No faults yet.
    pub const fn new() -> Self {
        Self { count: 0 }
    }
    /// Faults counted so far.
    pub fn count(&self) -> u64 {
        self.count
    }
    /// Counts one more fault.
    pub fn record(&mut self) {
        self.count = self.count.saturating_add(1);
    }
}

/// A value whose components can be checked for finiteness.
pub trait Finite: Copy {
    /// True if no component is NaN or infinite.
    fn all_finite(&self) -> bool;
}

impl Finite for f64 {
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}
impl Finite for Vec2 {
    fn all_finite(&self) -> bool {
        self.iter().all(|c| c.is_finite())
    }
}
impl Finite for Vec3 {
    fn all_finite(&self) -> bool {
        self.iter().all(|c| c.is_finite())
    }
}
impl Finite for Pose2 {
    fn all_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// `new` if it is finite, else `prev` with one fault counted.
#[inline]
pub fn guard_finite<T: Finite>(prev: T, new: T, faults: &mut FaultCounter) -> T {
    if new.all_finite() {
        new
    } else {
        faults.record();
        prev
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_passes_non_finite_holds_and_counts() {
        let mut f = FaultCounter::new();
        assert_eq!(guard_finite(1.0, 2.0, &mut f), 2.0);
        assert_eq!(f.count(), 0);
        assert_eq!(guard_finite(1.0, f64::NAN, &mut f), 1.0);
        assert_eq!(guard_finite(1.0, f64::INFINITY, &mut f), 1.0);
        let v = Vec3::new(0.1, 0.2, 0.3);
        assert_eq!(guard_finite(v, Vec3::new(0.0, f64::NAN, 0.0), &mut f), v);
        let p = Vec2::new(1.0, 1.0);
        assert_eq!(guard_finite(p, Vec2::new(f64::NEG_INFINITY, 0.0), &mut f), p);
        let pose = Pose2::new(1.0, 2.0, 3.0);
        assert_eq!(guard_finite(pose, Pose2::new(0.0, 0.0, f64::NAN), &mut f), pose);
        assert_eq!(f.count(), 5);
    }
}
