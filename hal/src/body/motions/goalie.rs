//! Goalkeeper motions (paper, section 6): diving to either side and bending forward with spread
//! arms.
//!
//! A dive collapses the leg on the diving side, pushes with the other, raises the arms, softens
//! the joints for the impact and ends lying on that side (`done`; the robot then gets up). The
//! bend lowers the body with spread legs and arms, holds for [`BEND_HOLD_S`] and returns to standing.
//! A right dive is the mirror image of a left dive.
//!
//! Guarantees: [`GoalieMotion::Idle`] never starts anything; the motion is latched at the start.

use super::kick::mirror_sequence;
use super::{MotionOutput, Player, Sequence};
use crate::body::model::{RobotKind, RobotModel};
use crate::body::types::BodyPose;

/// Time the bend holds its pose, s.
pub const BEND_HOLD_S: f64 = 1.5;

/// Which goalie motion to perform.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum GoalieMotion {
    /// No motion.
    #[default]
    Idle,
    DiveLeft,
    DiveRight,
    /// Bend forward with spread arms (for balls straight at the goalie).
    BendForward,
}

/// The goalie motion component.
#[derive(Clone, Copy, Debug)]
pub struct GoalieMotions {
    player: Player,
}

impl GoalieMotions {
    /// Goalie motions for the shipped KidSize model at base period `dt` (s).
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn new(dt: f64) -> Self {
        GoalieMotions::for_robot(RobotKind::KidSize, dt)
    }

    /// Goalie motions for a shipped model.
    pub fn for_robot(robot: RobotKind, dt: f64) -> Self {
        GoalieMotions::with_model(robot.model(), dt)
    }

    /// Goalie motions for any model.
    pub fn with_model(model: &RobotModel, dt: f64) -> Self {
        GoalieMotions { player: Player::new(model, dt, |stand| *stand) }
    }

    /// One step: `trigger` starts `motion`.
    pub fn step(&mut self, trigger: bool, motion: GoalieMotion) -> MotionOutput {
        self.player.step(trigger, |stand| goalie_sequence(stand, motion))
    }

    /// The keyframe sequence of a motion (for inspection and tests).
    pub fn sequence(&self, motion: GoalieMotion) -> Option<Sequence> {
        goalie_sequence(&self.player.stand(), motion)
    }
}

fn goalie_sequence(stand: &BodyPose, motion: GoalieMotion) -> Option<Sequence> {
    match motion {
        GoalieMotion::Idle => None,
        GoalieMotion::DiveLeft => Some(dive_left(stand)),
        GoalieMotion::DiveRight => Some(mirror_sequence(&dive_left(&stand.mirrored()))),
        GoalieMotion::BendForward => {
            let mut bend = *stand;
            for leg in [&mut bend.left_leg, &mut bend.right_leg] {
                leg.extension = 0.45;
                leg.pitch = -0.35;
            }
            bend.left_leg.roll = 0.2;
            bend.right_leg.roll = -0.2;
            bend.trunk.pitch = 0.8;
            bend.left_arm = crate::body::types::ArmPose { roll: 1.3, pitch: -0.5, extension: 0.0 };
            bend.right_arm = bend.left_arm.mirrored();
            Some(Sequence::new(*stand, 1.0).then(bend, 0.4, 1.0).then(bend, BEND_HOLD_S, 1.0).then(*stand, 0.6, 1.0))
        }
    }
}

fn dive_left(stand: &BodyPose) -> Sequence {
    let mut push = *stand;
    push.left_leg.extension = 0.4;
    push.left_leg.roll = 0.3;
    // The right foot moves right relative to the trunk: it pushes the body to the left.
    push.right_leg.roll = -0.35;
    push.left_arm.roll = 1.2;
    push.left_arm.extension = 0.0;
    push.right_arm.roll = -0.9;
    let mut fall = push;
    fall.left_arm.roll = 2.4;
    fall.right_arm.roll = -1.5;
    fall.left_arm.pitch = -0.3;
    fall.right_arm.pitch = -0.3;
    Sequence::new(*stand, 1.0).then(push, 0.3, 1.0).then(fall, 0.35, 0.3).then(fall, 0.5, 0.3)
}
