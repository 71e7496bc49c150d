//! Value types that cross the boundary between `.nbh` programs and the body skills.
//!
//! Every type here is `Copy` with public `f64`/`bool` fields (or a fieldless enum), so `.nbh` can
//! declare it as an `extern struct`. Conventions (see docs/body.md): x forward, y left, z up,
//! right-handed rotations; angles in radians, lengths in metres. Mirroring (left ↔ right) negates
//! roll and yaw and keeps pitch and extension.

use super::joints::{Joint, JointVector};

/// A side of the body.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    #[default]
    Left,
    Right,
}

impl Side {
    /// The other side.
    pub const fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// +1 for left, −1 for right: the sign of "outward" for roll angles on this side.
    pub const fn outward(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// The leg's kinematic interface: leg angle (the hip–ankle line) and foot angle, both relative to
/// the trunk, and the leg extension η ∈ [0, 1] (0 = stretched, hip–ankle distance = L·(1 − η)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegPose {
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    pub foot_roll: f64,
    pub foot_pitch: f64,
    pub extension: f64,
}

impl LegPose {
    /// The same pose for the leg on the other side.
    pub fn mirrored(self) -> LegPose {
        LegPose { roll: -self.roll, yaw: -self.yaw, foot_roll: -self.foot_roll, ..self }
    }
}

/// The six leg joint angles, from the trunk down.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegJoints {
    pub hip_yaw: f64,
    pub hip_roll: f64,
    pub hip_pitch: f64,
    pub knee: f64,
    pub ankle_pitch: f64,
    pub ankle_roll: f64,
}

/// The arm's kinematic interface: arm angle (the shoulder–hand line) relative to the trunk and the
/// arm extension η ∈ [0, 1] (shoulder–hand distance = (upper arm + forearm)·(1 − η)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmPose {
    pub roll: f64,
    pub pitch: f64,
    pub extension: f64,
}

impl ArmPose {
    /// The same pose for the arm on the other side.
    pub fn mirrored(self) -> ArmPose {
        ArmPose { roll: -self.roll, ..self }
    }
}

/// The three arm joint angles.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmJoints {
    pub shoulder_pitch: f64,
    pub shoulder_roll: f64,
    pub elbow: f64,
}

/// The trunk joints (upper body relative to the hip). KidSize robots have no trunk roll joint; it
/// is held at 0 by their joint limits.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrunkJoints {
    pub yaw: f64,
    pub pitch: f64,
    pub roll: f64,
}

impl TrunkJoints {
    /// The mirrored trunk posture.
    pub fn mirrored(self) -> TrunkJoints {
        TrunkJoints { yaw: -self.yaw, roll: -self.roll, ..self }
    }
}

/// The whole body in interface coordinates: what the gait and the motions produce.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyPose {
    pub left_leg: LegPose,
    pub right_leg: LegPose,
    pub left_arm: ArmPose,
    pub right_arm: ArmPose,
    pub trunk: TrunkJoints,
}

impl BodyPose {
    /// The pose with left and right exchanged (a kick with the left leg mirrored is a kick with
    /// the right leg).
    pub fn mirrored(self) -> BodyPose {
        BodyPose {
            left_leg: self.right_leg.mirrored(),
            right_leg: self.left_leg.mirrored(),
            left_arm: self.right_arm.mirrored(),
            right_arm: self.left_arm.mirrored(),
            trunk: self.trunk.mirrored(),
        }
    }

    /// The leg pose of one side.
    pub fn leg(&self, side: Side) -> LegPose {
        match side {
            Side::Left => self.left_leg,
            Side::Right => self.right_leg,
        }
    }

    /// The arm pose of one side.
    pub fn arm(&self, side: Side) -> ArmPose {
        match side {
            Side::Left => self.left_arm,
            Side::Right => self.right_arm,
        }
    }
}

/// All joint angles of the body, grouped by body part.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyJoints {
    pub left_leg: LegJoints,
    pub right_leg: LegJoints,
    pub left_arm: ArmJoints,
    pub right_arm: ArmJoints,
    pub trunk: TrunkJoints,
}

impl BodyJoints {
    /// The joint angles in the canonical [`Joint`] order (for the servo mapping and logs).
    pub fn to_vector(&self) -> JointVector {
        let mut v = JointVector::default();
        for (side, leg, arm) in
            [(Side::Left, self.left_leg, self.left_arm), (Side::Right, self.right_leg, self.right_arm)]
        {
            let l = if side == Side::Left { 0 } else { 6 };
            let a = if side == Side::Left { 12 } else { 15 };
            v.0[l] = leg.hip_yaw;
            v.0[l + 1] = leg.hip_roll;
            v.0[l + 2] = leg.hip_pitch;
            v.0[l + 3] = leg.knee;
            v.0[l + 4] = leg.ankle_pitch;
            v.0[l + 5] = leg.ankle_roll;
            v.0[a] = arm.shoulder_pitch;
            v.0[a + 1] = arm.shoulder_roll;
            v.0[a + 2] = arm.elbow;
        }
        v[Joint::TrunkYaw] = self.trunk.yaw;
        v[Joint::TrunkPitch] = self.trunk.pitch;
        v[Joint::TrunkRoll] = self.trunk.roll;
        v
    }

    /// The inverse of [`BodyJoints::to_vector`].
    pub fn from_vector(v: &JointVector) -> BodyJoints {
        let leg = |l: usize| LegJoints {
            hip_yaw: v.0[l],
            hip_roll: v.0[l + 1],
            hip_pitch: v.0[l + 2],
            knee: v.0[l + 3],
            ankle_pitch: v.0[l + 4],
            ankle_roll: v.0[l + 5],
        };
        let arm = |a: usize| ArmJoints { shoulder_pitch: v.0[a], shoulder_roll: v.0[a + 1], elbow: v.0[a + 2] };
        BodyJoints {
            left_leg: leg(0),
            right_leg: leg(6),
            left_arm: arm(12),
            right_arm: arm(15),
            trunk: TrunkJoints { yaw: v[Joint::TrunkYaw], pitch: v[Joint::TrunkPitch], roll: v[Joint::TrunkRoll] },
        }
    }
}

/// The robot's posture as classified from the attitude estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Posture {
    /// Standing or walking: tilt within the upright band.
    #[default]
    Upright,
    /// Tilting beyond the fall threshold and not yet at rest.
    Falling,
    /// Lying on the front (face down).
    Prone,
    /// Lying on the back (face up).
    Supine,
    /// Lying on a side (after a goalie dive, for example).
    Side,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_vector_round_trip_and_mirror() {
        let mut v = JointVector::default();
        for (i, x) in v.0.iter_mut().enumerate() {
            *x = i as f64 * 0.1 - 1.0;
        }
        let body = BodyJoints::from_vector(&v);
        assert_eq!(body.to_vector(), v);
        assert_eq!(body.left_leg.knee, v[Joint::LeftKnee]);
        assert_eq!(body.right_arm.elbow, v[Joint::RightElbow]);

        let pose = BodyPose {
            left_leg: LegPose { roll: 0.1, pitch: 0.2, yaw: 0.3, foot_roll: 0.4, foot_pitch: 0.5, extension: 0.6 },
            ..BodyPose::default()
        };
        let m = pose.mirrored();
        assert_eq!(m.right_leg.roll, -0.1);
        assert_eq!(m.right_leg.pitch, 0.2);
        assert_eq!(m.left_leg, LegPose::default());
        assert_eq!(m.mirrored(), pose);
    }
}
