//! `nbh challenge obstacles|slalom|passing`: the technical challenges of the Humanoid League of
//! the paper's era, each a world set-up in the simulator with its success condition and its
//! time, played by a team's program through the robot interface (default `nimbro`).
//!
//! - **obstacles**: six poles in a zig-zag over 3 m (x −1.5 to +1.5, y ±0.12, so that a straight
//!   walk touches them) in a lane: between the first and the last pole (±0.3 m) the robot's centre
//!   must stay within [`LANE_HALF_WIDTH`] of the centre line, so it walks through the poles, not
//!   around them. The robot starts at x −2.6 facing +x, with the ball as its target at x +2.6.
//!   Success: its centre crosses x +2.0 without touching a pole or leaving the lane.
//! - **slalom**: three poles on the centre line at x −1, 0, +1; the ball at x −2.0 in front of
//!   the robot. Success: the ball passes the poles on alternating sides (its y at each pole's x
//!   when it last crossed it going +x) and reaches x +2.0, the robot touching no pole.
//! - **passing**: two field players (and the goalkeeper, player 1, far back) with the ball in
//!   front of player 2. Success: a kick by one field player after which the ball, having rolled
//!   at least 1 m, is touched next by the other field player.
//!
//! Every challenge has a time limit ([`Challenge::limit`]); the game state is playing from the
//! start, and the referee's stall rule is off (a challenge's ball may lie untouched). A goal, or
//! the ball leaving the field, ends a slalom or passing attempt as failed.
//!
//! Guarantees: deterministic for a seed (the world's streams, logical time); the same set-up
//! for every team; the verdict names the reason of a failure.

use std::process::ExitCode;

use clap::{Args, ValueEnum};
use nbh_app::game::{BusMode, Robots};
use nbh_app::teams::TeamName;
use nbh_runtime::robot::Task;
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{Event, GameState, RobotCommand, SimConfig, World};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Challenge {
    /// Walk through six poles over more than 3 m without touching one.
    Obstacles,
    /// Dribble the ball in slalom around three poles.
    Slalom,
    /// Pass the ball between two field players.
    Passing,
}

#[derive(Args)]
pub struct ChallengeArgs {
    /// The challenge.
    #[arg(value_enum)]
    challenge: Challenge,
    /// The team whose program plays it: a team's name, or a path to its `.nbh` files.
    #[arg(long, default_value = "nimbro")]
    team: String,
    /// Seed of the simulator's noise.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = nbh_app::cli::parse_seed)]
    seed: u64,
}

/// How an attempt ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Done, after this many seconds.
    Success(f64),
    /// Not done: why.
    Failed(String),
}

/// How far from the centre line the robot's centre may be in the obstacle course, m: passing a
/// pole at y = ±0.12 on its outer side would need 0.29 m (pole 0.05 m, robot 0.12 m).
pub const LANE_HALF_WIDTH: f64 = 0.25;

/// The x of the finish line of the obstacle walk and the slalom.
const FINISH_X: f64 = 2.0;
/// The ball must roll this far between the kick and the other player's touch to be a pass, m.
const PASS_DISTANCE: f64 = 1.0;

