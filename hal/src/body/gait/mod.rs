//! The omnidirectional gait engine (paper, section 6): online pattern generation from a gait
//! target vector (vx, vy, vθ) that may change at any time while walking.
//!
//! Per step: the target is clamped to the speed limits, the walking velocity follows it under the
//! acceleration limits, the stepping activity ramps in on start and out on stop, the phase
//! advances, [`pattern`] gives the interface pose, the kinematic interface turns it into joint
//! angles (within limits), and the odometry increment is measured from the support foot by
//! forward kinematics (see [`crate::body::odometry`]), so it is exactly the motion the produced
//! pattern makes with a non-slipping support foot: speed and acceleration limited and lagging the
//! command.
//!
//! Guarantees: no allocation, no wall clock, deterministic; joint targets move by a bounded amount
//! per step however the target jumps; a zero target never starts walking and makes a walking robot
//! decelerate, step in place while the activity ramps out, and stand; non-finite inputs are
//! replaced by zero and counted in `faults`.

mod params;
mod pattern;

use std::f64::consts::PI;

use nbh_runtime::{Pose2, Vec2, Vec3};

pub use params::GaitParams;
pub use pattern::{amplitudes, pattern, support_side, swing, wrap_angle};

use super::kinematics::Kinematics;
use super::model::{RobotKind, RobotModel};
use super::odometry::support_increment;
use super::types::{BodyJoints, BodyPose, Side};

/// Phase at which walking starts and stops: both feet on the ground, no weight shift.
pub const START_PHASE: f64 = -PI / 2.0;

/// What the gait produces in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GaitOutput {
    /// Interface pose of legs, arms and trunk.
    pub pose: BodyPose,
    /// The joint targets (within limits).
    pub joints: BodyJoints,
    /// Gait phase in [−π, π) (the left leg's; the left foot is in the air around 0).
    pub phase: f64,
    /// True while stepping (including the start and stop ramps).
    pub walking: bool,
    /// Stepping activity in [0, 1] (0 standing, 1 full steps).
    pub activity: f64,
    /// The support foot this step.
    pub support: Side,
    /// The walking velocity the pattern is generating (vx, vy, vθ), after the limits.
    pub velocity: Vec3,
    /// This step's motion of the trunk (dx, dy, dθ) in the previous step's trunk frame.
    pub odometry: Pose2,
    /// Non-finite inputs replaced by zero so far.
    pub faults: i64,
}

/// The stateful gait engine, stepped once per base period.
#[derive(Clone, Copy, Debug)]
pub struct GaitEngine {
    params: GaitParams,
    kinematics: Kinematics,
    dt: f64,
    stance_distance: f64,
    hip_half_width: f64,
    phase: f64,
    velocity: Vec3,
    activity: f64,
    walking: bool,
    twist: f64,
    gyro: Vec2,
    feet: [Pose2; 2],
    faults: i64,
}

impl GaitEngine {
    /// A gait engine for the shipped KidSize model with base period `dt` (s).
    ///
    /// # Panics
    /// If `dt` is not a positive finite number (a program constant, not a runtime input).
    pub fn new(dt: f64) -> Self {
        GaitEngine::for_robot(RobotKind::KidSize, dt)
    }

    /// A gait engine for a shipped model.
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn for_robot(robot: RobotKind, dt: f64) -> Self {
        let model = robot.model();
        GaitEngine::with_model(model, model.gait, dt)
    }

    /// A gait engine for any (validated) model and parameter set.
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn with_model(model: &RobotModel, params: GaitParams, dt: f64) -> Self {
        assert!(dt.is_finite() && dt > 0.0, "GaitEngine: base period must be positive, got {dt}");
        let kinematics = Kinematics::from_geometry(model.geometry);
        let s = model.geometry.segments;
        let mut engine = GaitEngine {
            params,
            kinematics,
            dt,
            stance_distance: (s.thigh + s.shank) * (1.0 - params.stand_extension),
            hip_half_width: 0.5 * s.hip_width,
            phase: START_PHASE,
            velocity: Vec3::zeros(),
            activity: 0.0,
            walking: false,
            twist: 0.0,
            gyro: Vec2::zeros(),
            feet: [Pose2::default(); 2],
            faults: 0,
        };
        let standing = engine.standing_pose();
        engine.feet = [engine.foot(&standing, Side::Left), engine.foot(&standing, Side::Right)];
        engine
    }

