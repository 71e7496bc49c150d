//! Benchmarks of the body skills. The target: one gait step (pattern generation plus the
//! kinematic interface for both legs and arms) under 2 µs. Also measured: the kinematic interface
//! alone, one attitude filter step and one motion step. Criterion prints the estimates; the
//! medians are in target/criterion/<name>/new/estimates.json.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nbh_hal::body::{AttitudeEstimator, BodyPose, GaitEngine, KickMotion, Kinematics, LegPose, RobotKind, Side};
use nbh_runtime::{Vec2, Vec3};

const DT: f64 = 0.012;

fn gait_step(c: &mut Criterion) {
    // Targets that change every step, so the engine never settles into a trivial state.
    let targets =
        [Vec3::new(0.2, 0.0, 0.3), Vec3::new(0.25, -0.05, 0.0), Vec3::new(0.1, 0.1, -0.5), Vec3::new(-0.1, 0.05, 0.2)];
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        let mut gait = GaitEngine::for_robot(robot, DT);
        for _ in 0..200 {
            gait.step(targets[0], 0.0, Vec2::zeros());
        }
        let mut i = 0usize;
        c.bench_function(&format!("gait_step/{robot:?}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                black_box(gait.step(black_box(targets[i]), black_box(0.1), black_box(Vec2::new(0.05, -0.02))))
            })
        });
    }
}

fn kinematics(c: &mut Criterion) {
    let kin = Kinematics::new(RobotKind::KidSize);
    let mut pose = BodyPose::default();
    pose.left_leg = LegPose { roll: 0.05, pitch: -0.2, yaw: 0.1, foot_roll: 0.01, foot_pitch: 0.02, extension: 0.1 };
    pose.right_leg = pose.left_leg.mirrored();
    c.bench_function("body_to_joints", |b| b.iter(|| black_box(kin.body_to_joints(black_box(&pose)))));
    let joints = kin.leg_to_joints(pose.left_leg, Side::Left);
    c.bench_function("joints_to_leg", |b| b.iter(|| black_box(kin.joints_to_leg(black_box(joints)))));
}

fn attitude_step(c: &mut Criterion) {
    let mut est = AttitudeEstimator::new(DT);
    let mut k = 0u32;
    c.bench_function("attitude_step", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let wobble = f64::from(k % 7) * 1e-3;
            black_box(est.step(black_box(Vec2::new(-0.1 + wobble, 0.02)), black_box(Vec2::new(0.01, wobble))))
        })
    });
}

fn kick_step(c: &mut Criterion) {
    let mut kick = KickMotion::new(DT);
    let mut n = 0u32;
    c.bench_function("kick_step", |b| {
        b.iter(|| {
            n = n.wrapping_add(1);
            // Trigger held for the kick, released briefly so it restarts.
            black_box(kick.step(black_box(!n.is_multiple_of(300)), Side::Left, 0.8, 0.1))
        })
    });
}

criterion_group!(benches, gait_step, kinematics, attitude_step, kick_step);
criterion_main!(benches);