impl Challenge {
    fn name(self) -> &'static str {
        match self {
            Challenge::Obstacles => "obstacles",
            Challenge::Slalom => "slalom",
            Challenge::Passing => "passing",
        }
    }

    /// What the team's program is told on its `config` port.
    fn task(self) -> Task {
        match self {
            Challenge::Obstacles => Task::Obstacles,
            Challenge::Slalom => Task::Slalom,
            Challenge::Passing => Task::Passing,
        }
    }

    /// The time limit, s.
    pub fn limit(self) -> f64 {
        match self {
            Challenge::Obstacles => 120.0,
            Challenge::Slalom | Challenge::Passing => 180.0,
        }
    }

    /// The poles of the course, field frame.
    fn poles(self) -> Vec<[f64; 2]> {
        match self {
            Challenge::Obstacles => {
                (0..6).map(|k| [-1.5 + 0.6 * k as f64, if k % 2 == 0 { 0.12 } else { -0.12 }]).collect()
            }
            Challenge::Slalom => vec![[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]],
            Challenge::Passing => Vec::new(),
        }
    }

    /// The course's world: poles, robots (all of the home team; away has none) and the ball.
    fn world(self, seed: u64) -> Result<(SimConfig, World), String> {
        let mut config = SimConfig::kid_size();
        config.field.obstacles = self.poles();
        // A challenge's ball may lie untouched as long as the robot needs.
        config.game.stall_time = 3600.0;
        let robots = if self == Challenge::Passing { 3 } else { 1 };
        let mut world = World::new(&config, seed, robots, 0).map_err(|e| e.to_string())?;
        world.set_game_state(GameState::Playing);
        let half = world.field().half_length;
        let (ball, poses): (Vec2, Vec<Pose2>) = match self {
            Challenge::Obstacles => (Vec2::new(2.6, 0.0), vec![Pose2::new(-2.6, 0.0, 0.0)]),
            Challenge::Slalom => (Vec2::new(-2.0, 0.0), vec![Pose2::new(-2.6, 0.0, 0.0)]),
            Challenge::Passing => (
                Vec2::new(-0.8, -0.8),
                vec![Pose2::new(-(half - 0.3), 0.0, 0.0), Pose2::new(-1.3, -0.8, 0.0), Pose2::new(0.5, 0.8, -2.5)],
            ),
        };
        world.place_ball(ball, Vec2::zeros());
        for (i, pose) in poses.into_iter().enumerate() {
            world.place_robot(i, pose);
        }
        Ok((config, world))
    }
}

/// What the judge keeps while an attempt runs.
#[derive(Default)]
struct Judge {
    pole_touches: u32,
    touching: bool,
    /// Slalom: the ball's side (sign of y) at each pole's x when it last crossed it going +x.
    sides: [f64; 3],
    /// Passing: the field player that kicked last and where the ball was then.
    kick: Option<(usize, Vec2)>,
}

impl Judge {
    /// One tick; a verdict once the attempt is decided.
    fn tick(&mut self, challenge: Challenge, world: &World, events: &[Event], before: Vec2) -> Option<Verdict> {
        let radius = world.config().robot.radius;
        let touching = (0..world.robot_count()).any(|i| {
            let p = world.robot(i).map(|r| r.pose.position()).unwrap_or_default();
            world.field().obstacle_poles().iter().any(|pole| (p - pole.pos).norm() <= radius + pole.radius + 1e-6)
        });
        // A touch is counted once, when it starts.
        self.pole_touches += u32::from(touching && !self.touching);
        self.touching = touching;
        let time = world.time();
        let ball = world.ball().pos;
        match challenge {
            Challenge::Obstacles => {
                if self.pole_touches > 0 {
                    return Some(Verdict::Failed(format!("the robot touched a pole after {time:.2} s")));
                }
                let at = world.robot(0).map_or(Vec2::new(f64::NEG_INFINITY, 0.0), |r| r.pose.position());
                let poles = challenge.poles();
                let (first, last) = (poles[0][0] - 0.3, poles[poles.len() - 1][0] + 0.3);
                if at.x > first && at.x < last && at.y.abs() > LANE_HALF_WIDTH {
                    return Some(Verdict::Failed(format!(
                        "the robot left the lane (|y| = {:.2} m > {LANE_HALF_WIDTH} m) after {time:.2} s",
                        at.y.abs()
                    )));
                }
                (at.x > FINISH_X).then_some(Verdict::Success(time))
            }
            Challenge::Slalom => {
                if self.pole_touches > 0 {
                    return Some(Verdict::Failed(format!("the robot touched a pole after {time:.2} s")));
                }
                if let Some(end) = lost(events) {
                    return Some(Verdict::Failed(format!("{end} after {time:.2} s")));
                }
                for (k, pole) in challenge.poles().iter().enumerate() {
                    if before.x < pole[0] && ball.x >= pole[0] {
                        self.sides[k] = ball.y.signum();
                    }
                }
                let s = self.sides;
                let alternating = s[0] != 0.0 && s[1] == -s[0] && s[2] == s[0];
                (ball.x > FINISH_X && alternating).then_some(Verdict::Success(time))
            }
            Challenge::Passing => {
                if let Some(end) = lost(events) {
                    return Some(Verdict::Failed(format!("{end} after {time:.2} s")));
                }
                for event in events {
                    if let Event::Kick { robot, .. } = event
                        && *robot != 0
                    {
                        self.kick = Some((*robot, ball));
                    }
                }
                // Players 2 and 3 (indices 1, 2) are the field players.
                let last = world.last_touch()?;
                let (kicker, from) = self.kick?;
                let passed = last != kicker && last != 0 && (ball - from).norm() >= PASS_DISTANCE;
                passed.then_some(Verdict::Success(time))
            }
        }
    }
}

