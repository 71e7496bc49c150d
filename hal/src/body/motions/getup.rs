//! Getting up after a fall (paper, section 6): sequences from the prone and the supine posture,
//! built from sinusoidal trajectories between keyframes.
//!
//! Both start from the lying pose that [`super::RelaxMotion`] leaves the robot in and end in the
//! gait's standing pose. Supine: arms push back, sit up, pull the legs in, lean over the feet,
//! stand. Prone: arms forward, push the trunk up, pull the knees under the body, squat, stand.
//!
//! Guarantees: a trigger starts a get-up only when the posture is Prone or Supine (the posture is
//! latched at the start); otherwise the motion stays idle and reports `active = false`.

use super::relax::lying_pose;
use super::{MotionOutput, Player, Sequence};
use crate::body::model::{RobotKind, RobotModel};
use crate::body::types::{BodyPose, Posture};

/// The get-up motion component.
#[derive(Clone, Copy, Debug)]
pub struct GetupMotion {
    player: Player,
}

impl GetupMotion {
    /// Get-up sequences for the shipped KidSize model at base period `dt` (s).
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn new(dt: f64) -> Self {
        GetupMotion::for_robot(RobotKind::KidSize, dt)
    }

    /// Get-up sequences for a shipped model.
    pub fn for_robot(robot: RobotKind, dt: f64) -> Self {
        GetupMotion::with_model(robot.model(), dt)
    }

    /// Get-up sequences for any model.
    pub fn with_model(model: &RobotModel, dt: f64) -> Self {
        GetupMotion { player: Player::new(model, dt, lying_pose) }
    }

    /// One step: `trigger` starts the sequence for `posture` (Prone or Supine).
    pub fn step(&mut self, trigger: bool, posture: Posture) -> MotionOutput {
        self.player.step(trigger, |stand| getup_sequence(stand, posture))
    }

    /// The keyframe sequence for a posture, if there is one (for inspection and tests).
    pub fn sequence(&self, posture: Posture) -> Option<Sequence> {
        getup_sequence(&self.player.stand(), posture)
    }
}

/// A symmetric pose: legs and arms given for the left side, mirrored to the right.
fn symmetric(mut pose: BodyPose) -> BodyPose {
    pose.right_leg = pose.left_leg.mirrored();
    pose.right_arm = pose.left_arm.mirrored();
    pose
}

fn getup_sequence(stand: &BodyPose, posture: Posture) -> Option<Sequence> {
    let lying = lying_pose(stand);
    match posture {
        Posture::Supine => {
            let mut prepare = lying;
            prepare.left_leg.extension = 0.05;
            prepare.left_leg.pitch = 0.0;
            prepare.left_arm.pitch = 0.6;
            prepare.left_arm.extension = 0.1;
            let mut sit = prepare;
            sit.left_arm.pitch = 1.3;
            sit.trunk.pitch = 0.9;
            sit.left_leg.pitch = -1.2;
            let mut tuck = sit;
            tuck.left_leg.extension = 0.55;
            tuck.left_leg.pitch = -0.85;
            tuck.left_arm.pitch = 1.5;
            tuck.left_arm.extension = 0.05;
            let mut over = tuck;
            over.trunk.pitch = 1.1;
            over.left_leg.pitch = -0.4;
            over.left_leg.foot_pitch = 0.3;
            over.left_arm.pitch = -1.0;
            Some(
                Sequence::new(lying, 1.0)
                    .then(symmetric(prepare), 0.4, 1.0)
                    .then(symmetric(sit), 0.5, 1.0)
                    .then(symmetric(tuck), 0.5, 1.0)
                    .then(symmetric(over), 0.6, 1.0)
                    .then(*stand, 0.8, 1.0)
                    .then(*stand, 0.3, 1.0),
            )
        }
        Posture::Prone => {
            let mut arms = lying;
            arms.left_leg.extension = 0.05;
            arms.left_leg.pitch = 0.0;
            arms.left_arm.pitch = -1.5;
            arms.left_arm.extension = 0.1;
            let mut push = arms;
            push.left_arm.pitch = -1.2;
            push.left_arm.extension = 0.0;
            push.left_leg.pitch = -0.6;
            push.trunk.pitch = 0.5;
            let mut knees = push;
            knees.left_leg.pitch = -0.9;
            knees.left_leg.extension = 0.5;
            knees.left_leg.foot_pitch = -0.5;
            knees.left_arm.pitch = -1.0;
            let mut squat = knees;
            squat.trunk.pitch = 0.6;
            squat.left_leg.pitch = -0.5;
            squat.left_leg.extension = 0.55;
            squat.left_leg.foot_pitch = 0.2;
            squat.left_arm.pitch = -0.6;
            Some(
                Sequence::new(lying, 1.0)
                    .then(symmetric(arms), 0.4, 1.0)
                    .then(symmetric(push), 0.5, 1.0)
                    .then(symmetric(knees), 0.6, 1.0)
                    .then(symmetric(squat), 0.6, 1.0)
                    .then(*stand, 0.8, 1.0)
                    .then(*stand, 0.3, 1.0),
            )
        }
        Posture::Upright | Posture::Falling | Posture::Side => None,
    }
}
