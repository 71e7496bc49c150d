//! The referee's rules with scripted worlds: a full kick rolls about 3 m, a goal straight from
//! the kick-off shot does not count (a goal kick instead), and a ball nobody touches for
//! `game.stall_time` is dropped on the centre mark, with the stalled time counted.

use nbh_hal::body::Side;
use nbh_runtime::{Pose2, Vec2, Vec3};
use nbh_sim::world::Event;
use nbh_sim::{GameState, Kick, RobotCommand, STALL_REPORT_SECONDS, SimConfig, Team, World};

fn quiet() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.game.initial_time = 0.24;
    c.game.ready_time = 1.2;
    c.game.set_time = 0.6;
    c.robot.odometry_noise = 0.0;
    c.robot.heading_noise = 0.0;
    c.kick.speed_noise = 0.0;
    c.kick.angle_noise = 0.0;
    c
}

/// A field of 4 m, so that a full kick from the centre mark reaches the goal.
fn short_field() -> SimConfig {
    let mut c = quiet();
    c.field.length = 4.0;
    c
}

fn kick(strength: f64) -> RobotCommand {
    RobotCommand { kick: Some(Kick { leg: Side::Left, strength, yaw: 0.0 }), ..Default::default() }
}

/// Puts robot `robot` behind `ball` facing along `heading`, the ball in front of its left foot.
fn behind(w: &mut World, c: &SimConfig, robot: usize, ball: Vec2, heading: f64) {
    let back = c.robot.radius + c.ball.radius + 0.01;
    let (s, co) = heading.sin_cos();
    // The left foot is at +foot_offset in the robot frame.
    let left = Vec2::new(-s, co) * c.kick.foot_offset;
    let pos = ball - Vec2::new(co, s) * back - left;
    assert!(w.place_robot(robot, Pose2::new(pos.x, pos.y, heading)));
}

/// Runs robot `robot`'s kick (and whatever follows) for `ticks`, collecting the events.
fn run(w: &mut World, robot: usize, command: RobotCommand, ticks: usize) -> Vec<Event> {
    let mut events = Vec::new();
    let mut commands = vec![RobotCommand::default(); w.robot_count()];
    commands[robot] = command;
    events.extend(w.step(&commands).iter().copied());
    for _ in 0..ticks {
        events.extend(w.step(&[]).iter().copied());
    }
    events
}

/// A 1 v 1 world just after the home kick-off (set → playing), both robots far from the ball.
fn after_kick_off(c: &SimConfig) -> World {
    let mut w = World::new(c, 3, 1, 1).unwrap();
    while w.game().state() != GameState::Playing {
        w.step(&[]);
    }
    assert_eq!(w.game().kick_off(), Team::Home);
    // Away's keeper out of the shots' way.
    w.place_robot(1, Pose2::new(1.0, 1.5, std::f64::consts::PI));
    w
}

#[test]
fn a_full_kick_rolls_about_three_metres() {
    let c = quiet();
    let mut w = World::new(&c, 1, 1, 0).unwrap();
    w.set_game_state(GameState::Playing);
    let start = Vec2::new(-1.5, 0.0);
    w.place_ball(start, Vec2::zeros());
    behind(&mut w, &c, 0, start, 0.0);
    let events = run(&mut w, 0, kick(1.0), 800);
    assert!(events.iter().any(|e| matches!(e, Event::Kick { .. })), "{events:?}");
    let rolled = (w.ball().pos - start).norm();
    assert!((rolled - 3.0).abs() < 0.1, "a full kick rolled {rolled} m");
    assert_eq!(w.ball().vel.norm(), 0.0);
}

