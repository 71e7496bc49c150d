//! The kinematic interface for legs and arms (paper, section 6; Behnke 2006), both directions.
//!
//! Leg: the *leg angle* (roll, pitch, yaw) is the direction of the hip–ankle line relative to the
//! trunk, the *foot angle* (roll, pitch) the sole's orientation relative to the trunk, and the
//! *extension* η sets the hip–ankle distance to L·(1 − η), L = thigh + shank. The chain is
//! hip yaw (z) → hip roll (x) → hip pitch (y) → knee (y) → ankle pitch (y) → ankle roll (x). With
//! the knee angle k from the law of cosines and β = atan2(shank·sin k, thigh + shank·cos k), the
//! angle between thigh and hip–ankle line:
//!
//! ```text
//! hip_yaw = yaw   hip_roll = roll   hip_pitch = pitch − β   knee = k
//! ankle_pitch = foot_pitch − pitch − (k − β)   ankle_roll = foot_roll − roll
//! ```
//!
//! (for equal segments β = k/2 = arccos(1 − η), the NimbRo form). Foot pitch is exact (parallel
//! pitch axes); foot roll is exact when the foot pitch is 0 and the small-angle sum otherwise, as
//! in the original interface. Arms are the same with shoulder pitch, shoulder roll and an elbow
//! that bends the forearm forward.
//!
//! Guarantees: `*_to_joints` clamp the extension to the reachable range and every joint to its
//! limit, so their output is always a valid joint target; `joints_to_*` invert the unclamped
//! mapping exactly (round trip within 1e-9 over the reachable range, checked by a property test);
//! no allocation, no panics, NaN inputs produce clamped (finite) joints.

use std::sync::OnceLock;

use super::joints::Joint;
use super::model::{BodyGeometry, RobotKind};
use super::types::{ArmJoints, ArmPose, BodyJoints, BodyPose, LegJoints, LegPose, Side, TrunkJoints};

/// The kinematic interface of one robot model (its segment lengths and joint limits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    geometry: BodyGeometry,
}

impl Default for Kinematics {
    fn default() -> Self {
        Kinematics::new(RobotKind::KidSize)
    }
}

/// Two-segment chain helpers: `a` is the inner segment (thigh, upper arm), `b` the outer.
#[derive(Clone, Copy, Debug)]
struct Chain {
    a: f64,
    b: f64,
}

impl Chain {
    /// Largest extension with the chain still closed (the segments cannot pass through each other).
    fn max_extension(self) -> f64 {
        1.0 - (self.a - self.b).abs() / (self.a + self.b)
    }

    /// Middle joint angle (0 = stretched) for an extension.
    fn bend(self, extension: f64) -> f64 {
        let Chain { a, b } = self;
        let d = (a + b) * (1.0 - extension);
        (((d * d - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0)).acos()
    }

    /// Extension for a middle joint angle.
    fn extension(self, bend: f64) -> f64 {
        let Chain { a, b } = self;
        let d = (a * a + b * b + 2.0 * a * b * bend.cos()).max(0.0).sqrt();
        1.0 - d / (a + b)
    }

    /// Angle between the inner segment and the end-to-end line.
    fn inner_offset(self, bend: f64) -> f64 {
        (self.b * bend.sin()).atan2(self.a + self.b * bend.cos())
    }
}

impl Kinematics {
    /// The interface of a shipped robot model.
    pub fn new(robot: RobotKind) -> Self {
        Kinematics { geometry: robot.model().geometry }
    }

    /// The interface of any (validated) geometry.
    pub fn from_geometry(geometry: BodyGeometry) -> Self {
        Kinematics { geometry }
    }

    /// The geometry this interface uses.
    pub fn geometry(&self) -> &BodyGeometry {
        &self.geometry
    }

    fn leg_chain(&self) -> Chain {
        Chain { a: self.geometry.segments.thigh, b: self.geometry.segments.shank }
    }

    fn arm_chain(&self) -> Chain {
        Chain { a: self.geometry.segments.upper_arm, b: self.geometry.segments.forearm }
    }