    /// The parameters in use.
    pub fn params(&self) -> &GaitParams {
        &self.params
    }

    /// The pose the gait stands in (what motions should start from and end in).
    pub fn standing_pose(&self) -> BodyPose {
        pattern(&self.params, self.stance_distance, START_PHASE, Vec3::zeros(), 0.0, Vec2::zeros(), 0.0)
    }

    /// One step: gait target (vx m/s, vy m/s, vθ rad/s), gaze (trunk twist, rad) and the trunk's
    /// angular velocity (x roll, y pitch; rad/s).
    pub fn step(&mut self, target: Vec3, gaze: f64, gyro: Vec2) -> GaitOutput {
        let p = self.params;
        let target = Vec3::new(
            self.finite(target.x).clamp(-p.max_vx, p.max_vx),
            self.finite(target.y).clamp(-p.max_vy, p.max_vy),
            self.finite(target.z).clamp(-p.max_vtheta, p.max_vtheta),
        );
        let gyro = Vec2::new(self.finite(gyro.x), self.finite(gyro.y));
        let gaze = self.finite(gaze).clamp(-p.max_twist, p.max_twist);

        let norm = (target.x / p.max_vx).abs().max((target.y / p.max_vy).abs()).max((target.z / p.max_vtheta).abs());
        let wants_walk = norm > p.start_threshold;
        if wants_walk {
            self.walking = true;
        }
        let command = if wants_walk { target } else { Vec3::zeros() };
        let max_dv = Vec3::new(p.max_ax, p.max_ay, p.max_atheta) * self.dt;
        for i in 0..3 {
            self.velocity[i] += (command[i] - self.velocity[i]).clamp(-max_dv[i], max_dv[i]);
        }
        let ramp = self.dt / p.ramp_time;
        if self.walking {
            if wants_walk {
                self.activity = (self.activity + ramp).min(1.0);
            } else if self.velocity == Vec3::zeros() {
                // Stop only once the robot has come to rest, stepping in place meanwhile.
                self.activity = (self.activity - ramp).max(0.0);
            }
            self.phase = wrap_angle(self.phase + 2.0 * PI * p.step_frequency * self.dt);
            if self.activity == 0.0 && !wants_walk {
                self.walking = false;
                self.phase = START_PHASE;
            }
        }
        self.twist += (gaze - self.twist).clamp(-p.twist_rate * self.dt, p.twist_rate * self.dt);

        self.gyro += (gyro - self.gyro) * (self.dt / (p.gyro_time_constant + self.dt));

        let velocity = self.velocity * self.activity;
        let pose = pattern(&p, self.stance_distance, self.phase, velocity, self.activity, self.gyro, self.twist);
        let joints = self.kinematics.body_to_joints(&pose);

        let support = support_side(self.phase);
        let feet = [self.foot(&pose, Side::Left), self.foot(&pose, Side::Right)];
        let index = usize::from(support == Side::Right);
        let odometry = support_increment(self.feet[index], feet[index]);
        self.feet = feet;

        GaitOutput {
            pose,
            joints,
            phase: self.phase,
            walking: self.walking,
            activity: self.activity,
            support,
            velocity,
            odometry,
            faults: self.faults,
        }
    }

    /// The planar pose of one ankle in the trunk frame.
    fn foot(&self, pose: &BodyPose, side: Side) -> Pose2 {
        let (x, y, theta) = self.kinematics.ankle_below_hip(pose.leg(side));
        Pose2 { x, y: y + side.outward() * self.hip_half_width, theta }
    }

    fn finite(&mut self, x: f64) -> f64 {
        if x.is_finite() {
            x
        } else {
            self.faults += 1;
            0.0
        }
    }
}
