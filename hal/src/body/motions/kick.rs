//! The parametrizable forward kick (paper, section 6): kicking leg, strength, and a yaw angle
//! correction that turns the kicking leg toward the target.
//!
//! Sequence for a left kick (a right kick is its mirror image): shift the weight onto the right
//! foot, lift the left foot (turned by the yaw correction), swing it back, kick forward (further
//! and faster with strength), retract, put it down, shift back to standing.
//!
//! Guarantees: strength is clamped to [0, 1] and the yaw correction to ±[`MAX_KICK_YAW`]
//! (non-finite values count as 0); the kick starts and ends in the gait's standing pose.

use super::{MotionOutput, Player, Sequence, finite_or};
use crate::body::model::{RobotKind, RobotModel};
use crate::body::types::{BodyPose, Side};

/// Largest yaw correction of the kicking leg, rad.
pub const MAX_KICK_YAW: f64 = 0.35;

/// The kick motion component.
#[derive(Clone, Copy, Debug)]
pub struct KickMotion {
    player: Player,
}

impl KickMotion {
    /// A kick for the shipped KidSize model at base period `dt` (s).
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn new(dt: f64) -> Self {
        KickMotion::for_robot(RobotKind::KidSize, dt)
    }

    /// A kick for a shipped model.
    pub fn for_robot(robot: RobotKind, dt: f64) -> Self {
        KickMotion::with_model(robot.model(), dt)
    }

    /// A kick for any model.
    pub fn with_model(model: &RobotModel, dt: f64) -> Self {
        KickMotion { player: Player::new(model, dt, |stand| *stand) }
    }

    /// One step. `trigger` starts a kick with `leg`, `strength` in [0, 1] and `yaw` (rad, positive
    /// turns the kick to the left); the parameters are latched when the kick starts.
    pub fn step(&mut self, trigger: bool, leg: Side, strength: f64, yaw: f64) -> MotionOutput {
        self.player.step(trigger, |stand| Some(kick_sequence(stand, leg, strength, yaw)))
    }

    /// The full keyframe sequence of a kick (for inspection and tests).
    pub fn sequence(&self, leg: Side, strength: f64, yaw: f64) -> Sequence {
        kick_sequence(&self.player.stand(), leg, strength, yaw)
    }
}

fn kick_sequence(stand: &BodyPose, leg: Side, strength: f64, yaw: f64) -> Sequence {
    let strength = finite_or(strength, 0.0).clamp(0.0, 1.0);
    let yaw = finite_or(yaw, 0.0).clamp(-MAX_KICK_YAW, MAX_KICK_YAW);
    // Build the left kick; a right kick with yaw ψ is the mirror of a left kick with yaw −ψ.
    let (stand, yaw) = match leg {
        Side::Left => (*stand, yaw),
        Side::Right => (stand.mirrored(), -yaw),
    };
    let mut shifted = stand;
    // Feet move left relative to the trunk: the trunk is over the right foot.
    shifted.left_leg.roll += 0.13;
    shifted.right_leg.roll += 0.13;
    shifted.left_arm.roll += 0.1;

    let mut lifted = shifted;
    lifted.left_leg.extension = 0.3;
    lifted.left_leg.pitch = -0.1;
    lifted.left_leg.yaw = yaw;

    let mut wound = lifted;
    wound.left_leg.pitch = 0.2 + 0.1 * strength;
    wound.left_leg.foot_pitch = 0.1;
    wound.left_arm.pitch = -0.2;
    wound.right_arm.pitch = 0.2;

    let mut kicked = wound;
    kicked.left_leg.pitch = -0.3 - 0.3 * strength;
    kicked.left_leg.extension = 0.2;
    kicked.left_leg.foot_pitch = -0.1;
    kicked.left_arm.pitch = 0.4;
    kicked.right_arm.pitch = -0.4;

    let mut retracted = lifted;
    retracted.left_leg.pitch = 0.0;

    let mut down = shifted;
    down.left_leg.yaw = 0.0;

    let sequence = Sequence::new(stand, 1.0)
        .then(shifted, 0.6, 1.0)
        .then(lifted, 0.35, 1.0)
        .then(wound, 0.3, 1.0)
        .then(kicked, 0.35 - 0.1 * strength, 1.0)
        .then(retracted, 0.35, 1.0)
        .then(down, 0.35, 1.0)
        .then(stand, 0.6, 1.0);
    match leg {
        Side::Left => sequence,
        Side::Right => mirror_sequence(&sequence),
    }
}

/// The mirror image of a sequence (left ↔ right).
pub(super) fn mirror_sequence(sequence: &Sequence) -> Sequence {
    let mut mirrored = Sequence::new(sequence.start.mirrored(), sequence.start_stiffness);
    for k in sequence.frames() {
        mirrored = mirrored.then(k.pose.mirrored(), k.duration, k.stiffness);
    }
    mirrored
}
