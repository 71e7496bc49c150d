//! Scenario tests of the `nimbro` team in the simulator (issues 7 and 15): each sets up a
//! situation, runs the compiled programs, and asserts that the expected behavior becomes the most
//! active one and that the expected outcome happens.
//!
//! `NBH_SCENARIO_NIMBRO=DIR` runs the `.nbh` files of DIR in the interpreter instead of the
//! compiled `nimbro` (an older copy of the program: each deadlock test must fail on it).

use nbh_app::game::{BusMode, Robots, TeamName};
use nbh_runtime::trace::{TraceRecorder, TraceTable};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{Activity, Dive, Event, GameState, RobotCommand, SimConfig, World};

fn team(name: &str) -> TeamName {
    if name == "nimbro" {
        return nimbro();
    }
    TeamName::parse(name).expect("a team of behaviors/programs/")
}

/// The `nimbro` under test: compiled, or the files of `NBH_SCENARIO_NIMBRO` (loaded once).
fn nimbro() -> TeamName {
    static TEAM: std::sync::OnceLock<TeamName> = std::sync::OnceLock::new();
    *TEAM.get_or_init(|| match std::env::var("NBH_SCENARIO_NIMBRO") {
        Ok(dir) => {
            let source = nbh_interp::Source::parse(&dir);
            match TeamName::load(&source, nbh_compiler::diagnostics::Color::Never) {
                Ok((team, _)) => team,
                Err(e) => panic!("NBH_SCENARIO_NIMBRO={dir}: {e:?}"),
            }
        }
        Err(_) => TeamName::parse("nimbro").expect("the compiled nimbro"),
    })
}

/// The default world without its random mishaps: no falls without a contact, no false balls or
/// obstacles. A scenario tests what a behavior does in its situation; the mishaps are tested in
/// `sim/tests/falls.rs` and `sim/tests/sensors.rs`, and the tournaments measure their effect.
fn scenario_config() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.contact.walk_falls_per_minute = 0.0;
    c.contact.turn_falls_per_minute = 0.0;
    c.contact.kick_fall_chance = 0.0;
    c.camera.false_ball = 0.0;
    c.camera.false_obstacle = 0.0;
    c
}

/// A world in playing with `home` nimbro robots and `away` chaser robots.
fn setup(seed: u64, home: usize, away: usize) -> (SimConfig, World, Robots) {
    setup_on(scenario_config(), seed, home, away, "chaser")
}

