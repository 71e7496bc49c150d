//! Gait engine: continuity under abrupt target changes, standing and stepping in place for a zero
//! target, left/right symmetry, and odometry that matches the command.
//!
//! Stated tolerances: joint targets change by at most 0.08 rad per 12 ms step (6.7 rad/s, the
//! RX-64's no-load speed) whatever the target does. Odometry over whole gait cycles of steady
//! walking: the mean velocity in the robot frame matches the command within 2 % of the speed
//! limits; the integrated pose matches the commanded constant twist within 1 % of the distance
//! plus 1 cm for straight walks and within 6 % plus 2.5 cm when turning (the trunk's lateral sway
//! and its pivoting about the support hip turn with the heading, which a constant twist lacks);
//! the heading within 1 % plus 0.02 rad.

use std::f64::consts::PI;

use nbh_hal::body::gait::{GaitOutput, pattern};
use nbh_hal::body::odometry::{compose, inverse};
use nbh_hal::body::{BodyJoints, GaitEngine, Kinematics, RobotKind};
use nbh_runtime::{Pose2, Vec2, Vec3};

const DT: f64 = 0.012;
const MAX_STEP_CHANGE: f64 = 0.08;

fn max_change(a: &BodyJoints, b: &BodyJoints) -> f64 {
    let (a, b) = (a.to_vector(), b.to_vector());
    a.0.iter().zip(b.0.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn steps(seconds: f64) -> usize {
    (seconds / DT).round() as usize
}

#[test]
fn abrupt_target_changes_give_continuous_joint_trajectories() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        let kin = Kinematics::new(robot);
        let mut gait = GaitEngine::for_robot(robot, DT);
        let p = *gait.params();
        let extremes = [
            Vec3::new(p.max_vx, 0.0, 0.0),
            Vec3::new(-p.max_vx, p.max_vy, -p.max_vtheta),
            Vec3::new(10.0, -10.0, 10.0),
            Vec3::zeros(),
            Vec3::new(0.0, -p.max_vy, p.max_vtheta),
            Vec3::new(f64::NAN, 0.1, 0.0),
            Vec3::new(p.max_vx, p.max_vy, p.max_vtheta),
        ];
        let mut prev = gait.step(Vec3::zeros(), 0.0, Vec2::zeros());
        let mut worst: f64 = 0.0;
        let mut walked = false;
        for (i, target) in extremes.iter().cycle().take(28).enumerate() {
            // Jump every 0.7 s, with the gaze jumping end to end and the gyro by ±0.5 rad/s too.
            let gaze = if i % 2 == 0 { 1.0 } else { -1.0 };
            let gyro = Vec2::new(if i % 3 == 0 { 0.5 } else { -0.5 }, if i % 2 == 0 { -0.5 } else { 0.5 });
            for _ in 0..steps(0.7) {
                let out = gait.step(*target, gaze, gyro);
                worst = worst.max(max_change(&out.joints, &prev.joints));
                assert!(kin.body_limit_excess(&out.pose) == 0.0, "{robot:?}: pattern needs clamping: {:?}", out.pose);
                walked |= out.walking;
                prev = out;
            }
        }
        println!("{robot:?}: largest joint change per step {worst:.4} rad");
        assert!(walked);
        assert!(worst <= MAX_STEP_CHANGE, "{robot:?}: joint change {worst} rad in one step");
        assert_eq!(prev.faults, 4 * steps(0.7) as i64, "every NaN target component is counted");
    }
}

#[test]
fn velocity_follows_the_target_under_limits() {
    let mut gait = GaitEngine::new(DT);
    let p = *gait.params();
    let mut out = GaitOutput::default();
    for i in 1..=steps(2.0) {
        out = gait.step(Vec3::new(5.0, 0.0, 0.0), 0.0, Vec2::zeros());
        let raw_limit = p.max_ax * DT * i as f64;
        assert!(out.velocity.x <= raw_limit + 1e-12, "acceleration limited");
        assert!(out.velocity.x <= p.max_vx + 1e-12, "speed limited");
    }
    assert!((out.velocity.x - p.max_vx).abs() < 1e-12, "reaches the speed limit: {:?}", out.velocity);
}

#[test]
fn zero_target_from_rest_stands_still() {
    let mut gait = GaitEngine::new(DT);
    let first = gait.step(Vec3::zeros(), 0.0, Vec2::zeros());
    assert!(!first.walking);
    for _ in 0..steps(5.0) {
        let out = gait.step(Vec3::new(1e-4, 0.0, 0.0), 0.0, Vec2::zeros());
        assert!(!out.walking, "a target below the start threshold does not start walking");
        assert_eq!(out.joints, first.joints);
        assert_eq!(out.odometry, Pose2::default());
    }
}

