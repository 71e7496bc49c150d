//! The joint ordering and naming of nbh robots: the one table that the robot model, the kinematic
//! interface, the soccer behaviors and the Dynamixel bus share.
//!
//! Guarantees: [`Joint::ALL`] lists every joint exactly once in index order, `Joint::ALL[j.index()]
//! == j`, names are unique snake_case strings and [`Joint::from_name`] inverts [`Joint::name`].
//! A KidSize robot has 20 of these joints (no `trunk_roll`); a TeenSize robot has all 21.

use std::ops::{Index, IndexMut};

use super::types::Side;

/// One joint of the robot, in the canonical order (legs, arms, trunk; left before right).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Joint {
    LeftHipYaw,
    LeftHipRoll,
    LeftHipPitch,
    LeftKnee,
    LeftAnklePitch,
    LeftAnkleRoll,
    RightHipYaw,
    RightHipRoll,
    RightHipPitch,
    RightKnee,
    RightAnklePitch,
    RightAnkleRoll,
    LeftShoulderPitch,
    LeftShoulderRoll,
    LeftElbow,
    RightShoulderPitch,
    RightShoulderRoll,
    RightElbow,
    TrunkYaw,
    TrunkPitch,
    TrunkRoll,
}

impl Joint {
    /// Number of joints in the canonical table.
    pub const COUNT: usize = 21;

    /// Every joint, in index order.
    pub const ALL: [Joint; Joint::COUNT] = [
        Joint::LeftHipYaw,
        Joint::LeftHipRoll,
        Joint::LeftHipPitch,
        Joint::LeftKnee,
        Joint::LeftAnklePitch,
        Joint::LeftAnkleRoll,
        Joint::RightHipYaw,
        Joint::RightHipRoll,
        Joint::RightHipPitch,
        Joint::RightKnee,
        Joint::RightAnklePitch,
        Joint::RightAnkleRoll,
        Joint::LeftShoulderPitch,
        Joint::LeftShoulderRoll,
        Joint::LeftElbow,
        Joint::RightShoulderPitch,
        Joint::RightShoulderRoll,
        Joint::RightElbow,
        Joint::TrunkYaw,
        Joint::TrunkPitch,
        Joint::TrunkRoll,
    ];

    /// Position of this joint in [`Joint::ALL`] and in a [`JointVector`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The snake_case name used in robot model files and logs.
    pub const fn name(self) -> &'static str {
        match self {
            Joint::LeftHipYaw => "left_hip_yaw",
            Joint::LeftHipRoll => "left_hip_roll",
            Joint::LeftHipPitch => "left_hip_pitch",
            Joint::LeftKnee => "left_knee",
            Joint::LeftAnklePitch => "left_ankle_pitch",
            Joint::LeftAnkleRoll => "left_ankle_roll",
            Joint::RightHipYaw => "right_hip_yaw",
            Joint::RightHipRoll => "right_hip_roll",
            Joint::RightHipPitch => "right_hip_pitch",
            Joint::RightKnee => "right_knee",
            Joint::RightAnklePitch => "right_ankle_pitch",
            Joint::RightAnkleRoll => "right_ankle_roll",
            Joint::LeftShoulderPitch => "left_shoulder_pitch",
            Joint::LeftShoulderRoll => "left_shoulder_roll",
            Joint::LeftElbow => "left_elbow",
            Joint::RightShoulderPitch => "right_shoulder_pitch",
            Joint::RightShoulderRoll => "right_shoulder_roll",
            Joint::RightElbow => "right_elbow",
            Joint::TrunkYaw => "trunk_yaw",
            Joint::TrunkPitch => "trunk_pitch",
            Joint::TrunkRoll => "trunk_roll",
        }
    }

    /// The joint with this name, if any.
    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.into_iter().find(|joint| joint.name() == name)
    }

    /// The side of the body this joint belongs to (`None` for trunk joints).
    pub const fn side(self) -> Option<Side> {
        match self.index() {
            0..=5 | 12..=14 => Some(Side::Left),
            6..=11 | 15..=17 => Some(Side::Right),
            _ => None,
        }
    }

    /// The same joint on the other side (trunk joints map to themselves).
    pub const fn mirrored(self) -> Joint {
        match self.index() {
            i @ 0..=5 => Joint::ALL[i + 6],
            i @ 6..=11 => Joint::ALL[i - 6],
            i @ 12..=14 => Joint::ALL[i + 3],
            i @ 15..=17 => Joint::ALL[i - 3],
            _ => self,
        }
    }

    /// Whether a mirrored motion negates this joint's angle (roll and yaw axes do, pitch axes and
    /// the knee and elbow do not).
    pub const fn mirror_negates(self) -> bool {
        matches!(
            self,
            Joint::LeftHipYaw
                | Joint::LeftHipRoll
                | Joint::LeftAnkleRoll
                | Joint::RightHipYaw
                | Joint::RightHipRoll
                | Joint::RightAnkleRoll
                | Joint::LeftShoulderRoll
                | Joint::RightShoulderRoll
                | Joint::TrunkYaw
                | Joint::TrunkRoll
        )
    }
}

/// One value per joint (angles in radians), indexed by [`Joint`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointVector(pub [f64; Joint::COUNT]);

impl Default for JointVector {
    fn default() -> Self {
        JointVector([0.0; Joint::COUNT])
    }
}

impl Index<Joint> for JointVector {
    type Output = f64;
    fn index(&self, joint: Joint) -> &f64 {
        &self.0[joint.index()]
    }
}

impl IndexMut<Joint> for JointVector {
    fn index_mut(&mut self, joint: Joint) -> &mut f64 {
        &mut self.0[joint.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent() {
        for (i, joint) in Joint::ALL.into_iter().enumerate() {
            assert_eq!(joint.index(), i);
            assert_eq!(Joint::from_name(joint.name()), Some(joint));
            assert_eq!(joint.mirrored().mirrored(), joint);
            assert_eq!(joint.mirrored().mirror_negates(), joint.mirror_negates());
        }
        assert_eq!(Joint::from_name("left_toe"), None);
        assert_eq!(Joint::LeftKnee.mirrored(), Joint::RightKnee);
        assert_eq!(Joint::RightElbow.mirrored(), Joint::LeftElbow);
        assert_eq!(Joint::TrunkYaw.side(), None);
    }
}
