//! The kick-off rule: until the ball is in play (touched, or `game.kick_off_time` after playing
//! started), the team that does not kick off stays out of the centre circle.

use nbh_runtime::{Pose2, Vec3};
use nbh_sim::{GameState, RobotCommand, SimConfig, Team, World};

fn short_game() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.game.initial_time = 0.24;
    c.game.ready_time = 1.2;
    c.game.set_time = 0.6;
    c.robot.odometry_noise = 0.0;
    c.robot.heading_noise = 0.0;
    c
}

/// Home kicks off. Robot 0 (home) and robot 1 (away) stand 1.5 m from the centre mark on the
/// x axis, in their own halves, facing the ball; in playing both walk to it.
fn kick_off_world(c: &SimConfig) -> World {
    let mut w = World::new(c, 12, 1, 1).unwrap();
    while w.game().state() != GameState::Set {
        w.step(&[]);
    }
    assert_eq!(w.game().kick_off(), Team::Home);
    w.place_robot(0, Pose2::new(-1.5, 0.0, 0.0));
    w.place_robot(1, Pose2::new(1.5, 0.0, std::f64::consts::PI));
    while w.game().state() != GameState::Playing {
        w.step(&[]);
    }
    w
}

fn distance_to_centre(w: &World, robot: usize) -> f64 {
    w.robot(robot).unwrap().pose.position().norm()
}

#[test]
fn the_other_team_waits_outside_the_centre_circle_until_the_kick_off_time_is_up() {
    let c = short_game();
    let mut w = kick_off_world(&c);
    let edge = w.field().centre_circle_radius + c.robot.radius;
    // Only the away robot walks; the ball is never touched.
    let walk = RobotCommand { walk: Vec3::new(0.2, 0.0, 0.0), ..Default::default() };
    let ticks = (c.game.kick_off_time / c.dt).round() as u64;
    let start = w.tick();
    let mut closest = f64::INFINITY;
    while w.tick() < start + ticks - 1 {
        w.step(&[RobotCommand::default(), walk]);
        closest = closest.min(distance_to_centre(&w, 1));
    }
    assert!((closest - edge).abs() < 1e-9, "waited at the edge: {closest} vs {edge}");
    for _ in 0..200 {
        w.step(&[RobotCommand::default(), walk]);
    }
    assert!(distance_to_centre(&w, 1) < edge - 0.1, "in the circle after the kick-off time");
}

#[test]
fn the_kicking_team_may_enter_and_a_touch_puts_the_ball_in_play() {
    let c = short_game();
    let mut w = kick_off_world(&c);
    let edge = w.field().centre_circle_radius + c.robot.radius;
    let walk = RobotCommand { walk: Vec3::new(0.2, 0.0, 0.0), ..Default::default() };
    // Both walk to the ball; home gets there first and touches it.
    let mut touched_at = None;
    let mut entered_at = None;
    let ticks = (c.game.kick_off_time / c.dt).round() as u64;
    for t in 0..ticks {
        w.step(&[walk, walk]);
        if touched_at.is_none() && w.last_touch() == Some(0) {
            touched_at = Some(t);
        }
        if entered_at.is_none() && distance_to_centre(&w, 1) < edge - 0.01 {
            entered_at = Some(t);
        }
    }
    let touched_at = touched_at.expect("home touched the ball before the kick-off time was up");
    let entered_at = entered_at.expect("away entered the circle after the touch, before the time was up");
    assert!(entered_at > touched_at, "away entered at tick {entered_at}, the touch was at {touched_at}");
    assert!(distance_to_centre(&w, 0) < edge, "the kicking team may be in the circle");
}
