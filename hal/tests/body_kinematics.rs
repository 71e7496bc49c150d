//! Kinematic interface: round trips interface → joints → interface within 1e-9 over the reachable
//! range (every pose whose joints lie within the limits), for both shipped models and both sides.

use nbh_hal::body::{
    ArmJoints, ArmPose, Joint, Kinematics, LegJoints, LegPose, RobotKind, Side,
    kinematics::{arm_joint_ids, leg_joint_ids},
};
use proptest::prelude::*;

const TOL: f64 = 1e-9;

/// The two shipped models and a variant with unequal segments (thigh longer than shank, upper arm
/// shorter than forearm), which exercises the general law-of-cosines path.
fn robot() -> impl Strategy<Value = Kinematics> {
    let mut unequal = RobotKind::KidSize.model().geometry;
    unequal.segments.thigh = 0.15;
    unequal.segments.shank = 0.11;
    unequal.segments.upper_arm = 0.08;
    unequal.segments.forearm = 0.13;
    prop_oneof![
        Just(Kinematics::new(RobotKind::KidSize)),
        Just(Kinematics::new(RobotKind::TeenSize)),
        Just(Kinematics::from_geometry(unequal)),
    ]
}

fn side() -> impl Strategy<Value = Side> {
    prop_oneof![Just(Side::Left), Just(Side::Right)]
}

/// A point inside each joint's limits, from six unit fractions.
fn leg_joints(k: &Kinematics, side: Side, u: [f64; 6]) -> LegJoints {
    let ids = leg_joint_ids(side);
    let at = |i: usize| {
        let l = k.geometry().limit(ids[i]);
        l.min + (l.max - l.min) * u[i]
    };
    LegJoints { hip_yaw: at(0), hip_roll: at(1), hip_pitch: at(2), knee: at(3), ankle_pitch: at(4), ankle_roll: at(5) }
}

fn leg_close(a: LegPose, b: LegPose) -> bool {
    [
        a.roll - b.roll,
        a.pitch - b.pitch,
        a.yaw - b.yaw,
        a.foot_roll - b.foot_roll,
        a.foot_pitch - b.foot_pitch,
        a.extension - b.extension,
    ]
    .iter()
    .all(|d| d.abs() <= TOL)
}