    /// Joint angles for a leg pose, without joint limits (extension still clamped to the reachable
    /// range, since no joint angle exists beyond it).
    pub fn leg_to_joints_unlimited(&self, pose: LegPose) -> LegJoints {
        let chain = self.leg_chain();
        let knee = chain.bend(clamp_nan(pose.extension, 0.0, chain.max_extension()));
        let beta = chain.inner_offset(knee);
        LegJoints {
            hip_yaw: pose.yaw,
            hip_roll: pose.roll,
            hip_pitch: pose.pitch - beta,
            knee,
            ankle_pitch: pose.foot_pitch - pose.pitch - (knee - beta),
            ankle_roll: pose.foot_roll - pose.roll,
        }
    }

    /// Joint angles for a leg pose, each clamped to its limit: always a valid joint target.
    pub fn leg_to_joints(&self, pose: LegPose, side: Side) -> LegJoints {
        let j = self.leg_to_joints_unlimited(pose);
        let [yaw, roll, pitch, knee, ankle_pitch, ankle_roll] = leg_joint_ids(side);
        let l = |joint: Joint, x: f64| clamp_nan(x, self.geometry.limit(joint).min, self.geometry.limit(joint).max);
        LegJoints {
            hip_yaw: l(yaw, j.hip_yaw),
            hip_roll: l(roll, j.hip_roll),
            hip_pitch: l(pitch, j.hip_pitch),
            knee: l(knee, j.knee),
            ankle_pitch: l(ankle_pitch, j.ankle_pitch),
            ankle_roll: l(ankle_roll, j.ankle_roll),
        }
    }

    /// How far (rad) the pose's joint angles lie outside the limits; 0 for a reachable pose.
    pub fn leg_limit_excess(&self, pose: LegPose, side: Side) -> f64 {
        let j = self.leg_to_joints_unlimited(pose);
        let values = [j.hip_yaw, j.hip_roll, j.hip_pitch, j.knee, j.ankle_pitch, j.ankle_roll];
        let range = if pose.extension.is_nan() { f64::INFINITY } else { 0.0 };
        leg_joint_ids(side)
            .into_iter()
            .zip(values)
            .map(|(joint, x)| self.geometry.limit(joint).excess(x))
            .fold(range, f64::max)
    }

    /// The leg pose of a set of leg joint angles (the inverse of [`Kinematics::leg_to_joints`]
    /// inside the limits).
    pub fn joints_to_leg(&self, joints: LegJoints) -> LegPose {
        let chain = self.leg_chain();
        let beta = chain.inner_offset(joints.knee);
        let pitch = joints.hip_pitch + beta;
        LegPose {
            roll: joints.hip_roll,
            pitch,
            yaw: joints.hip_yaw,
            foot_roll: joints.ankle_roll + joints.hip_roll,
            foot_pitch: joints.ankle_pitch + joints.hip_pitch + joints.knee,
            extension: chain.extension(joints.knee),
        }
    }

    /// Joint angles for an arm pose, without joint limits.
    pub fn arm_to_joints_unlimited(&self, pose: ArmPose) -> ArmJoints {
        let chain = self.arm_chain();
        let elbow = chain.bend(clamp_nan(pose.extension, 0.0, chain.max_extension()));
        // The elbow bends the forearm forward, so the upper arm points behind the shoulder–hand line.
        ArmJoints { shoulder_pitch: pose.pitch + chain.inner_offset(elbow), shoulder_roll: pose.roll, elbow }
    }

    /// Joint angles for an arm pose, each clamped to its limit.
    pub fn arm_to_joints(&self, pose: ArmPose, side: Side) -> ArmJoints {
        let j = self.arm_to_joints_unlimited(pose);
        let [pitch, roll, elbow] = arm_joint_ids(side);
        let l = |joint: Joint, x: f64| clamp_nan(x, self.geometry.limit(joint).min, self.geometry.limit(joint).max);
        ArmJoints {
            shoulder_pitch: l(pitch, j.shoulder_pitch),
            shoulder_roll: l(roll, j.shoulder_roll),
            elbow: l(elbow, j.elbow),
        }
    }

