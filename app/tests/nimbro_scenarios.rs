//! Scenario tests of the `nimbro` team in the simulator (issue 7): each sets up a situation,
//! runs the compiled programs, and asserts that the expected behavior becomes the most active
//! one and that the expected outcome happens.

use nbh_app::game::{BusMode, Robots, TeamName};
use nbh_runtime::trace::{TraceRecorder, TraceTable};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{Activity, Dive, Event, GameState, RobotCommand, SimConfig, World};

fn team(name: &str) -> TeamName {
    TeamName::parse(name).expect("a team of behaviors/programs/")
}

/// A world in playing with `home` nimbro robots and `away` chaser robots.
fn setup(seed: u64, home: usize, away: usize) -> (SimConfig, World, Robots) {
    let config = SimConfig::kid_size();
    let mut world = World::new(&config, seed, home, away).expect("world");
    world.set_game_state(GameState::Playing);
    let teams: Vec<TeamName> =
        (0..home + away).map(|i| if i < home { team("nimbro") } else { team("chaser") }).collect();
    let robots = Robots::new(&config, &teams, seed, BusMode::Direct, home).expect("robots");
    (config, world, robots)
}

/// Runs up to `seconds`, calling `stop` after each tick with the tick's events.
fn run(world: &mut World, robots: &mut Robots, seconds: f64, mut stop: impl FnMut(&World, &[Event]) -> bool) -> bool {
    let mut commands = vec![RobotCommand::default(); world.robot_count()];
    let ticks = (seconds / world.config().dt) as u64;
    for _ in 0..ticks {
        robots.think(world, &mut commands);
        let events: Vec<Event> = world.step(&commands).iter().copied().collect();
        if stop(world, &events) {
            return true;
        }
    }
    false
}

/// The most active behavior of the soccer layer at its newest row, and all rows' winners.
fn winners(trace: &TraceRecorder) -> Vec<String> {
    let layer = (0..trace.layer_count()).find(|&l| trace.layer_path(l).ends_with("/soccer")).expect("soccer layer");
    let names = [
        "Wait",
        "GetUp",
        "Goalkeeping",
        "Dribble",
        "KickBall",
        "AvoidObstacle",
        "PositionBehindBall",
        "WalkToBall",
        "SearchBall",
    ];
    let columns: Vec<usize> = names
        .iter()
        .map(|n| (0..trace.column_count(layer)).find(|&c| trace.column(layer, c).0 == *n).expect("alpha column"))
        .collect();
    (0..trace.row_count(layer))
        .map(|r| {
            let (_, row) = trace.row_at(layer, r);
            let best = (0..names.len()).max_by(|&a, &b| row[columns[a]].total_cmp(&row[columns[b]])).unwrap_or(0);
            if row[columns[best]] > 0.5 { names[best].to_string() } else { String::new() }
        })
        .collect()
}

/// The striker is player 2 (robot 1); the goalie (robot 0) is taken off the field.
fn striker_alone(seed: u64) -> (SimConfig, World, Robots) {
    let (config, mut world, mut robots) = setup(seed, 2, 0);
    world.remove_robot(0);
    robots.record(1, 20_000).expect("trace");
    (config, world, robots)
}

#[test]
fn a_ball_behind_the_robot_is_walked_around_and_kicked_toward_the_goal() {
    for seed in [1, 2, 3] {
        let (_, mut world, mut robots) = striker_alone(seed);
        // Attacking +x, the ball lies 0.6 m behind the robot (away from the centre: no kick-off).
        world.place_robot(1, Pose2::new(2.0, 1.0, 0.0));
        world.place_ball(Vec2::new(1.4, 1.05), Vec2::zeros());
        let mut kicked = None;
        let mut was_in_front_positioning = false;
        // Walking around: while level with the ball, the robot keeps off the ball-to-goal line.
        let mut beside = 0.0f64;
        run(&mut world, &mut robots, 60.0, |w, events| {
            let (r, b) = (w.robot(1).expect("robot").pose, w.ball().pos);
            if (r.x - b.x).abs() < 0.1 {
                beside = beside.max((r.y - b.y).abs());
            }
            for e in events {
                if let Event::Kick { robot: 1, .. } = e {
                    kicked = Some(w.ball().vel);
                }
            }
            kicked.is_some()
        });
        let won = winners(robots.trace(1).expect("trace"));
        // The first decisions: position behind the ball (walking around it), not walking at it.
        let early: Vec<&String> = won.iter().take(200).filter(|w| !w.is_empty()).collect();
        was_in_front_positioning |=
            early.iter().filter(|w| w.as_str() == "PositionBehindBall").count() > early.len() / 2;
        assert!(was_in_front_positioning, "seed {seed}: {:?}", &early[..early.len().min(30)]);
        assert!(beside > 0.25, "seed {seed}: passed the ball only {beside:.2} m from it");
        let v = kicked.unwrap_or_else(|| panic!("seed {seed}: no kick within 60 s"));
        assert!(v.x > 0.5 * v.norm(), "seed {seed}: kicked toward {v:?}, not the opponent goal at +x");
        assert!(won.iter().any(|w| w == "KickBall"), "seed {seed}");
    }
}