#[test]
fn zero_target_while_walking_steps_in_place_then_stands() {
    let mut gait = GaitEngine::new(DT);
    let standing = gait.step(Vec3::zeros(), 0.0, Vec2::zeros());
    for _ in 0..steps(3.0) {
        gait.step(Vec3::new(0.2, 0.05, 0.3), 0.0, Vec2::zeros());
    }
    let mut in_place_lifts = 0;
    let mut stopped_after = None;
    for i in 0..steps(5.0) {
        let out = gait.step(Vec3::zeros(), 0.0, Vec2::zeros());
        let p = gait.params();
        if out.walking && out.velocity == Vec3::zeros() && out.pose.left_leg.extension > p.stand_extension + 0.01 {
            in_place_lifts += 1;
        }
        if !out.walking {
            assert_eq!(out.joints, standing.joints, "ends in the standing pose");
            if stopped_after.is_some() {
                assert_eq!(out.odometry, Pose2::default(), "no motion once standing");
            }
            stopped_after.get_or_insert(i as f64 * DT);
        }
    }
    assert!(in_place_lifts > 0, "steps in place while the activity ramps out");
    let t = stopped_after.expect("stops");
    // 0.2 m/s at 0.4 m/s² takes 0.5 s (0.3 rad/s at 2 rad/s² less), then the 0.35 s ramp.
    assert!(t <= 0.5 + 0.35 + 2.0 * DT, "stopped after {t} s");
}

#[test]
fn pattern_is_mirror_symmetric() {
    let p = RobotKind::KidSize.model().gait;
    for i in 0..100 {
        let phase = -PI + 2.0 * PI * f64::from(i) / 100.0;
        for v in [Vec3::new(0.2, 0.0, 0.0), Vec3::new(0.1, 0.08, -0.5), Vec3::new(-0.1, -0.1, 1.0)] {
            let gyro = Vec2::new(0.3, -0.2);
            let twist = 0.25;
            let a = pattern(&p, 0.25, phase, v, 0.8, gyro, twist);
            let shifted = nbh_hal::body::gait::wrap_angle(phase + PI);
            let b = pattern(&p, 0.25, shifted, Vec3::new(v.x, -v.y, -v.z), 0.8, Vec2::new(-gyro.x, gyro.y), -twist);
            let m = a.mirrored();
            let close = |x: f64, y: f64| (x - y).abs() < 1e-12;
            for (l, r) in [(m.left_leg, b.left_leg), (m.right_leg, b.right_leg)] {
                assert!(
                    close(l.roll, r.roll)
                        && close(l.pitch, r.pitch)
                        && close(l.yaw, r.yaw)
                        && close(l.foot_roll, r.foot_roll)
                        && close(l.foot_pitch, r.foot_pitch)
                        && close(l.extension, r.extension),
                    "phase {phase}, v {v:?}: {l:?} vs {r:?}"
                );
            }
            for (l, r) in [(m.left_arm, b.left_arm), (m.right_arm, b.right_arm)] {
                assert!(close(l.roll, r.roll) && close(l.pitch, r.pitch) && close(l.extension, r.extension));
            }
            assert!(close(m.trunk.yaw, b.trunk.yaw));
        }
    }
}

/// Walks with a constant target; over whole gait cycles after a 3 s run-in (between two phase
/// wraps) returns the relative pose, its duration, the unwrapped turn, and the mean robot-frame
/// velocity.
fn steady_walk(robot: RobotKind, target: Vec3, seconds: f64) -> (Pose2, f64, f64, Vec3) {
    let mut gait = GaitEngine::for_robot(robot, DT);
    let mut pose = Pose2::default();
    let mut turn = 0.0;
    let mut sum = Vec3::zeros();
    let mut prev_phase = f64::NAN;
    let mut marks = Vec::new();
    for i in 0..steps(seconds) {
        let out = gait.step(target, 0.0, Vec2::zeros());
        pose = compose(pose, out.odometry);
        turn += out.odometry.theta;
        if !marks.is_empty() {
            sum += Vec3::new(out.odometry.x, out.odometry.y, out.odometry.theta);
        }
        if i as f64 * DT >= 3.0 && out.phase < prev_phase {
            marks.push((i, pose, turn, sum));
        }
        prev_phase = out.phase;
    }
    let (&(i0, p0, t0, s0), &(i1, p1, t1, s1)) = (marks.first().expect("wraps"), marks.last().expect("wraps"));
    let t = (i1 - i0) as f64 * DT;
    (compose(inverse(p0), p1), t, t1 - t0, (s1 - s0) / t)
}

