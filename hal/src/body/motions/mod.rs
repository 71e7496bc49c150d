//! Motions (paper, section 6): a parametrizable forward kick, get-up sequences from prone and
//! supine, goalie motions, and relaxing the joints before impact.
//!
//! Every motion is a keyframe sequence in interface coordinates, played with sinusoidal
//! (raised-cosine) blends between keyframes, so positions are continuous and velocities are zero
//! at every keyframe. All motions share one trigger protocol (a [`Player`]):
//! - idle: hold a pose (initially the gait's standing pose, the lying pose for the get-up; after
//!   a motion its final pose), full stiffness, `active = false`, `done = false`;
//! - the trigger while idle starts the motion with the parameters of that step (they are latched);
//! - running: `active = true`, `progress` rises from 0 to 1;
//! - on the last step `done = true`, `progress = 1` and the pose is exactly the final keyframe;
//!   it stays so until the trigger is released, which returns to idle. Behaviors chain on `done`.
//!
//! Guarantees: no allocation per step, deterministic, joint targets always within limits (and the
//! shipped sequences never need clamping: tested), non-finite parameters replaced by defaults.

mod getup;
mod goalie;
mod kick;
mod relax;

pub use getup::GetupMotion;
pub use goalie::{BEND_HOLD_S, GoalieMotion, GoalieMotions};
pub use kick::{KickMotion, MAX_KICK_YAW};
pub use relax::{RELAX_TIME_S, RelaxMotion, lying_pose};

use std::f64::consts::PI;

use super::gait::GaitEngine;
use super::kinematics::Kinematics;
use super::model::RobotModel;
use super::types::{ArmPose, BodyJoints, BodyPose, LegPose, TrunkJoints};

/// What a motion produces in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotionOutput {
    /// Interface pose.
    pub pose: BodyPose,
    /// Joint targets (within limits).
    pub joints: BodyJoints,
    /// Fraction of the motion's duration elapsed, in [0, 1].
    pub progress: f64,
    /// The motion is playing.
    pub active: bool,
    /// The motion has finished (held until the trigger is released).
    pub done: bool,
    /// Joint stiffness in [0, 1] (1 = full torque, 0 = relaxed): for the servos' compliance.
    pub stiffness: f64,
}

/// One keyframe: the pose to reach, the time to get there from the previous keyframe, and the
/// stiffness while doing so.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Keyframe {
    pub pose: BodyPose,
    pub duration: f64,
    pub stiffness: f64,
}

/// Largest number of keyframes in a sequence.
pub const MAX_KEYFRAMES: usize = 8;

/// A fixed-capacity keyframe sequence starting from `start`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sequence {
    pub start: BodyPose,
    pub start_stiffness: f64,
    frames: [Keyframe; MAX_KEYFRAMES],
    len: usize,
}

impl Sequence {
    /// An empty sequence at `start`.
    pub fn new(start: BodyPose, stiffness: f64) -> Self {
        Sequence { start, start_stiffness: stiffness, frames: [Keyframe::default(); MAX_KEYFRAMES], len: 0 }
    }

    /// Appends a keyframe (sequences are built from constants; more than [`MAX_KEYFRAMES`] is a
    /// programming error caught by the tests of every motion).
    pub fn then(mut self, pose: BodyPose, duration: f64, stiffness: f64) -> Self {
        assert!(self.len < MAX_KEYFRAMES, "motion sequence longer than MAX_KEYFRAMES");
        self.frames[self.len] = Keyframe { pose, duration: duration.max(1e-3), stiffness };
        self.len += 1;
        self
    }

    /// The keyframes.
    pub fn frames(&self) -> &[Keyframe] {
        &self.frames[..self.len]
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.frames().iter().map(|k| k.duration).sum()
    }

    /// The final pose.
    pub fn end(&self) -> BodyPose {
        self.frames().last().map_or(self.start, |k| k.pose)
    }

    /// Pose and stiffness at time `t` since the start.
    pub fn sample(&self, t: f64) -> (BodyPose, f64) {
        let mut from = (self.start, self.start_stiffness);
        let mut t0 = 0.0;
        for k in self.frames() {
            if t < t0 + k.duration {
                let s = 0.5 * (1.0 - (PI * (t - t0) / k.duration).cos());
                return (blend_body(&from.0, &k.pose, s), from.1 + (k.stiffness - from.1) * s);
            }
            t0 += k.duration;
            from = (k.pose, k.stiffness);
        }
        from
    }
}

