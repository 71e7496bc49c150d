//! The odometry read-out: the gait engine's own increments, composed. It is exactly the robot's
//! motion without slip noise, the same with noise (the noise moves only the true pose), and a
//! placement moves the robot but not its odometry.

use nbh_hal::body::odometry::compose;
use nbh_runtime::{Pose2, Vec3};
use nbh_sim::{GameState, RobotCommand, SimConfig, World};

fn walk(config: &SimConfig) -> World {
    let mut w = World::new(config, 3, 1, 0).unwrap();
    w.set_game_state(GameState::Playing);
    let command = RobotCommand { walk: Vec3::new(0.2, 0.05, 0.3), ..RobotCommand::default() };
    for _ in 0..400 {
        w.step(&[command]);
    }
    w
}

#[test]
fn odometry_is_the_motion_without_slip_and_ignores_placements() {
    let mut quiet = SimConfig::kid_size();
    quiet.robot.odometry_noise = 0.0;
    quiet.robot.heading_noise = 0.0;
    let start = World::new(&quiet, 3, 1, 0).unwrap().robot(0).unwrap().pose;
    let w = walk(&quiet);
    let odometry = w.odometry(0).unwrap();
    assert!(odometry.x > 0.3, "the robot walked: {odometry:?}");
    let dead_reckoned = compose(start, odometry);
    let truth = w.robot(0).unwrap().pose;
    assert!((dead_reckoned.position() - truth.position()).norm() < 1e-9, "{dead_reckoned:?} vs {truth:?}");
    assert!((dead_reckoned.theta - truth.theta).abs() < 1e-9);

    let noisy = walk(&SimConfig::kid_size());
    assert_eq!(noisy.odometry(0), Some(odometry), "the gait measured the same steps");
    let slipped = (noisy.robot(0).unwrap().pose.position() - truth.position()).norm();
    // A few millimetres over this walk (how many depends on the seeded draws).
    assert!(slipped > 0.002, "the noisy world moved the robot elsewhere ({slipped} m)");

    let mut placed = noisy.clone();
    assert!(placed.place_robot(0, Pose2::new(-2.0, 1.0, 1.0)));
    assert_eq!(placed.odometry(0), Some(odometry));
    assert_eq!(placed.odometry(1), None);
}