/// The event that ends an attempt with the ball: a goal or the ball out of the field.
fn lost(events: &[Event]) -> Option<&'static str> {
    events.iter().find_map(|e| match e {
        Event::Goal { .. } | Event::NoGoal { .. } => Some("the ball went into the goal"),
        Event::BallOut { .. } => Some("the ball left the field"),
        _ => None,
    })
}

/// One attempt of `challenge` by `team`'s program.
pub fn attempt(challenge: Challenge, team: TeamName, seed: u64) -> Result<(Verdict, u32), String> {
    let (config, mut world) = challenge.world(seed)?;
    let n = world.robot_count();
    let team = team.with_task(challenge.task());
    let mut robots = Robots::new(&config, &vec![team; n], seed, BusMode::Direct, n)?;
    let mut commands = vec![RobotCommand::default(); n];
    let mut judge = Judge::default();
    let ticks = (challenge.limit() / config.dt).ceil() as u64;
    for _ in 0..ticks {
        robots.think(&mut world, &mut commands);
        let before = world.ball().pos;
        let events: Vec<Event> = world.step(&commands).iter().copied().collect();
        if let Some(verdict) = judge.tick(challenge, &world, &events, before) {
            return Ok((verdict, judge.pole_touches));
        }
    }
    let what = match challenge {
        Challenge::Obstacles => "the robot did not cross the finish line",
        Challenge::Slalom => "the ball did not pass the poles in slalom to the finish line",
        Challenge::Passing => "no pass was completed",
    };
    Ok((Verdict::Failed(format!("{what} within {} s", challenge.limit())), judge.pole_touches))
}