    /// How far (rad) the arm pose's joint angles lie outside the limits.
    pub fn arm_limit_excess(&self, pose: ArmPose, side: Side) -> f64 {
        let j = self.arm_to_joints_unlimited(pose);
        let range = if pose.extension.is_nan() { f64::INFINITY } else { 0.0 };
        arm_joint_ids(side)
            .into_iter()
            .zip([j.shoulder_pitch, j.shoulder_roll, j.elbow])
            .map(|(joint, x)| self.geometry.limit(joint).excess(x))
            .fold(range, f64::max)
    }

    /// The arm pose of a set of arm joint angles.
    pub fn joints_to_arm(&self, joints: ArmJoints) -> ArmPose {
        let chain = self.arm_chain();
        ArmPose {
            roll: joints.shoulder_roll,
            pitch: joints.shoulder_pitch - chain.inner_offset(joints.elbow),
            extension: chain.extension(joints.elbow),
        }
    }

    /// Trunk joints clamped to their limits (KidSize has no trunk roll: it stays 0).
    pub fn trunk_to_joints(&self, trunk: TrunkJoints) -> TrunkJoints {
        let l = |joint: Joint, x: f64| clamp_nan(x, self.geometry.limit(joint).min, self.geometry.limit(joint).max);
        TrunkJoints {
            yaw: l(Joint::TrunkYaw, trunk.yaw),
            pitch: l(Joint::TrunkPitch, trunk.pitch),
            roll: l(Joint::TrunkRoll, trunk.roll),
        }
    }

    /// Trunk excess over the limits.
    pub fn trunk_limit_excess(&self, trunk: TrunkJoints) -> f64 {
        [(Joint::TrunkYaw, trunk.yaw), (Joint::TrunkPitch, trunk.pitch), (Joint::TrunkRoll, trunk.roll)]
            .into_iter()
            .map(|(joint, x)| self.geometry.limit(joint).excess(x))
            .fold(0.0, f64::max)
    }

    /// The whole body: both legs, both arms and the trunk, clamped to the limits.
    pub fn body_to_joints(&self, pose: &BodyPose) -> BodyJoints {
        BodyJoints {
            left_leg: self.leg_to_joints(pose.left_leg, Side::Left),
            right_leg: self.leg_to_joints(pose.right_leg, Side::Right),
            left_arm: self.arm_to_joints(pose.left_arm, Side::Left),
            right_arm: self.arm_to_joints(pose.right_arm, Side::Right),
            trunk: self.trunk_to_joints(pose.trunk),
        }
    }

    /// Largest limit excess over the whole body (0 when every joint is within its limit).
    pub fn body_limit_excess(&self, pose: &BodyPose) -> f64 {
        self.leg_limit_excess(pose.left_leg, Side::Left)
            .max(self.leg_limit_excess(pose.right_leg, Side::Right))
            .max(self.arm_limit_excess(pose.left_arm, Side::Left))
            .max(self.arm_limit_excess(pose.right_arm, Side::Right))
            .max(self.trunk_limit_excess(pose.trunk))
    }