#[test]
fn a_goal_straight_from_the_kick_off_shot_is_a_goal_kick() {
    let c = short_field();
    let mut w = after_kick_off(&c);
    behind(&mut w, &c, 0, Vec2::zeros(), 0.0);
    let events = run(&mut w, 0, kick(1.0), 600);
    let no_goal = events.iter().find_map(|e| match e {
        Event::NoGoal { team, placed } => Some((*team, *placed)),
        _ => None,
    });
    let (team, placed) = no_goal.unwrap_or_else(|| panic!("no disallowed goal: {events:?}"));
    assert_eq!(team, Team::Home);
    assert!(!events.iter().any(|e| matches!(e, Event::Goal { .. })));
    assert_eq!(w.score(), [0, 0]);
    assert_eq!(w.disallowed_goals(), [1, 0]);
    // A goal kick for away, which defends +x in the first half: 1 m in front of its goal line.
    assert!((placed.x - (w.field().half_length - 1.0)).abs() < 1e-9, "{placed:?}");
    assert_eq!(w.ball().pos, placed);
    assert_eq!(w.game().state(), GameState::Playing, "play goes on");
}

#[test]
fn a_second_touch_inside_the_circle_is_still_the_kick_off_shot() {
    let c = short_field();
    let mut w = after_kick_off(&c);
    behind(&mut w, &c, 0, Vec2::zeros(), 0.0);
    run(&mut w, 0, kick(0.0), 300);
    let ball = w.ball().pos;
    assert!(ball.norm() < w.field().centre_circle_radius, "the tap stayed in the circle: {ball:?}");
    behind(&mut w, &c, 0, ball, 0.0);
    let events = run(&mut w, 0, kick(1.0), 600);
    assert!(events.iter().any(|e| matches!(e, Event::NoGoal { team: Team::Home, .. })), "{events:?}");
    assert_eq!(w.score(), [0, 0]);
}

#[test]
fn once_the_ball_left_the_circle_the_kicker_may_score() {
    let c = short_field();
    let mut w = after_kick_off(&c);
    behind(&mut w, &c, 0, Vec2::zeros(), 0.0);
    // Strength 0.4: 1.18 m/s, about 0.87 m, wholly out of the circle (0.6 m + the ball's radius).
    run(&mut w, 0, kick(0.4), 400);
    let ball = w.ball().pos;
    assert!(ball.norm() > w.field().centre_circle_radius + c.ball.radius, "{ball:?}");
    behind(&mut w, &c, 0, ball, 0.0);
    let events = run(&mut w, 0, kick(1.0), 600);
    assert!(events.iter().any(|e| matches!(e, Event::Goal { team: Team::Home })), "{events:?}");
    assert_eq!(w.score(), [1, 0]);
}

#[test]
fn another_robots_touch_ends_the_kick_off_shot() {
    let c = short_field();
    let mut w = after_kick_off(&c);
    // Home taps the ball; away, waiting at the circle's edge, then shoots it into the −x goal.
    behind(&mut w, &c, 0, Vec2::zeros(), 0.0);
    run(&mut w, 0, kick(0.0), 300);
    let ball = w.ball().pos;
    w.place_robot(0, Pose2::new(-1.0, -1.5, 0.0));
    behind(&mut w, &c, 1, ball, std::f64::consts::PI);
    let events = run(&mut w, 1, kick(1.0), 600);
    assert!(events.iter().any(|e| matches!(e, Event::Goal { team: Team::Away })), "{events:?}");
    assert_eq!(w.score(), [0, 1]);
}

#[test]
fn the_other_teams_first_touch_of_an_untouched_kick_off_ball_is_the_kick_off_shot_too() {
    let c = short_field();
    let mut w = after_kick_off(&c);
    // Home leaves the ball on the centre mark; after the kick-off time away shoots it at once.
    let wait = (c.game.kick_off_time / c.dt) as usize + 1;
    run(&mut w, 0, RobotCommand::default(), wait);
    w.place_robot(0, Pose2::new(-1.0, -1.5, 0.0));
    behind(&mut w, &c, 1, Vec2::zeros(), std::f64::consts::PI);
    let events = run(&mut w, 1, kick(1.0), 600);
    assert!(events.iter().any(|e| matches!(e, Event::NoGoal { team: Team::Away, .. })), "{events:?}");
    assert_eq!(w.score(), [0, 0]);
    assert_eq!(w.disallowed_goals(), [0, 1]);
}

