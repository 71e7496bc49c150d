//! Relaxing the joints before impact (paper, section 6): when a fall is detected, the stiffness
//! drops to zero within [`RELAX_TIME_S`] while the body takes a protective pose (knees bent, arms
//! in front), so the servos are not driven against the ground on impact.
//!
//! Guarantees: `falling` starts the motion; it is done (stiffness 0, lying pose) after
//! [`RELAX_TIME_S`] and stays relaxed while `falling` remains true; releasing `falling` returns to
//! the standing rest pose at full stiffness.

use super::{MotionOutput, Player, Sequence};
use crate::body::model::{RobotKind, RobotModel};
use crate::body::types::BodyPose;

/// Time from fall detection to fully relaxed joints, s.
pub const RELAX_TIME_S: f64 = 0.2;

/// The protective pose a relaxed robot lies in, and where the get-up sequences start.
pub fn lying_pose(stand: &BodyPose) -> BodyPose {
    let mut pose = *stand;
    for leg in [&mut pose.left_leg, &mut pose.right_leg] {
        leg.extension = 0.2;
        leg.pitch = -0.1;
        leg.foot_pitch = 0.0;
        leg.yaw = 0.0;
    }
    for arm in [&mut pose.left_arm, &mut pose.right_arm] {
        arm.pitch = -0.3;
        arm.extension = 0.3;
    }
    pose.trunk.yaw = 0.0;
    pose.trunk.pitch = 0.0;
    pose.trunk.roll = 0.0;
    pose
}

/// The relax motion component.
#[derive(Clone, Copy, Debug)]
pub struct RelaxMotion {
    player: Player,
}

impl RelaxMotion {
    /// Relaxing for the shipped KidSize model at base period `dt` (s).
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn new(dt: f64) -> Self {
        RelaxMotion::for_robot(RobotKind::KidSize, dt)
    }

    /// Relaxing for a shipped model.
    pub fn for_robot(robot: RobotKind, dt: f64) -> Self {
        RelaxMotion::with_model(robot.model(), dt)
    }

    /// Relaxing for any model.
    pub fn with_model(model: &RobotModel, dt: f64) -> Self {
        RelaxMotion { player: Player::new(model, dt, |stand| *stand) }
    }

    /// One step; `falling` is the attitude estimator's `fallen` flag.
    pub fn step(&mut self, falling: bool) -> MotionOutput {
        self.player.step(falling, |stand| Some(Sequence::new(*stand, 1.0).then(lying_pose(stand), RELAX_TIME_S, 0.0)))
    }
}
