//! Motions: every trajectory stays within the joint limits without clamping, moves by a bounded
//! amount per step, reports monotone progress, and ends in the expected pose; the trigger
//! protocol lets behaviors chain on `done`.

use nbh_hal::body::motions::{BEND_HOLD_S, MotionOutput, RELAX_TIME_S, lying_pose};
use nbh_hal::body::{
    BodyJoints, BodyPose, GaitEngine, GetupMotion, GoalieMotion, GoalieMotions, KickMotion, Kinematics, Posture,
    RelaxMotion, RobotKind, Side,
};

const DT: f64 = 0.012;
/// Largest joint change per step in a motion, rad: 6.7 rad/s, the RX-64's no-load speed (as for
/// the gait), so the servos can follow every motion.
const MAX_STEP_CHANGE: f64 = 0.08;

fn max_change(a: &BodyJoints, b: &BodyJoints) -> f64 {
    let (a, b) = (a.to_vector(), b.to_vector());
    a.0.iter().zip(b.0.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Runs a motion with the trigger held until done; checks the per-step properties and returns
/// the outputs.
fn run(robot: RobotKind, name: &str, mut step: impl FnMut(bool) -> MotionOutput) -> Vec<MotionOutput> {
    let kin = Kinematics::new(robot);
    let idle = step(false);
    assert!(!idle.active && !idle.done && idle.progress == 0.0, "{name}: idle before the trigger");
    let mut outputs = vec![idle];
    for _ in 0..2000 {
        let out = step(true);
        let prev = outputs.last().copied().unwrap_or_default();
        let excess = kin.body_limit_excess(&out.pose);
        assert!(excess <= 1e-12, "{robot:?} {name}: pose beyond joint limits by {excess} rad: {:?}", out.pose);
        assert_eq!(out.joints, kin.body_to_joints(&out.pose));
        let change = max_change(&out.joints, &prev.joints);
        assert!(change <= MAX_STEP_CHANGE, "{robot:?} {name}: joint change {change} rad in one step");
        assert!(out.progress >= prev.progress && (0.0..=1.0).contains(&out.progress), "{name}: progress");
        assert!((0.0..=1.0).contains(&out.stiffness));
        outputs.push(out);
        if out.done {
            assert!(!out.active && out.progress == 1.0);
            return outputs;
        }
        assert!(out.active, "{name}: active until done");
    }
    panic!("{robot:?} {name}: never finished");
}

fn close(a: &BodyPose, b: &BodyPose) -> bool {
    let kin = Kinematics::new(RobotKind::TeenSize);
    max_change(&kin.body_to_joints(a), &kin.body_to_joints(b)) < 1e-12
}

fn standing(robot: RobotKind) -> BodyPose {
    GaitEngine::for_robot(robot, DT).standing_pose()
}

#[test]
fn kicks_stay_in_limits_and_return_to_standing() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        for leg in [Side::Left, Side::Right] {
            for strength in [0.0, 0.5, 1.0, 7.0, f64::NAN] {
                for yaw in [-0.35, 0.0, 0.35, -2.0] {
                    let mut kick = KickMotion::for_robot(robot, DT);
                    let name = format!("kick {leg:?} {strength} {yaw}");
                    let outputs = run(robot, &name, |t| kick.step(t, leg, strength, yaw));
                    let last = outputs.last().expect("ran");
                    assert!(close(&last.pose, &standing(robot)), "{name}: ends standing");
                    // The trigger protocol: done is held until the trigger is released.
                    let held = kick.step(true, leg, strength, yaw);
                    assert!(held.done && close(&held.pose, &last.pose));
                    let released = kick.step(false, leg, strength, yaw);
                    assert!(!released.done && !released.active && released.progress == 0.0);
                }
            }
        }
    }
}

#[test]
fn kick_parameters_shape_the_kick() {
    let kick = KickMotion::new(DT);
    let reach = |strength: f64, leg: Side| {
        let seq = kick.sequence(leg, strength, 0.0);
        seq.frames().iter().map(|k| k.pose.leg(leg).pitch).fold(f64::INFINITY, f64::min)
    };
    assert!(reach(1.0, Side::Left) < reach(0.0, Side::Left) - 0.25, "a stronger kick swings further forward");
    let fast = kick.sequence(Side::Left, 1.0, 0.0).duration();
    let slow = kick.sequence(Side::Left, 0.0, 0.0).duration();
    assert!(fast < slow, "a stronger kick is faster");
    // The yaw correction turns the kicking leg, the other leg keeps its yaw.
    let turned = kick.sequence(Side::Right, 0.5, 0.3);
    let max_yaw = turned.frames().iter().map(|k| k.pose.right_leg.yaw).fold(f64::NEG_INFINITY, f64::max);
    assert!((max_yaw - 0.3).abs() < 1e-12);
    assert!(turned.frames().iter().all(|k| k.pose.left_leg.yaw.abs() < 1e-12));
    // Left and right kicks are mirror images.
    let left = kick.sequence(Side::Left, 0.5, 0.2);
    let right = kick.sequence(Side::Right, 0.5, -0.2);
    for (l, r) in left.frames().iter().zip(right.frames()) {
        assert!(close(&l.pose.mirrored(), &r.pose) && l.duration == r.duration);
    }
}