/// The pose after moving with a constant twist for time t (the exponential map of SE(2)).
fn twist_pose(v: Vec3, t: f64) -> Pose2 {
    let th = v.z * t;
    if v.z.abs() < 1e-12 {
        return Pose2::new(v.x * t, v.y * t, 0.0);
    }
    Pose2::new(
        (v.x * th.sin() - v.y * (1.0 - th.cos())) / v.z,
        (v.x * (1.0 - th.cos()) + v.y * th.sin()) / v.z,
        nbh_hal::body::gait::wrap_angle(th),
    )
}

#[test]
fn odometry_matches_the_commanded_walk() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        let p = robot.model().gait;
        for target in [
            Vec3::new(0.2, 0.0, 0.0),
            Vec3::new(-0.15, 0.0, 0.0),
            Vec3::new(0.0, 0.1, 0.0),
            Vec3::new(0.12, -0.06, 0.0),
            Vec3::new(0.0, 0.0, 0.8),
            Vec3::new(0.15, 0.05, 0.4),
        ] {
            let (measured, t, turn, mean) = steady_walk(robot, target, 12.0);
            let what = format!("{robot:?} {target:?}: mean velocity {mean:?}, moved {measured:?} in {t} s");
            assert!((mean.x - target.x).abs() <= 0.02 * p.max_vx, "{what}");
            assert!((mean.y - target.y).abs() <= 0.02 * p.max_vy, "{what}");
            assert!((mean.z - target.z).abs() <= 0.02 * p.max_vtheta, "{what}");

            let expected = twist_pose(target, t);
            let distance = target.x.hypot(target.y) * t;
            let pos_err = (measured.x - expected.x).hypot(measured.y - expected.y);
            let allowed = if target.z == 0.0 { 0.01 * distance + 0.01 } else { 0.06 * distance + 0.025 };
            assert!(pos_err <= allowed, "{what}: {pos_err} m from the commanded {expected:?}");
            assert!((turn - target.z * t).abs() <= 0.01 * (target.z * t).abs() + 0.02, "{what}: turned {turn}");
        }
    }
}

#[test]
fn mirrored_command_gives_mirrored_odometry() {
    let (a, _, ta, va) = steady_walk(RobotKind::KidSize, Vec3::new(0.1, 0.06, 0.3), 10.0);
    let (b, _, tb, vb) = steady_walk(RobotKind::KidSize, Vec3::new(0.1, -0.06, -0.3), 10.0);
    // The measurement windows start at the same phase, which is half a cycle apart in the
    // mirrored gait, so compare turns and mean velocities.
    // (Distances differ by the sway-heading coupling, which depends on the window's phase.)
    assert!((ta + tb).abs() < 0.01, "{a:?} vs {b:?}");
    assert!((va.x - vb.x).abs() < 0.003 && (va.y + vb.y).abs() < 0.003 && (va.z + vb.z).abs() < 0.003);
}

#[test]
fn gaze_twists_the_trunk_within_limits() {
    let mut gait = GaitEngine::new(DT);
    let p = *gait.params();
    let mut prev = 0.0;
    for _ in 0..steps(2.0) {
        let out = gait.step(Vec3::new(0.1, 0.0, 0.0), 5.0, Vec2::zeros());
        assert!(out.pose.trunk.yaw - prev <= p.twist_rate * DT + 1e-12);
        prev = out.pose.trunk.yaw;
        assert_eq!(out.joints.trunk.yaw, out.pose.trunk.yaw.min(1.0));
    }
    assert!((prev - p.max_twist).abs() < 1e-12);
}

#[test]
fn foot_angles_respond_to_trunk_angular_velocity() {
    let mut calm = GaitEngine::new(DT);
    let mut shaken = GaitEngine::new(DT);
    let p = *calm.params();
    for i in 0..steps(1.0) {
        let a = calm.step(Vec3::new(0.1, 0.0, 0.0), 0.0, Vec2::zeros());
        let b = shaken.step(Vec3::new(0.1, 0.0, 0.0), 0.0, Vec2::new(0.5, 1.0));
        let dp = b.pose.left_leg.foot_pitch - a.pose.left_leg.foot_pitch;
        let dr = b.pose.right_leg.foot_roll - a.pose.right_leg.foot_roll;
        assert!(dp >= 0.0 && dr >= 0.0 && dp <= p.gyro_limit + 1e-12);
        // The feedback is low-pass filtered; after ten time constants it has settled.
        if i as f64 * DT > 10.0 * p.gyro_time_constant {
            assert!((dp - (p.gyro_pitch_gain * 1.0).min(p.gyro_limit)).abs() < 1e-4, "{dp}");
            assert!((dr - (p.gyro_roll_gain * 0.5).min(p.gyro_limit)).abs() < 1e-4, "{dr}");
        }
        assert_eq!(a.odometry, b.odometry, "foot angles do not move the trunk");
    }
}