proptest! {
    // A fixed seed keeps runs reproducible; 2000 cases per property.
    #![proptest_config(ProptestConfig {
        cases: 2000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6e62_6821),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Every reachable leg pose (the image of the joint limits) survives interface → joints →
    /// interface, and the joints are not clamped on the way.
    #[test]
    fn leg_round_trip_over_reachable_range(k in robot(), side in side(), u in prop::array::uniform6(0.0..=1.0f64)) {
        let pose = k.joints_to_leg(leg_joints(&k, side, u));
        prop_assert!(k.leg_limit_excess(pose, side) <= TOL);
        let back = k.joints_to_leg(k.leg_to_joints(pose, side));
        prop_assert!(leg_close(pose, back), "{pose:?} -> {back:?}");
    }

    /// Interface poses drawn directly from interface ranges: the reachable ones round-trip, the
    /// others are clamped into the limits.
    #[test]
    fn leg_interface_samples(
        k in robot(), side in side(),
        roll in -0.6..0.6f64, pitch in -1.5..1.0f64, yaw in -0.8..0.8f64,
        foot_roll in -0.6..0.6f64, foot_pitch in -1.0..1.0f64, extension in 0.0..0.8f64,
    ) {
        let pose = LegPose { roll, pitch, yaw, foot_roll, foot_pitch, extension };
        let joints = k.leg_to_joints(pose, side);
        let values = [joints.hip_yaw, joints.hip_roll, joints.hip_pitch, joints.knee, joints.ankle_pitch, joints.ankle_roll];
        for (id, x) in leg_joint_ids(side).into_iter().zip(values) {
            prop_assert!(k.geometry().limit(id).excess(x) == 0.0, "{id:?} = {x}");
        }
        if k.leg_limit_excess(pose, side) == 0.0 {
            prop_assert!(leg_close(pose, k.joints_to_leg(joints)));
        }
    }

    /// Joints → interface → joints, away from the stretched knee (where the extension cannot
    /// resolve the knee angle to 1e-9: dη/dk → 0).
    #[test]
    fn leg_joint_round_trip(k in robot(), side in side(), u in prop::array::uniform6(0.0..=1.0f64)) {
        let mut j = leg_joints(&k, side, u);
        j.knee = j.knee.max(0.05);
        let back = k.leg_to_joints(k.joints_to_leg(j), side);
        let d = [j.hip_yaw - back.hip_yaw, j.hip_roll - back.hip_roll, j.hip_pitch - back.hip_pitch,
                 j.knee - back.knee, j.ankle_pitch - back.ankle_pitch, j.ankle_roll - back.ankle_roll];
        prop_assert!(d.iter().all(|x| x.abs() < 1e-9), "{j:?} -> {back:?}");
    }

    #[test]
    fn arm_round_trip_over_reachable_range(k in robot(), side in side(), u in prop::array::uniform3(0.0..=1.0f64)) {
        let ids = arm_joint_ids(side);
        let at = |i: usize| { let l = k.geometry().limit(ids[i]); l.min + (l.max - l.min) * u[i] };
        let pose = k.joints_to_arm(ArmJoints { shoulder_pitch: at(0), shoulder_roll: at(1), elbow: at(2) });
        prop_assert!(k.arm_limit_excess(pose, side) <= TOL);
        let back = k.joints_to_arm(k.arm_to_joints(pose, side));
        prop_assert!((pose.roll - back.roll).abs() <= TOL);
        prop_assert!((pose.pitch - back.pitch).abs() <= TOL);
        prop_assert!((pose.extension - back.extension).abs() <= TOL);
    }
}

#[test]
fn interface_meaning() {
    let k = Kinematics::new(RobotKind::KidSize);
    // Extension 0 is a stretched leg; the hip–ankle distance shrinks linearly with η.
    let straight = k.leg_to_joints(LegPose::default(), Side::Left);
    assert!(straight.knee.abs() < 1e-12 && straight.hip_pitch.abs() < 1e-12);
    let seg = k.geometry().segments;
    for eta in [0.1, 0.3, 0.5] {
        let (x, y, _) = k.ankle_below_hip(LegPose { extension: eta, ..LegPose::default() });
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
        let j = k.leg_to_joints(LegPose { extension: eta, ..LegPose::default() }, Side::Left);
        // Law of cosines on thigh, shank and the knee angle gives back L(1 − η).
        let d = (seg.thigh.powi(2) + seg.shank.powi(2) + 2.0 * seg.thigh * seg.shank * j.knee.cos()).sqrt();
        assert!((d - (seg.thigh + seg.shank) * (1.0 - eta)).abs() < 1e-12);
        // The foot stays parallel to the trunk: pitch angles sum to the foot pitch.
        assert!((j.hip_pitch + j.knee + j.ankle_pitch).abs() < 1e-12);
    }
    // The plain functions use the shipped KidSize model.
    let pose = LegPose { pitch: -0.3, extension: 0.2, ..LegPose::default() };
    assert_eq!(nbh_hal::body::kinematics::leg_to_joints(pose, Side::Right), k.leg_to_joints(pose, Side::Right));
    let arm = ArmPose { roll: 0.2, pitch: -0.5, extension: 0.3 };
    let a = nbh_hal::body::kinematics::arm_to_joints(arm, Side::Left);
    assert!(a.elbow > 0.0 && a.shoulder_pitch > arm.pitch, "elbow bends the forearm forward");
    assert!(k.geometry().limit(Joint::LeftElbow).excess(a.elbow) == 0.0);
}