pub fn run(args: ChallengeArgs) -> ExitCode {
    let team = match nbh_app::cli::team(&args.team, "challenge") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let c = args.challenge;
    println!("challenge: {}, team {}, seed {}", c.name(), team.name(), args.seed);
    let course = match c {
        Challenge::Obstacles => {
            "six poles in a zig-zag over 3 m (x -1.5 to +1.5) in a lane |y| <= 0.25, from x -2.6 to the finish at x +2.0"
        }
        Challenge::Slalom => {
            "three poles at x -1, 0, +1 on the centre line, the ball from x -2.0 to the finish at x +2.0"
        }
        Challenge::Passing => "two field players at (-1.3, -0.8) and (0.5, 0.8), the ball in front of the first",
    };
    println!("course: {course}; time limit {} s", c.limit());
    match attempt(c, team, args.seed) {
        Ok((Verdict::Success(t), touches)) => {
            println!("result: success in {t:.2} s ({touches} pole touches)");
            ExitCode::SUCCESS
        }
        Ok((Verdict::Failed(why), touches)) => {
            println!("result: failed: {why} ({touches} pole touches)");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_courses_are_valid_worlds_in_playing() {
        for c in [Challenge::Obstacles, Challenge::Slalom, Challenge::Passing] {
            let (config, world) = c.world(1).unwrap();
            assert_eq!(world.game().state(), GameState::Playing);
            assert_eq!(world.field().obstacle_poles().len(), config.field.obstacles.len());
        }
        let (_, w) = Challenge::Obstacles.world(1).unwrap();
        let poles = w.field().obstacle_poles();
        assert_eq!(poles.len(), 6);
        assert!(poles[5].pos.x - poles[0].pos.x >= 3.0 - 1e-9, "over 3 m");
        // A straight walk along y = 0 would touch every pole.
        assert!(poles.iter().all(|p| p.pos.y.abs() < w.config().robot.radius + p.radius));
    }

    /// A scripted walker (no program): straight ahead at 0.3 m/s.
    fn walk_straight(challenge: Challenge) -> (Option<Verdict>, u32) {
        let (config, mut w) = challenge.world(1).unwrap();
        let mut judge = Judge::default();
        let walk = RobotCommand { walk: nbh_runtime::Vec3::new(0.3, 0.0, 0.0), ..Default::default() };
        for _ in 0..(60.0 / config.dt) as usize {
            let before = w.ball().pos;
            let events: Vec<Event> = w.step(&[walk]).iter().copied().collect();
            if let Some(v) = judge.tick(challenge, &w, &events, before) {
                return (Some(v), judge.pole_touches);
            }
        }
        (None, judge.pole_touches)
    }

    #[test]
    fn walking_straight_through_the_poles_touches_one_and_fails() {
        let (verdict, touches) = walk_straight(Challenge::Obstacles);
        assert!(matches!(verdict, Some(Verdict::Failed(ref why)) if why.contains("touched a pole")), "{verdict:?}");
        assert_eq!(touches, 1);
    }

    /// A scripted walker (no program, the true pose): ahead at `speed`, steering sideways to
    /// `lane(x)`.
    fn walk_along(start_y: f64, speed: f64, lane: impl Fn(f64) -> f64) -> Option<Verdict> {
        let (config, mut w) = Challenge::Obstacles.world(1).unwrap();
        w.place_robot(0, Pose2::new(-2.6, start_y, 0.0));
        let mut judge = Judge::default();
        for _ in 0..(90.0 / config.dt) as usize {
            let pose = w.robot(0).unwrap().pose;
            let sideways = (2.0 * (lane(pose.x) - pose.y)).clamp(-0.15, 0.15);
            let walk =
                RobotCommand { walk: nbh_runtime::Vec3::new(speed, sideways, -pose.theta), ..Default::default() };
            let before = w.ball().pos;
            let events: Vec<Event> = w.step(&[walk]).iter().copied().collect();
            if let Some(v) = judge.tick(Challenge::Obstacles, &w, &events, before) {
                return Some(v);
            }
        }
        None
    }

    #[test]
    fn walking_around_the_poles_leaves_the_lane_and_fails() {
        // Clear of every pole, 0.35 m to the side of the course: not through it.
        let verdict = walk_along(0.35, 0.3, |_| 0.35);
        assert!(matches!(verdict, Some(Verdict::Failed(ref why)) if why.contains("left the lane")), "{verdict:?}");
    }

    #[test]
    fn weaving_through_the_poles_succeeds() {
        // Past each pole 0.24 m to its far side from the centre line (y ∓0.12 for a pole at
        // ±0.12), straight between those points.
        let points: Vec<(f64, f64)> = Challenge::Obstacles.poles().iter().map(|p| (p[0], -p[1])).collect();
        let lane = move |x: f64| match points.iter().position(|&(px, _)| px > x) {
            Some(0) => points[0].1,
            None => points[points.len() - 1].1,
            Some(k) => {
                let ((x0, y0), (x1, y1)) = (points[k - 1], points[k]);
                y0 + (y1 - y0) * (x - x0) / (x1 - x0)
            }
        };
        // 4.6 m at 0.12 m/s, slow enough for the sideways steps: about 40 s.
        match walk_along(0.0, 0.12, lane) {
            Some(Verdict::Success(t)) => assert!(t > 30.0 && t < 60.0, "{t}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_slalom_counts_only_alternating_sides() {
        let mut judge = Judge::default();
        let (_, mut w) = Challenge::Slalom.world(1).unwrap();
        w.remove_robot(0);
        // The ball rolls straight along y = +0.3: the same side at every pole, no slalom.
        let mut verdict = None;
        w.place_ball(Vec2::new(-2.0, 0.3), Vec2::new(2.0, 0.0));
        for _ in 0..600 {
            let before = w.ball().pos;
            let events: Vec<Event> = w.step(&[]).iter().copied().collect();
            verdict = verdict.or(judge.tick(Challenge::Slalom, &w, &events, before));
            if w.ball().vel.norm() == 0.0 {
                w.place_ball(w.ball().pos, Vec2::new(2.0, 0.0));
            }
        }
        assert_eq!(judge.sides, [1.0, 1.0, 1.0]);
        // (It ends in the goal: a failed attempt.)
        assert!(!matches!(verdict, Some(Verdict::Success(_))), "{verdict:?}");
    }
}
