//! Planar odometry: the motion model that perception and localization use.
//!
//! The gait measures its own motion by forward kinematics: with the support foot fixed on the
//! ground, the trunk moves by the inverse of the foot's motion in the trunk frame. For foot poses
//! F_prev, F_cur (in the trunk frame) the trunk's increment, in the previous trunk frame, is
//! F_prev ∘ F_cur⁻¹.
//!
//! Guarantees: [`compose`] is the SE(2) product (associative, identity `Pose2::default()`),
//! headings stay wrapped to [−π, π), and [`Odometry`] is allocation-free and deterministic.

use nbh_runtime::Pose2;

use super::gait::wrap_angle;

/// `a ∘ b`: the pose `b`, given in the frame of `a`, expressed in `a`'s parent frame.
pub fn compose(a: Pose2, b: Pose2) -> Pose2 {
    let (s, c) = a.theta.sin_cos();
    Pose2 { x: a.x + c * b.x - s * b.y, y: a.y + s * b.x + c * b.y, theta: wrap_angle(a.theta + b.theta) }
}

/// The inverse pose: `compose(p, inverse(p))` is the identity.
pub fn inverse(p: Pose2) -> Pose2 {
    let (s, c) = p.theta.sin_cos();
    Pose2 { x: -(c * p.x + s * p.y), y: s * p.x - c * p.y, theta: wrap_angle(-p.theta) }
}

/// The trunk's increment while the support foot moved from `foot_prev` to `foot_cur` (both in
/// trunk coordinates) and stayed still on the ground.
pub fn support_increment(foot_prev: Pose2, foot_cur: Pose2) -> Pose2 {
    compose(foot_prev, inverse(foot_cur))
}

/// Accumulates odometry increments into a pose in the frame where integration started.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Odometry {
    pose: Pose2,
}

impl Odometry {
    /// Starts at the origin.
    pub fn new() -> Self {
        Odometry::default()
    }

    /// Adds one increment (in the current robot frame) and returns the accumulated pose.
    pub fn step(&mut self, increment: Pose2) -> Pose2 {
        self.pose = compose(self.pose, increment);
        self.pose
    }

    /// The accumulated pose.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Restarts at the origin.
    pub fn reset(&mut self) {
        self.pose = Pose2::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_inverse_identity() {
        let p = Pose2::new(0.3, -0.2, 1.1);
        let id = compose(p, inverse(p));
        assert!(id.x.abs() < 1e-15 && id.y.abs() < 1e-15 && id.theta.abs() < 1e-15);
        let q = Pose2::new(-0.1, 0.4, -2.5);
        let r = Pose2::new(0.05, 0.0, 0.3);
        let left = compose(compose(p, q), r);
        let right = compose(p, compose(q, r));
        assert!((left.x - right.x).abs() < 1e-12 && (left.theta - right.theta).abs() < 1e-12);
    }

    #[test]
    fn foot_moving_back_moves_trunk_forward() {
        let inc = support_increment(Pose2::new(0.02, 0.045, 0.0), Pose2::new(0.01, 0.045, 0.0));
        assert!((inc.x - 0.01).abs() < 1e-15 && inc.y.abs() < 1e-15);
        let turn = support_increment(Pose2::new(0.0, 0.0, 0.1), Pose2::new(0.0, 0.0, 0.05));
        assert!((turn.theta - 0.05).abs() < 1e-15);
        let mut odo = Odometry::new();
        for _ in 0..10 {
            odo.step(Pose2::new(0.01, 0.0, 0.0));
        }
        assert!((odo.pose().x - 0.1).abs() < 1e-12);
    }
}