    /// The planar pose (x, y, heading) of the ankle relative to the hip, for a leg pose (forward
    /// kinematics of the hip–ankle line; used by the odometry).
    pub fn ankle_below_hip(&self, pose: LegPose) -> (f64, f64, f64) {
        let chain = self.leg_chain();
        let d = (chain.a + chain.b) * (1.0 - clamp_nan(pose.extension, 0.0, chain.max_extension()));
        // R_z(yaw) · R_x(roll) · R_y(pitch) · (0, 0, −d)
        let x = -d * pose.pitch.sin();
        let y = d * pose.pitch.cos() * pose.roll.sin();
        let (s, c) = pose.yaw.sin_cos();
        (x * c - y * s, x * s + y * c, pose.yaw)
    }
}

/// The six leg joints of one side, from the trunk down.
pub const fn leg_joint_ids(side: Side) -> [Joint; 6] {
    match side {
        Side::Left => [
            Joint::LeftHipYaw,
            Joint::LeftHipRoll,
            Joint::LeftHipPitch,
            Joint::LeftKnee,
            Joint::LeftAnklePitch,
            Joint::LeftAnkleRoll,
        ],
        Side::Right => [
            Joint::RightHipYaw,
            Joint::RightHipRoll,
            Joint::RightHipPitch,
            Joint::RightKnee,
            Joint::RightAnklePitch,
            Joint::RightAnkleRoll,
        ],
    }
}

/// The three arm joints of one side.
pub const fn arm_joint_ids(side: Side) -> [Joint; 3] {
    match side {
        Side::Left => [Joint::LeftShoulderPitch, Joint::LeftShoulderRoll, Joint::LeftElbow],
        Side::Right => [Joint::RightShoulderPitch, Joint::RightShoulderRoll, Joint::RightElbow],
    }
}

/// `clamp` that maps NaN to the lower bound, so a broken input cannot reach a servo as NaN.
fn clamp_nan(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() { lo } else { x.clamp(lo, hi) }
}

fn kidsize() -> &'static Kinematics {
    static KID: OnceLock<Kinematics> = OnceLock::new();
    KID.get_or_init(|| Kinematics::new(RobotKind::KidSize))
}

/// [`Kinematics::leg_to_joints`] for the shipped KidSize model (a plain function for `.nbh`).
pub fn leg_to_joints(pose: LegPose, side: Side) -> LegJoints {
    kidsize().leg_to_joints(pose, side)
}

/// [`Kinematics::joints_to_leg`] for the shipped KidSize model.
pub fn joints_to_leg(joints: LegJoints) -> LegPose {
    kidsize().joints_to_leg(joints)
}

/// [`Kinematics::arm_to_joints`] for the shipped KidSize model.
pub fn arm_to_joints(pose: ArmPose, side: Side) -> ArmJoints {
    kidsize().arm_to_joints(pose, side)
}

/// [`Kinematics::joints_to_arm`] for the shipped KidSize model.
pub fn joints_to_arm(joints: ArmJoints) -> ArmPose {
    kidsize().joints_to_arm(joints)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_segments_match_the_nimbro_form() {
        let k = Kinematics::new(RobotKind::KidSize);
        let pose = LegPose { roll: 0.1, pitch: -0.2, yaw: 0.05, foot_roll: 0.02, foot_pitch: 0.1, extension: 0.3 };
        let j = k.leg_to_joints(pose, Side::Left);
        let alpha = (1.0f64 - 0.3).acos();
        assert!((j.knee - 2.0 * alpha).abs() < 1e-12);
        assert!((j.hip_pitch - (-0.2 - alpha)).abs() < 1e-12);
        assert!((j.ankle_pitch - (0.1 + 0.2 - alpha)).abs() < 1e-12);
        assert!((j.ankle_roll - (0.02 - 0.1)).abs() < 1e-12);
    }

    #[test]
    fn clamps_to_limits_and_nan() {
        let k = Kinematics::new(RobotKind::KidSize);
        let wild = LegPose { roll: 5.0, pitch: -9.0, yaw: f64::NAN, foot_roll: 0.0, foot_pitch: 0.0, extension: 2.0 };
        let j = k.leg_to_joints(wild, Side::Right);
        let lim = k.geometry().limit(Joint::RightHipRoll);
        assert_eq!(j.hip_roll, lim.max);
        assert_eq!(j.hip_yaw, k.geometry().limit(Joint::RightHipYaw).min);
        assert!(k.leg_limit_excess(wild, Side::Right) > 1.0);
        assert_eq!(k.leg_limit_excess(LegPose { extension: 0.1, ..LegPose::default() }, Side::Left), 0.0);
    }

    #[test]
    fn ankle_position_follows_leg_angle() {
        let k = Kinematics::new(RobotKind::KidSize);
        let (x, y, _) = k.ankle_below_hip(LegPose { pitch: 0.2, ..LegPose::default() });
        assert!(x < 0.0 && y.abs() < 1e-15, "positive pitch moves the foot backward");
        let (_, y, _) = k.ankle_below_hip(LegPose { roll: 0.2, ..LegPose::default() });
        assert!(y > 0.0, "positive roll moves the foot left");
    }
}