/// `(1 − s)·a + s·b` for every field (exactly `b` at s = 1).
pub fn blend_body(a: &BodyPose, b: &BodyPose, s: f64) -> BodyPose {
    let m = |x: f64, y: f64| (1.0 - s) * x + s * y;
    let leg = |a: LegPose, b: LegPose| LegPose {
        roll: m(a.roll, b.roll),
        pitch: m(a.pitch, b.pitch),
        yaw: m(a.yaw, b.yaw),
        foot_roll: m(a.foot_roll, b.foot_roll),
        foot_pitch: m(a.foot_pitch, b.foot_pitch),
        extension: m(a.extension, b.extension),
    };
    let arm = |a: ArmPose, b: ArmPose| ArmPose {
        roll: m(a.roll, b.roll),
        pitch: m(a.pitch, b.pitch),
        extension: m(a.extension, b.extension),
    };
    BodyPose {
        left_leg: leg(a.left_leg, b.left_leg),
        right_leg: leg(a.right_leg, b.right_leg),
        left_arm: arm(a.left_arm, b.left_arm),
        right_arm: arm(a.right_arm, b.right_arm),
        trunk: TrunkJoints {
            yaw: m(a.trunk.yaw, b.trunk.yaw),
            pitch: m(a.trunk.pitch, b.trunk.pitch),
            roll: m(a.trunk.roll, b.trunk.roll),
        },
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    Running,
    Finished,
}

/// The trigger protocol and sequence playback shared by all motions.
#[derive(Clone, Copy, Debug)]
pub struct Player {
    kinematics: Kinematics,
    dt: f64,
    stand: BodyPose,
    /// Held while idle: the initial pose, then the end of the last motion played.
    idle: BodyPose,
    state: State,
    sequence: Sequence,
    elapsed: f64,
}

impl Player {
    /// A player for this model at base period `dt`, idle in `initial(standing pose)`.
    ///
    /// # Panics
    /// If `dt` is not a positive finite number (a program constant, not a runtime input).
    pub fn new(model: &RobotModel, dt: f64, initial: impl FnOnce(&BodyPose) -> BodyPose) -> Self {
        assert!(dt.is_finite() && dt > 0.0, "motion: base period must be positive, got {dt}");
        let stand = GaitEngine::with_model(model, model.gait, dt).standing_pose();
        let idle = initial(&stand);
        Player {
            kinematics: Kinematics::from_geometry(model.geometry),
            dt,
            stand,
            idle,
            state: State::Idle,
            sequence: Sequence::new(idle, 1.0),
            elapsed: 0.0,
        }
    }

    /// The gait's standing pose, which motions start from or return to.
    pub fn stand(&self) -> BodyPose {
        self.stand
    }

    /// The kinematic interface in use.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kinematics
    }

    /// One step. `build` makes the sequence when a trigger starts the motion (None: cannot start,
    /// e.g. a get-up while upright).
    pub fn step(&mut self, trigger: bool, build: impl FnOnce(&BodyPose) -> Option<Sequence>) -> MotionOutput {
        match self.state {
            State::Idle if trigger => {
                if let Some(sequence) = build(&self.stand) {
                    self.sequence = sequence;
                    self.elapsed = 0.0;
                    self.state = State::Running;
                }
            }
            State::Finished if !trigger => self.state = State::Idle,
            _ => {}
        }
        let total = self.sequence.duration();
        let last_stiffness = self.sequence.frames().last().map_or(1.0, |k| k.stiffness);
        let (pose, stiffness, progress) = match self.state {
            State::Idle => (self.idle, 1.0, 0.0),
            State::Running => {
                self.elapsed += self.dt;
                // Tolerate rounding in the accumulated time so a motion of n·dt takes n steps.
                if self.elapsed >= total - 1e-9 {
                    self.state = State::Finished;
                    self.idle = self.sequence.end();
                    (self.idle, last_stiffness, 1.0)
                } else {
                    let (pose, stiffness) = self.sequence.sample(self.elapsed);
                    (pose, stiffness, self.elapsed / total)
                }
            }
            State::Finished => (self.sequence.end(), last_stiffness, 1.0),
        };
        MotionOutput {
            pose,
            joints: self.kinematics.body_to_joints(&pose),
            progress,
            active: self.state == State::Running,
            done: self.state == State::Finished,
            stiffness,
        }
    }
}

/// `x` if finite, else `default` (motion parameters come from behaviors).
pub(crate) fn finite_or(x: f64, default: f64) -> f64 {
    if x.is_finite() { x } else { default }
}
