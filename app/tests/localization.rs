//! Self-localization in the simulator (docs/localization.md): the estimate the `nimbro` robots
//! get over a whole seeded game against its truth, recovery after a robot is carried elsewhere
//! and after a fall, and that the estimate comes from what the robot sees, not from the truth.
//!
//! Figures are printed (`-- --nocapture`); the asserted bounds are the measured values with a
//! margin (seeded, logical time: they do not depend on the machine).

use nbh_app::game::{BusMode, Robots, TeamName};
use nbh_app::teams::{Brain, BrainSetup, Hardware, InterfaceBrain, Vision};
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::robot::Localization;
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{Event, GameState, Percepts, RobotCommand, SimConfig, SimNetwork, World};

fn team(name: &str) -> TeamName {
    TeamName::parse(name).expect("a team of behaviors/programs/")
}

/// The estimate (team frame) in the field frame of a team attacking towards `sign` · x.
fn field_pose(l: Localization, sign: f64) -> Pose2 {
    let turn = if sign < 0.0 { std::f64::consts::PI } else { 0.0 };
    Pose2::new(sign * l.pose.x, sign * l.pose.y, wrap_angle(l.pose.theta + turn))
}

/// Position and heading error of robot `robot`'s estimate, if it has one.
fn error(world: &World, robots: &Robots, robot: usize) -> Option<(f64, f64, f64)> {
    let truth = world.robot(robot)?;
    let estimate = robots.localization(robot).filter(|l| l.conf > 0.0)?;
    let p = field_pose(estimate, world.attack_sign(truth.team));
    Some(((p.position() - truth.pose.position()).norm(), wrap_angle(p.theta - truth.pose.theta).abs(), estimate.conf))
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn step(world: &mut World, robots: &mut Robots, commands: &mut [RobotCommand]) -> Vec<Event> {
    robots.think(world, commands);
    world.step(commands).iter().copied().collect()
}

/// Errors of the `nimbro` robots' estimates on every tick they are on the field, over a whole
/// game of `nimbro` against `chaser` (2 v 2) with halves of `half` seconds.
#[derive(Default)]
struct GameErrors {
    position: Vec<f64>,
    heading: Vec<f64>,
    unlocalised: usize,
    on_field: usize,
}

impl GameErrors {
    fn play(seed: u64, half: f64, into: &mut GameErrors) {
        let mut config = SimConfig::kid_size();
        config.game.half_duration = half;
        let mut world = World::new(&config, seed, 2, 2).expect("world");
        let teams = [team("nimbro"), team("nimbro"), team("chaser"), team("chaser")];
        let mut robots = Robots::new(&config, &teams, seed, BusMode::Direct, 2).expect("robots");
        let mut commands = vec![RobotCommand::default(); 4];
        while !world.game().over() {
            step(&mut world, &mut robots, &mut commands);
            for robot in 0..2 {
                if !world.robot(robot).expect("robot").activity.on_field() {
                    continue;
                }
                into.on_field += 1;
                match error(&world, &robots, robot) {
                    Some((dp, dt, _)) => {
                        into.position.push(dp);
                        into.heading.push(dt);
                    }
                    None => into.unlocalised += 1,
                }
            }
        }
    }

    /// Median and 95th percentile of position (m) and heading (rad) error, and the share of the
    /// time off by more than 0.5 m; printed.
    fn figures(&mut self, what: &str) -> [f64; 5] {
        self.position.sort_by(f64::total_cmp);
        self.heading.sort_by(f64::total_cmp);
        let far = self.position.iter().filter(|&&e| e > 0.5).count() as f64 / self.position.len() as f64;
        let (p50, p95) = (quantile(&self.position, 0.5), quantile(&self.position, 0.95));
        let (h50, h95) = (quantile(&self.heading, 0.5), quantile(&self.heading, 0.95));
        println!(
            "{what}, {} robot-ticks on the field: position error median {p50:.3} m, 95th percentile {p95:.3} m, \
             largest {:.2} m; heading median {h50:.4} rad, 95th {h95:.4} rad; {:.3} % of the time off by more \
             than 0.5 m; {} ticks without an estimate",
            self.on_field,
            self.position.last().copied().unwrap_or(0.0),
            100.0 * far,
            self.unlocalised,
        );
        [p50, p95, h50, h95, far]
    }
}

#[test]
fn over_a_whole_seeded_game_the_estimate_stays_close_to_the_truth() {
    // Two halves of 3 minutes (the test runs unoptimised); the ignored test below plays full games.
    let mut errors = GameErrors::default();
    GameErrors::play(7, 180.0, &mut errors);
    let [p50, p95, h50, h95, far] = errors.figures("seed 7, halves of 3 min");
    // Measured: 0.010 m, 0.031 m; 0.0022 rad, 0.0079 rad; 0.018 %.
    assert!(p50 < 0.04 && p95 < 0.1, "position error: median {p50}, 95th percentile {p95}");
    assert!(h50 < 0.01 && h95 < 0.03, "heading error: median {h50}, 95th percentile {h95}");
    assert!(far < 0.005, "off by more than 0.5 m {:.2} % of the time", 100.0 * far);
    assert!(
        errors.unlocalised < errors.on_field / 100,
        "{} of {} ticks without an estimate",
        errors.unlocalised,
        errors.on_field
    );
}

/// The figures of docs/localization.md: ten full games (halves of 10 min), seeds 1 to 10.
/// `cargo test --release -p nbh --test localization -- --ignored --nocapture`
#[test]
#[ignore = "ten full games: run it optimised for the figures of docs/localization.md"]
fn figures_over_ten_full_games() {
    let mut all = GameErrors::default();
    for seed in 1..=10 {
        let mut one = GameErrors::default();
        GameErrors::play(seed, 600.0, &mut one);
        one.figures(&format!("seed {seed}"));
        all.position.extend(&one.position);
        all.heading.extend(&one.heading);
        all.unlocalised += one.unlocalised;
        all.on_field += one.on_field;
    }
    let [p50, p95, ..] = all.figures("seeds 1 to 10");
    assert!(p50 < 0.04 && p95 < 0.1);
}

/// A world in playing with two `nimbro` robots; the goalie (robot 0) is taken off the field.
fn striker_alone(seed: u64) -> (World, Robots) {
    let config = SimConfig::kid_size();
    let mut world = World::new(&config, seed, 2, 0).expect("world");
    world.set_game_state(GameState::Playing);
    let robots = Robots::new(&config, &[team("nimbro"), team("nimbro")], seed, BusMode::Direct, 2).expect("robots");
    world.remove_robot(0);
    (world, robots)
}

/// Runs until robot 1's estimate has been within `bound` m for a second; the seconds it took
/// until it was within the bound for good, or `None` within `limit` s.
fn time_to_recover(world: &mut World, robots: &mut Robots, bound: f64, min_conf: f64, limit: f64) -> Option<f64> {
    let dt = world.config().dt;
    let mut commands = vec![RobotCommand::default(); 2];
    let (mut good_since, mut t) = (None, 0.0);
    while t < limit {
        step(world, robots, &mut commands);
        t += dt;
        let good = error(world, robots, 1).is_some_and(|(dp, _, conf)| dp < bound && conf > min_conf);
        good_since = if good { good_since.or(Some(t)) } else { None };
        if good_since.is_some_and(|since| t - since >= 1.0) {
            return good_since;
        }
    }
    None
}

#[test]
fn a_robot_carried_elsewhere_is_found_again_within_a_second() {
    let mut worst: f64 = 0.0;
    // Places on the paper's 6 m × 4 m field (the default), far from where the robot stood.
    for (seed, to) in
        [(1, Pose2::new(-2.0, 1.5, -1.5)), (2, Pose2::new(2.5, -1.6, 2.8)), (3, Pose2::new(0.5, 0.0, 3.1))]
    {
        let (mut world, mut robots) = striker_alone(seed);
        world.place_robot(1, Pose2::new(-1.0, -1.0, 0.5));
        world.place_ball(Vec2::new(1.0, 1.5), Vec2::zeros());
        let settled = time_to_recover(&mut world, &mut robots, 0.3, 0.5, 10.0);
        assert!(settled.is_some(), "seed {seed}: never localised at the start");
        // Carried: the world moves the robot, its odometry does not.
        world.place_robot(1, to);
        let recovered = time_to_recover(&mut world, &mut robots, 0.5, 0.0, 10.0);
        let t = recovered.unwrap_or_else(|| panic!("seed {seed}: not back within 0.5 m in 10 s"));
        println!("seed {seed}: kidnapped to {to:?}, within 0.5 m again after {t:.3} s");
        // The first measurements after the carry disagree with the track and are refused: the
        // filter restarts only when they agree among themselves (the truth is never handed out).
        assert!(t >= 0.048, "seed {seed}: back after {t} s, before two updates had disagreed");
        worst = worst.max(t);
    }
    // Measured: 0.072 s for each (the third update at 24 ms restarts the filter).
    assert!(worst <= 0.25, "recovery took {worst} s");
}

#[test]
fn after_a_fall_the_robot_is_confident_again_soon_after_it_gets_up() {
    let (mut world, mut robots) = striker_alone(4);
    world.place_robot(1, Pose2::new(1.0, 0.5, 0.0));
    world.place_ball(Vec2::new(-2.0, 0.0), Vec2::zeros());
    assert!(time_to_recover(&mut world, &mut robots, 0.3, 0.5, 10.0).is_some());
    let before = error(&world, &robots, 1).expect("an estimate").2;
    assert!(world.push_over(1, Vec2::new(1.0, 0.0)));
    let mut commands = vec![RobotCommand::default(); 2];
    let mut lowest: f64 = 1.0;
    loop {
        let events = step(&mut world, &mut robots, &mut commands);
        lowest = lowest.min(error(&world, &robots, 1).expect("an estimate").2);
        if events.iter().any(|e| matches!(e, Event::GetUpDone { robot: 1 })) {
            break;
        }
    }
    assert!(lowest < 0.5 && lowest < before, "the fall lowered the confidence: {before} → {lowest}");
    let t = time_to_recover(&mut world, &mut robots, 0.5, 0.5, 10.0).expect("confident again");
    println!(
        "confidence {before:.2} before the fall, {lowest:.2} at its lowest; within 0.5 m and above 0.5 {t:.3} s after getting up"
    );
    // Measured: 0.024 s (the first update after getting up).
    assert!(t <= 0.5, "{t} s after getting up");
}

/// A camera that sees nothing.
struct Blind;

impl Vision for Blind {
    fn frame(&mut self, _: &mut World, _: usize) -> Percepts {
        Percepts::default()
    }
}

#[test]
fn a_robot_that_sees_no_landmark_has_no_pose() {
    let config = SimConfig::kid_size();
    let mut world = World::new(&config, 1, 1, 0).expect("world");
    world.set_game_state(GameState::Playing);
    let mut network = SimNetwork::new(&config.network, config.dt, 1, 1, 0);
    let program = (nbh_behaviors::TEAMS.iter().find(|t| t.name == "nimbro").expect("nimbro").new)();
    let setup = BrainSetup { robot: 0, seed: 1, bus: BusMode::Direct, dt: config.dt };
    let mut brain = InterfaceBrain::new(program, &setup).expect("brain");
    for _ in 0..50 {
        let mut hw = Hardware { world: &mut world, vision: &mut Blind, packet: None, network: &mut network };
        let command = brain.think(&mut hw, 0, None);
        world.step(&[command]);
    }
    // The true pose is never handed out: without landmarks there is no estimate.
    assert_eq!(brain.localization(), Some(Localization::default()));
}