#[test]
fn a_ball_nobody_touches_is_dropped_on_the_centre_mark_after_the_stall_time() {
    let mut c = quiet();
    c.game.stall_time = 20.0;
    let mut w = World::new(&c, 5, 1, 1).unwrap();
    w.set_game_state(GameState::Playing);
    w.place_ball(Vec2::new(1.2, 1.5), Vec2::zeros());
    let stall = (c.game.stall_time / c.dt).round() as u64;
    let start = w.tick();
    let mut dropped_at = None;
    while w.tick() < start + stall + 10 {
        if w.step(&[]).iter().any(|e| *e == Event::DropBall) {
            dropped_at.get_or_insert(w.tick() - start);
        }
    }
    assert_eq!(dropped_at, Some(stall), "dropped after exactly the stall time");
    assert_eq!(w.drop_balls(), 1);
    assert_eq!(w.ball().pos, Vec2::zeros());
    let stalled = stall as f64 * c.dt;
    assert!((w.stalled_time() - stalled).abs() < 1e-9, "the whole stretch: {}", w.stalled_time());
    assert!((w.untouched_time() - 10.0 * c.dt).abs() < 1e-9);
}

#[test]
fn after_a_drop_ball_both_teams_wait_outside_the_centre_circle() {
    let mut c = quiet();
    c.game.stall_time = 5.0;
    let mut w = World::new(&c, 5, 1, 1).unwrap();
    w.set_game_state(GameState::Playing);
    w.place_ball(Vec2::new(1.2, 1.5), Vec2::zeros());
    w.place_robot(0, Pose2::new(-1.0, 0.0, 0.0));
    w.place_robot(1, Pose2::new(1.0, 0.0, std::f64::consts::PI));
    while w.drop_balls() == 0 {
        w.step(&[]);
    }
    let edge = w.field().centre_circle_radius + c.robot.radius;
    let walk = RobotCommand { walk: Vec3::new(0.2, 0.0, 0.0), ..Default::default() };
    let mut closest = [f64::INFINITY; 2];
    for _ in 0..(c.game.kick_off_time / c.dt) as usize - 1 {
        w.step(&[walk, walk]);
        for (i, d) in closest.iter_mut().enumerate() {
            *d = d.min(w.robot(i).unwrap().pose.position().norm());
        }
    }
    for d in closest {
        assert!((d - edge).abs() < 1e-9, "held at the edge: {d} vs {edge}");
    }
}

#[test]
fn a_touch_resets_the_stall_count_and_short_stretches_are_not_stalled() {
    let mut c = quiet();
    c.game.stall_time = 60.0;
    let mut w = World::new(&c, 5, 1, 0).unwrap();
    w.set_game_state(GameState::Playing);
    let report = (STALL_REPORT_SECONDS / c.dt).round() as usize;
    // Touches every 8 s for 60 s: never 20 s without a touch, never a drop.
    for _ in 0..7 {
        let ball = Vec2::new(-1.0, 0.0);
        w.place_ball(ball, Vec2::zeros());
        behind(&mut w, &c, 0, ball, 0.0);
        let events = run(&mut w, 0, kick(0.0), report * 8 / 10);
        assert!(events.iter().any(|e| matches!(e, Event::Kick { .. })), "{events:?}");
    }
    assert_eq!(w.drop_balls(), 0);
    assert_eq!(w.stalled_time(), 0.0);
    // Then 20 s more (below the stall time) without a touch: the whole stretch since the last kick is stalled.
    for _ in 0..(20.0 / c.dt).round() as usize {
        w.step(&[]);
    }
    assert!(w.untouched_time() > STALL_REPORT_SECONDS);
    assert!((w.stalled_time() - w.untouched_time()).abs() < 1e-9, "{} vs {}", w.stalled_time(), w.untouched_time());
}