#[test]
fn kick_parameters_are_latched() {
    let mut a = KickMotion::new(DT);
    let mut b = KickMotion::new(DT);
    a.step(true, Side::Left, 1.0, 0.2);
    b.step(true, Side::Left, 1.0, 0.2);
    for _ in 0..200 {
        let x = a.step(true, Side::Left, 1.0, 0.2);
        let y = b.step(true, Side::Right, 0.0, -0.3);
        assert_eq!(x, y);
    }
}

#[test]
fn getup_sequences_from_prone_and_supine() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        for posture in [Posture::Prone, Posture::Supine] {
            let mut getup = GetupMotion::for_robot(robot, DT);
            let name = format!("getup {posture:?}");
            let outputs = run(robot, &name, |t| getup.step(t, posture));
            assert!(close(&outputs[1].pose, &getup_start(robot, &outputs)), "{name}: starts from lying");
            assert!(close(&outputs.last().expect("ran").pose, &standing(robot)), "{name}: ends standing");
            let duration = (outputs.len() - 1) as f64 * DT;
            assert!((2.5..5.0).contains(&duration), "{name}: {duration} s");
        }
        // Not lying: nothing to get up from.
        for posture in [Posture::Upright, Posture::Falling, Posture::Side] {
            let mut getup = GetupMotion::for_robot(robot, DT);
            let out = getup.step(true, posture);
            assert!(!out.active && !out.done);
        }
    }
}

/// The lying pose the get-ups start from, nudged by one step of the first blend.
fn getup_start(robot: RobotKind, outputs: &[MotionOutput]) -> BodyPose {
    let lying = lying_pose(&standing(robot));
    // One 12 ms step into a 0.4 s raised-cosine blend moves by well under 1 % of the way.
    let kin = Kinematics::new(robot);
    let d = max_change(&kin.body_to_joints(&lying), &outputs[1].joints);
    assert!(d < 0.01, "first get-up step is {d} rad from the lying pose");
    outputs[1].pose
}

#[test]
fn getup_latches_the_posture() {
    let mut a = GetupMotion::new(DT);
    let first = a.step(true, Posture::Supine);
    assert!(first.active);
    let mut b = GetupMotion::new(DT);
    b.step(true, Posture::Supine);
    for _ in 0..100 {
        assert_eq!(a.step(true, Posture::Prone), b.step(true, Posture::Supine));
    }
}

#[test]
fn goalie_motions() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        let stand = standing(robot);
        let mut ends = Vec::new();
        for motion in [GoalieMotion::DiveLeft, GoalieMotion::DiveRight, GoalieMotion::BendForward] {
            let mut goalie = GoalieMotions::for_robot(robot, DT);
            let name = format!("goalie {motion:?}");
            let outputs = run(robot, &name, |t| goalie.step(t, motion));
            let last = *outputs.last().expect("ran");
            let expected = goalie.sequence(motion).expect("has a sequence").end();
            assert!(close(&last.pose, &expected), "{name}: ends in its final keyframe");
            ends.push((motion, last, outputs.len()));
        }
        let (_, left, _) = ends[0];
        let (_, right, _) = ends[1];
        assert!(close(&left.pose.mirrored(), &right.pose), "dives are mirror images");
        assert!(left.pose.left_arm.roll > 2.0, "the arm on the diving side is raised");
        assert!(left.stiffness < 0.5, "softened for the impact");
        let (_, bend, steps) = ends[2];
        assert!(close(&bend.pose, &stand), "the bend returns to standing");
        assert!((steps - 1) as f64 * DT >= BEND_HOLD_S, "the bend holds");
        let mut goalie = GoalieMotions::for_robot(robot, DT);
        assert!(!goalie.step(true, GoalieMotion::Idle).active, "Idle does nothing");
    }
}

#[test]
fn bend_spreads_the_arms() {
    let goalie = GoalieMotions::new(DT);
    let seq = goalie.sequence(GoalieMotion::BendForward).expect("bend");
    let low = seq.frames()[0].pose;
    assert!(low.left_arm.roll > 1.0 && low.right_arm.roll < -1.0 && low.trunk.pitch > 0.5);
}

#[test]
fn relax_before_impact() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        let mut relax = RelaxMotion::for_robot(robot, DT);
        let outputs = run(robot, "relax", |falling| relax.step(falling));
        let last = *outputs.last().expect("ran");
        assert_eq!(last.stiffness, 0.0);
        assert!(close(&last.pose, &lying_pose(&standing(robot))));
        let duration = (outputs.len() - 1) as f64 * DT;
        assert!(duration <= RELAX_TIME_S + DT, "relaxed within {duration} s");
        // Stays relaxed while falling, recovers full stiffness when no longer falling.
        for _ in 0..100 {
            let out = relax.step(true);
            assert!(out.done && out.stiffness == 0.0);
        }
        let out = relax.step(false);
        assert!(!out.done && out.stiffness == 1.0);
        // Stiffness falls monotonically during the relax.
        for w in outputs[1..].windows(2) {
            assert!(w[1].stiffness <= w[0].stiffness);
        }
    }
}
