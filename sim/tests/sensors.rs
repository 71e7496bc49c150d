//! Simulated sensors: camera coverage, range limits (shorter while walking), occlusion, false
//! negatives and false positives, noise growing with range (linearly, and with its square by
//! ground projection), confidences, and an IMU that shows a fall.

use nbh_runtime::{Pose2, Vec2, Vec3};
use nbh_sim::{GameState, RobotCommand, SimConfig, World};

fn exact() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.camera.noise_base = 0.0;
    c.camera.noise_per_m = 0.0;
    c.camera.bearing_noise = 0.0;
    c.camera.miss_base = 0.0;
    c.camera.miss_per_m = 0.0;
    c.camera.velocity_noise = 0.0;
    c.camera.elevation_noise = 0.0;
    c.camera.false_ball = 0.0;
    c.camera.false_obstacle = 0.0;
    c
}

fn world(c: &SimConfig, robots: usize) -> World {
    let mut w = World::new(c, 9, robots, 0).unwrap();
    w.set_game_state(GameState::Playing);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    w
}

#[test]
fn the_ball_is_seen_all_around_in_the_robot_frame_within_range() {
    let c = exact();
    let mut w = world(&c, 1);
    for k in 0..12 {
        let a = k as f64 * std::f64::consts::TAU / 12.0;
        w.place_ball(Vec2::new(2.0 * a.cos(), 2.0 * a.sin()), Vec2::zeros());
        let p = w.percepts(0).ball;
        assert!(p.conf > 0.5, "bearing {a}: three 140° cameras cover all around");
        assert!((p.pos - Vec2::new(2.0 * a.cos(), 2.0 * a.sin())).norm() < 1e-9);
    }
    // Turn the robot: the percept turns with it.
    w.place_robot(0, Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
    w.place_ball(Vec2::new(0.0, 1.0), Vec2::new(0.0, 0.5));
    let p = w.percepts(0);
    assert!((p.ball.pos - Vec2::new(1.0, 0.0)).norm() < 1e-9);
    assert!((p.ball_velocity - Vec2::new(0.5, 0.0)).norm() < 1e-9);
    // Out of range, and too close to see below the cameras.
    w.place_ball(Vec2::new(-c.camera.ball_range - 0.1, 0.0), Vec2::zeros());
    assert_eq!(w.percepts(0).ball.conf, 0.0);
    w.place_ball(Vec2::new(0.05, 0.0), Vec2::zeros());
    assert_eq!(w.percepts(0).ball.conf, 0.0);
}

#[test]
fn confidence_falls_with_range_and_the_ball_range_is_shorter_while_walking() {
    let c = exact();
    let mut w = world(&c, 1);
    w.place_ball(Vec2::new(1.0, 0.0), Vec2::zeros());
    let near = w.percepts(0).ball.conf;
    w.place_ball(Vec2::new(3.5, 0.0), Vec2::zeros());
    let far = w.percepts(0).ball.conf;
    assert!(near > far && far > 0.5);
    let walk = RobotCommand { walk: Vec3::new(0.05, 0.0, 0.0), ..Default::default() };
    for _ in 0..50 {
        w.step(&[walk]);
    }
    let x = w.robot(0).unwrap().pose.x;
    w.place_ball(Vec2::new(x + 3.5, 0.0), Vec2::zeros());
    assert_eq!(w.percepts(0).ball.conf, 0.0, "motion blur");
    w.place_ball(Vec2::new(x + 2.0, 0.0), Vec2::zeros());
    assert!(w.percepts(0).ball.conf > 0.5);
}

#[test]
fn another_robot_hides_the_ball_and_is_the_obstacle() {
    let c = exact();
    let mut w = world(&c, 2);
    w.place_robot(1, Pose2::new(1.0, 0.0, 0.0));
    w.place_ball(Vec2::new(2.0, 0.0), Vec2::zeros());
    let p = w.percepts(0);
    assert_eq!(p.ball.conf, 0.0);
    assert!((p.obstacle.pos - Vec2::new(1.0, 0.0)).norm() < 1e-9 && p.obstacle.conf > 0.5);
    w.place_ball(Vec2::new(2.0, 0.6), Vec2::zeros());
    assert!(w.percepts(0).ball.conf > 0.0);
}

#[test]
fn goals_and_posts_are_identified_for_the_team() {
    let c = exact();
    let mut w = world(&c, 1);
    let hl = w.field().half_length;
    let p = w.percepts(0);
    assert!((p.opponent_goal.pos - Vec2::new(hl, 0.0)).norm() < 1e-9);
    assert!((p.own_goal.pos - Vec2::new(-hl, 0.0)).norm() < 1e-9);
    // Opponent goal's left post, seen by its defender, is on our right.
    assert!(p.goalposts[2].pos.y < 0.0 && p.goalposts[3].pos.y > 0.0);
    assert!(p.markers[1].conf == 0.0, "the centre mark is under the robot");
}

#[test]
fn landmark_poles_are_seen_in_field_order_and_corner_poles_only_where_they_stand() {
    let c = exact();
    let mut w = world(&c, 1);
    // At the centre mark facing +x: the pole at −y is on the right, the one at +y on the left.
    let y = w.field().half_width + c.field.landmark_pole_offset;
    let p = w.percepts(0);
    assert!((p.landmark_poles[0].pos - Vec2::new(0.0, -y)).norm() < 1e-9, "{:?}", p.landmark_poles);
    assert!((p.landmark_poles[1].pos - Vec2::new(0.0, y)).norm() < 1e-9);
    assert!(p.landmark_poles.iter().all(|l| l.conf > 0.5));
    assert!(p.corner_poles.iter().all(|k| k.conf == 0.0), "the paper's field has no corner poles");
    let mut h = SimConfig::hl9x6();
    h.camera = c.camera.clone();
    let mut w = World::new(&h, 1, 1, 0).unwrap();
    w.place_robot(0, nbh_runtime::Pose2::new(0.0, 0.0, 0.0));
    let p = w.percepts(0);
    assert!(p.landmark_poles.iter().all(|l| l.conf == 0.0));
    assert!((p.corner_poles[3].pos - Vec2::new(4.5, 3.0)).norm() < 1e-9, "{:?}", p.corner_poles);
}

#[test]
fn noise_and_misses_are_as_configured() {
    let mut c = exact();
    c.camera.noise_per_m = 0.1;
    c.camera.miss_base = 0.2;
    let mut w = world(&c, 1);
    let n = 4000;
    let mut seen = 0;
    let mut err = [0.0f64; 2];
    for (k, d) in [1.0, 3.0].iter().enumerate() {
        w.place_ball(Vec2::new(*d, 0.0), Vec2::zeros());
        for _ in 0..n {
            let p = w.percepts(0).ball;
            if p.conf > 0.0 {
                seen += 1;
                err[k] += (p.pos.x - d).powi(2);
            }
        }
    }
    let rate = seen as f64 / (2 * n) as f64;
    assert!((rate - 0.8).abs() < 0.03, "{rate}");
    let sd = err.map(|e| (e / (0.8 * n as f64)).sqrt());
    assert!((sd[0] - 0.1).abs() < 0.01 && (sd[1] - 0.3).abs() < 0.03, "{sd:?}");
}

#[test]
fn ground_projection_noise_grows_with_the_square_of_the_range() {
    let mut c = exact();
    c.camera.elevation_noise = 0.01;
    let mut w = world(&c, 1);
    let n = 4000;
    let h = c.camera.height;
    for d in [1.0, 2.0, 4.0] {
        w.place_ball(Vec2::new(d, 0.0), Vec2::zeros());
        let err: f64 = (0..n).map(|_| (w.percepts(0).ball.pos.x - d).powi(2)).sum();
        let sd = (err / n as f64).sqrt();
        let expected = 0.01 * (d * d + h * h) / h;
        assert!((sd / expected - 1.0).abs() < 0.06, "at {d} m: σ {sd} vs {expected}");
    }
}

#[test]
fn false_balls_and_obstacles_appear_at_their_rate_in_the_front_cameras_view() {
    let mut c = exact();
    c.camera.false_ball = 0.2;
    c.camera.false_obstacle = 0.1;
    let mut w = world(&c, 1);
    // The real ball is out of range: every ball percept is a false one.
    w.place_ball(Vec2::new(0.0, 0.0) + Vec2::new(-9.0, 0.0), Vec2::zeros());
    let n = 5000;
    let (mut balls, mut obstacles) = (0, 0);
    let half_fov = 0.5 * c.camera.horizontal_fov;
    for _ in 0..n {
        let p = w.percepts(0);
        if p.ball.conf > 0.0 {
            balls += 1;
            let (range, bearing) = (p.ball.pos.norm(), p.ball.pos.y.atan2(p.ball.pos.x));
            assert!(range <= c.camera.ball_range + 1e-9 && bearing.abs() <= half_fov + 1e-9, "{:?}", p.ball);
            assert!((p.ball.conf - (1.0 - 0.5 * range / c.camera.ball_range)).abs() < 1e-9);
        }
        obstacles += usize::from(p.obstacle.conf > 0.0);
    }
    let (ball_rate, obstacle_rate) = (balls as f64 / n as f64, obstacles as f64 / n as f64);
    assert!((ball_rate - 0.2).abs() < 0.02 && (obstacle_rate - 0.1).abs() < 0.015, "{ball_rate} {obstacle_rate}");
    // A real ball in view is never replaced by a false one.
    w.place_ball(Vec2::new(1.0, 0.0), Vec2::zeros());
    assert!((0..200).all(|_| (w.percepts(0).ball.pos - Vec2::new(1.0, 0.0)).norm() < 1e-9));
}

#[test]
fn the_imu_reads_upright_still_and_shows_a_fall() {
    let mut c = SimConfig::kid_size();
    c.imu.accel_noise = 0.0;
    c.imu.gyro_noise = 0.0;
    c.imu.accel_bias = 0.0;
    c.imu.gyro_bias = 0.0;
    c.contact.safe_speed = 0.0;
    c.contact.fall_per_speed = 1e6;
    let mut w = world(&c, 2);
    let still = w.imu(0);
    assert_eq!(still.accel, Vec2::zeros());
    assert_eq!(still.gyro, Vec2::zeros());
    w.place_robot(1, Pose2::new(0.6, 0.0, std::f64::consts::PI));
    let walk = RobotCommand { walk: Vec3::new(0.3, 0.0, 0.0), ..Default::default() };
    let mut max_tilt: f64 = 0.0;
    let mut max_rate: f64 = 0.0;
    for _ in 0..600 {
        w.step(&[walk, walk]);
        let imu = w.imu(0);
        max_tilt = max_tilt.max(imu.accel.norm());
        max_rate = max_rate.max(imu.gyro.norm());
    }
    assert!(max_tilt > 0.95, "lying reads about 1 g along a trunk axis: {max_tilt}");
    assert!(max_rate > 1.0, "{max_rate}");
    // Reading sensors does not change the physics.
    let mut a = world(&c, 2);
    let mut b = a.clone();
    for _ in 0..100 {
        a.step(&[walk, walk]);
        b.percepts(0);
        b.imu(1);
        b.step(&[walk, walk]);
    }
    assert_eq!(a.snapshot(), b.snapshot());
}