/// A world of `config` in playing with `home` nimbro robots and `away` robots of `away_team`.
fn setup_on(config: SimConfig, seed: u64, home: usize, away: usize, away_team: &str) -> (SimConfig, World, Robots) {
    let mut world = World::new(&config, seed, home, away).expect("world");
    world.set_game_state(GameState::Playing);
    let teams: Vec<TeamName> =
        (0..home + away).map(|i| if i < home { team("nimbro") } else { team(away_team) }).collect();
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

/// The winners of the soccer layer as runs (behavior, steps), for a look at a failure
/// (`NBH_SCENARIO_DEBUG=1`).
fn runs(trace: &TraceRecorder) -> Vec<(String, usize)> {
    let mut runs: Vec<(String, usize)> = Vec::new();
    for w in winners(trace) {
        match runs.last_mut() {
            Some((last, n)) if *last == w => *n += 1,
            _ => runs.push((w, 1)),
        }
    }
    runs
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
    // Short-sighted cameras: on the 6 × 4 m field a ball 4.5 m away is in view.
    let mut config = scenario_config();
    config.camera.ball_range = 1.5;
    config.camera.ball_range_walking = 1.0;
    let (config, mut world, mut robots) = striker_alone_on(config, 4);
    world.place_robot(1, Pose2::new(0.0, 0.0, 0.0));
    // Far behind the robot: outside every camera's range.
    world.place_ball(Vec2::new(-2.5, 1.6), Vec2::zeros());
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
    let mut config = scenario_config();
    config.field.obstacles = vec![[0.9, 0.0]];
    let mut world = World::new(&config, 5, 2, 0).expect("world");
    world.set_game_state(GameState::Playing);
    world.remove_robot(0);
    let mut robots = Robots::new(&config, &[nimbro(); 2], 5, BusMode::Direct, 2).expect("robots");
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
    for (side, y) in [(Dive::Left, 0.5), (Dive::Right, -0.5)] {
        // A team of two (a lone robot plays without a goalie); the field player is off the field.
        let (config, mut world, mut robots) = setup(6, 2, 0);
        let goal_line = -0.5 * config.field.length;
        world.remove_robot(1);
        robots.record(0, 20_000).expect("trace");
        world.place_robot(0, Pose2::new(goal_line + 0.4, 0.0, 0.0));
        // Let the goalie settle and see the ball, then shoot.
        let from = Vec2::new(goal_line + 2.5, 0.0);
        world.place_ball(from, Vec2::zeros());
        run(&mut world, &mut robots, 3.0, |_, _| false);
        let to = Vec2::new(goal_line, y);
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

// --- issue 15, part 3: the deadlocks ---

/// The striker (robot 1) alone on a field of `config`, recorded.
fn striker_alone_on(config: SimConfig, seed: u64) -> (SimConfig, World, Robots) {
    let (config, mut world, mut robots) = setup_on(config, seed, 2, 0, "chaser");
    world.remove_robot(0);
    robots.record(1, 20_000).expect("trace");
    (config, world, robots)
}

#[test]
fn the_search_walks_to_one_goal_and_does_not_turn_around_at_the_halfway_line() {
    // Short-sighted cameras: the ball 3 m away stays unseen.
    let mut config = scenario_config();
    config.camera.ball_range = 0.8;
    config.camera.ball_range_walking = 0.6;
    let (config, mut world, mut robots) = striker_alone_on(config, 11);
    // Just in the opponent half, facing the touch line: the own goal is the farther one.
    world.place_robot(1, Pose2::new(0.15, 0.5, std::f64::consts::FRAC_PI_2));
    world.place_ball(Vec2::new(2.5, -1.5), Vec2::zeros());
    let mut farthest = 0.0f64;
    run(&mut world, &mut robots, 16.0, |w, _| {
        farthest = farthest.max((w.robot(1).expect("robot").pose.x - 0.15).abs());
        false
    });
    let won = winners(robots.trace(1).expect("trace"));
    let searching = won.iter().filter(|w| w.as_str() == "SearchBall").count();
    assert!(searching > won.len() * 9 / 10, "SearchBall won {searching} of {} steps", won.len());
    // Ten seconds of walking toward one goal: well away from where it started.
    assert!(
        farthest > 1.2,
        "the search walked at most {farthest:.2} m along the field (it turns around at the halfway line)"
    );
    let _ = config;
}

#[test]
fn two_robots_facing_each_other_with_the_ball_between_them_play_it_on() {
    // One nimbro of each team, face to face, the ball between them (off the centre: no kick-off).
    for seed in [12, 13] {
        let (_, mut world, mut robots) = setup_on(scenario_config(), seed, 2, 2, "nimbro");
        world.remove_robot(0);
        world.remove_robot(2);
        robots.record(1, 40_000).expect("trace");
        world.place_robot(1, Pose2::new(0.95, 0.8, 0.0));
        world.place_robot(3, Pose2::new(1.65, 0.8, std::f64::consts::PI));
        let start = Vec2::new(1.3, 0.8);
        world.place_ball(start, Vec2::zeros());
        let mut moved = 0.0f64;
        run(&mut world, &mut robots, 30.0, |w, _| {
            moved = moved.max((w.ball().pos - start).norm());
            moved > 1.0
        });
        assert!(moved > 1.0, "seed {seed}: in 30 s the ball moved at most {moved:.2} m from between the robots");
    }
}

#[test]
fn a_ball_just_beyond_an_obstacle_pole_is_reached_without_contact() {
    // The behind-ball spot on the line from the goal through the ball lies inside the pole: the
    // robot goes beside the ball instead, and never touches the pole.
    // (Beyond a metre from the centre: no kick-off dribbling.)
    let mut config = scenario_config();
    config.field.obstacles = vec![[1.25, 0.0]];
    let (config, mut world, mut robots) = striker_alone_on(config, 14);
    world.place_robot(1, Pose2::new(0.3, 0.7, 0.0));
    world.place_ball(Vec2::new(1.5, 0.0), Vec2::zeros());
    let pole = Vec2::new(1.25, 0.0);
    let mut closest = f64::INFINITY;
    let mut nearest_ball = f64::INFINITY;
    run(&mut world, &mut robots, 40.0, |w, _| {
        let r = w.robot(1).expect("robot").pose.position();
        closest = closest.min((r - pole).norm());
        nearest_ball = nearest_ball.min((r - w.ball().pos).norm());
        false
    });
    if std::env::var("NBH_SCENARIO_DEBUG").is_ok() {
        eprintln!("{:?} closest {closest:.3}", runs(robots.trace(1).expect("trace")));
    }
    assert!(nearest_ball < 0.35, "the robot came no closer than {nearest_ball:.2} m to the ball");
    let contact = config.robot.radius + config.field.pole_radius;
    assert!(closest > contact, "came within {closest:.3} m of the pole (contact at {contact:.3} m)");
}

#[test]
fn a_ball_at_the_touch_line_is_played_from_inside_the_field() {
    // The robot stands ahead of the ball, near the touch line: walking around the ball on the
    // outer side, or getting behind it on the line from the goal, would leave the field.
    for seed in [15, 16] {
        let (config, mut world, mut robots) = striker_alone_on(scenario_config(), seed);
        let half_width = 0.5 * config.field.width;
        world.place_robot(1, Pose2::new(1.6, half_width - 0.15, std::f64::consts::PI));
        let start = Vec2::new(1.0, half_width - 0.15);
        world.place_ball(start, Vec2::zeros());
        let mut widest = 0.0f64;
        let mut moved = 0.0f64;
        run(&mut world, &mut robots, 40.0, |w, _| {
            widest = widest.max(w.robot(1).expect("robot").pose.y);
            moved = moved.max((w.ball().pos - start).norm());
            moved > 0.5
        });
        if std::env::var("NBH_SCENARIO_DEBUG").is_ok() {
            eprintln!("{:?}", runs(robots.trace(1).expect("trace")));
        }
        assert!(moved > 0.5, "seed {seed}: in 40 s the ball moved at most {moved:.2} m");
        assert!(
            widest < half_width + 0.1,
            "seed {seed}: the robot's centre went {:.2} m beyond the touch line",
            widest - half_width
        );
    }
}

#[test]
fn a_kick_goes_off_although_the_camera_misses_the_ball_in_some_frames() {
    // A camera that misses a third of its frames (the ball at the foot included).
    let mut config = scenario_config();
    config.camera.miss_base = 0.35;
    for seed in [17, 18, 19] {
        let (_, mut world, mut robots) = striker_alone_on(config.clone(), seed);
        // (Beyond a metre from the centre: no kick-off dribbling.)
        world.place_robot(1, Pose2::new(1.2, -0.5, 0.0));
        world.place_ball(Vec2::new(1.42, -0.555), Vec2::zeros());
        let mut kicked_at = None;
        let mut t = 0.0;
        run(&mut world, &mut robots, 15.0, |w, events| {
            t += w.config().dt;
            if events.iter().any(|e| matches!(e, Event::Kick { robot: 1, .. })) {
                kicked_at = Some(t);
            }
            kicked_at.is_some()
        });
        let at = kicked_at.unwrap_or_else(|| panic!("seed {seed}: no kick in 15 s"));
        assert!(at < 8.0, "seed {seed}: the kick came only after {at:.1} s");
    }
}

#[test]
fn the_goalie_keeps_to_its_goal_where_the_field_says_when_the_camera_misses_the_goal() {
    // A camera that misses half its frames: the goalie places itself from the field's size (the
    // interface's `field`) whenever it does not see its goal.
    let mut config = scenario_config();
    config.camera.miss_base = 0.5;
    let (config, mut world, mut robots) = setup_on(config, 20, 2, 0, "chaser");
    let goal_line = -0.5 * config.field.length;
    world.remove_robot(1);
    world.place_robot(0, Pose2::new(goal_line + 0.5, 0.2, 0.0));
    world.place_ball(Vec2::new(0.5, 0.4), Vec2::zeros());
    let (mut deepest, mut sum, mut n) = (f64::INFINITY, 0.0, 0);
    run(&mut world, &mut robots, 20.0, |w, _| {
        let x = w.robot(0).expect("goalie").pose.x;
        deepest = deepest.min(x);
        sum += x;
        n += 1;
        false
    });
    let mean = sum / f64::from(n) - goal_line;
    // It keeps 0.4 m in front of the goal line (the old constants put the goal 1.5 m further
    // back half the time: 0.26 m on average, and as close as 0.17 m).
    assert!(deepest - goal_line > 0.25, "the goalie came within {:.2} m of its goal line", deepest - goal_line);
    assert!((0.3..0.5).contains(&mean), "the goalie stood {mean:.2} m in front of its goal line on average");
}