#[test]
fn a_lost_ball_starts_the_search_sequence() {
    let (config, mut world, mut robots) = striker_alone(4);
    world.place_robot(1, Pose2::new(2.0, -1.2, 0.0));
    // Far behind the robot across the paper's 6 m × 4 m field: 5.7 m, outside every camera's
    // range (4.5 m).
    world.place_ball(Vec2::new(-2.8, 1.8), Vec2::zeros());
    let mut gaze = (0.0f64, 0.0f64);
    let mut standing_while_sweeping = true;
    let mut t = 0.0;
    run(&mut world, &mut robots, 12.0, |w, _| {
        t += config.dt;
        let r = w.robot(1).expect("robot");
        gaze = (gaze.0.min(r.gaze), gaze.1.max(r.gaze));
        // The first seconds: stand (motion blur) and sweep the trunk.
        if t > 1.5 && t < 4.0 && r.velocity.xy().norm() > 0.05 {
            standing_while_sweeping = false;
        }
        false
    });
    let won = winners(robots.trace(1).expect("trace"));
    let searching = won.iter().filter(|w| w.as_str() == "SearchBall").count();
    assert!(
        searching > won.len() * 9 / 10,
        "SearchBall was the most active behavior in {searching} of {} steps",
        won.len()
    );
    assert!(gaze.0 < -0.6 && gaze.1 > 0.6, "the trunk sweeps to both sides: {gaze:?}");
    assert!(standing_while_sweeping, "the robot stands while it sweeps");
}

#[test]
fn an_obstacle_between_robot_and_ball_is_avoided_without_contact() {
    let mut config = SimConfig::kid_size();
    config.field.obstacles = vec![[0.9, 0.0]];
    let mut world = World::new(&config, 5, 2, 0).expect("world");
    world.set_game_state(GameState::Playing);
    world.remove_robot(0);
    let mut robots = Robots::new(&config, &[team("nimbro"); 2], 5, BusMode::Direct, 2).expect("robots");
    robots.record(1, 20_000).expect("trace");
    world.place_robot(1, Pose2::new(0.0, 0.0, 0.0));
    world.place_ball(Vec2::new(2.0, 0.0), Vec2::zeros());
    let pole = Vec2::new(0.9, 0.0);
    let mut closest = f64::INFINITY;
    let mut reached = false;
    run(&mut world, &mut robots, 40.0, |w, _| {
        let r = w.robot(1).expect("robot");
        closest = closest.min((r.pose.position() - pole).norm());
        reached = (r.pose.position() - w.ball().pos).norm() < 0.4 || w.ball().vel.norm() > 0.1;
        reached
    });
    let won = winners(robots.trace(1).expect("trace"));
    assert!(won.iter().any(|w| w == "AvoidObstacle"), "AvoidObstacle never won");
    assert!(reached, "the robot did not get to the ball");
    let no_contact = config.robot.radius + config.field.pole_radius;
    assert!(closest > no_contact, "came within {closest:.3} m of the pole (contact at {no_contact:.3} m)");
}

#[test]
fn a_shot_at_the_goal_makes_the_goalie_dive_to_the_correct_side() {
    // Inside the posts of the paper's goal (1.5 m wide).
    for (side, y) in [(Dive::Left, 0.5), (Dive::Right, -0.5)] {
        // A team of two (a lone robot plays without a goalie); the field player is off the field.
        let (_, mut world, mut robots) = setup(6, 2, 0);
        world.remove_robot(1);
        robots.record(0, 20_000).expect("trace");
        // 0.4 m in front of its goal line (x = −3 m).
        world.place_robot(0, Pose2::new(-2.6, 0.0, 0.0));
        // Let the goalie settle and see the ball, then shoot.
        world.place_ball(Vec2::new(-0.5, 0.0), Vec2::zeros());
        run(&mut world, &mut robots, 3.0, |_, _| false);
        let from = Vec2::new(-0.5, 0.0);
        let to = Vec2::new(-3.0, y);
        world.place_ball(from, (to - from).normalize() * 3.0);
        let mut dive = None;
        run(&mut world, &mut robots, 3.0, |_, events| {
            for e in events {
                if let Event::DiveStarted { robot: 0, dive: d } = e {
                    dive = Some(*d);
                }
            }
            dive.is_some()
        });
        // The goalie faces +x: its left is +y.
        assert_eq!(dive, Some(side), "shot toward y = {y}");
        let won = winners(robots.trace(0).expect("trace"));
        assert!(won.iter().all(|w| w == "Goalkeeping" || w.is_empty()), "{won:?}");
    }
}

#[test]
fn a_robot_that_falls_gets_up_and_resumes() {
    let (_, mut world, mut robots) = striker_alone(8);
    world.place_robot(1, Pose2::new(0.0, 0.0, 0.0));
    world.place_ball(Vec2::new(1.5, 0.3), Vec2::zeros());
    run(&mut world, &mut robots, 2.0, |_, _| false);
    assert!(world.push_over(1, Vec2::new(1.0, 0.0)), "push");
    let mut got_up = false;
    let mut resumed = false;
    run(&mut world, &mut robots, 30.0, |w, events| {
        got_up |= events.iter().any(|e| matches!(e, Event::GetUpDone { robot: 1 }));
        resumed = got_up
            && matches!(w.robot(1).map(|r| r.activity), Some(Activity::Walking))
            && w.robot(1).is_some_and(|r| r.velocity.xy().norm() > 0.05);
        resumed
    });
    assert!(got_up, "the robot never got up");
    assert!(resumed, "the robot did not walk again after getting up");
    let won = winners(robots.trace(1).expect("trace"));
    let first_getup = won.iter().position(|w| w == "GetUp").expect("GetUp became the most active behavior");
    assert!(won[first_getup..].iter().any(|w| w == "PositionBehindBall" || w == "KickBall" || w == "WalkToBall"));
}
