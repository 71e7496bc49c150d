//! Playing a match: the simulator's world, one compiled team program per robot, the
//! GameController of the world, and a replay of what happened.
//!
//! Guarantees: deterministic for a seed (logical time only); every robot runs its own instance
//! of its team's program each base tick (12 ms); the match ends when the world's GameController
//! says the game is over.

use nbh_runtime::trace::{ColumnKind, LayoutLayer, TraceColumn, TraceLayout, TraceRecorder, TraceTap};
use nbh_sim::{Activity, Event, GameState, Packet, RobotCommand, SimConfig, SimNetwork, Team, World};

use crate::replay::{Field, Frame, Replay, RobotFrame};
pub use crate::teams::VisionMode;
use crate::teams::{Brain, BrainSetup, Hardware, Vision};
pub use crate::teams::{BusMode, TeamName};

pub struct MatchOptions {
    pub players: usize,
    /// Per side (home, away): the team plays without its team level's messages. Every copy its
    /// robots send is lost (`SimNetwork::silence`), so each robot decides alone (the `solo`
    /// variant of `nbh tournament`).
    pub solo: [bool; 2],
    pub seed: u64,
    /// Length of a half in minutes; `None` keeps the configuration's.
    pub half_minutes: Option<f64>,
    /// Keep every n-th tick in the replay (`0`: no replay).
    pub replay_every: u64,
    /// Print events as they happen.
    pub verbose: bool,
    /// Pace the game at wall-clock speed (absolute deadlines), to watch it live.
    pub realtime: bool,
    /// Record the world state and every robot's program trace into this stream (for `--mcap`):
    /// the world as the first table, then each robot's program under `home1/`, `away1/`, ...
    pub record: Option<TraceTap>,
    /// How programs with joints get their servo states.
    pub bus: BusMode,
    /// Where percepts come from.
    pub vision: VisionMode,
}

pub struct MatchOutcome {
    pub score: [u32; 2],
    pub ticks: u64,
    pub falls: [u32; 2],
    /// Kicks that met the ball, per team.
    pub kicks: [u32; 2],
    /// Kick swings that found no ball.
    pub missed: [u32; 2],
    /// Playing ticks on which each team touched the ball last.
    pub possession: [u64; 2],
    /// Seconds of play until each team first touched the ball (`None`: never).
    pub first_touch: [Option<f64>; 2],
    /// Servo bus cycles that failed, per team (`--bus emulated`).
    pub bus_failures: [u64; 2],
    /// Playing seconds in stretches of at least `nbh_sim::STALL_REPORT_SECONDS` without a touch.
    pub stalled_seconds: f64,
    /// Balls the referee dropped because nobody touched the ball for `game.stall_time`.
    pub drop_balls: u32,
    /// Goals that did not count (straight from the kick-off shot), per team.
    pub disallowed: [u32; 2],
    /// Every goal that counted, in order.
    pub goals: Vec<GoalRecord>,
    /// The recorders of the world and every robot, when recorded: hand them to the stream's
    /// `finish`.
    pub traces: Option<MatchTraces>,
    pub replay: Option<Replay>,
}

/// One goal, for the per-goal statistics of `nbh tournament`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GoalRecord {
    /// 0: home scored, 1: away.
    pub team: u8,
    /// Seconds of playing time into the game.
    pub time: f64,
    /// From the ball at the last kick before the goal (by anyone) to the goal line it crossed, m;
    /// `None` when no kick met the ball since the kick-off.
    pub shot_distance: Option<f64>,
    /// Seconds of playing time since the last kick-off.
    pub after_kick_off: f64,
    /// The scoring team took that kick-off.
    pub own_kick_off: bool,
}

/// One robot's brain and its trace when the match records one.
struct Seat {
    brain: Box<dyn Brain>,
    trace: Option<TraceRecorder>,
}

fn seats(config: &SimConfig, teams: &[TeamName], seed: u64, bus: BusMode) -> Result<Vec<Seat>, String> {
    teams
        .iter()
        .enumerate()
        .map(|(robot, team)| {
            let brain = team.brain(&BrainSetup { robot, seed, bus, dt: config.dt })?;
            same_period(config.dt, *team, brain.schema())?;
            Ok(Seat { brain, trace: None })
        })
        .collect()
}

/// The world steps once per base tick of every program, so its `dt` must be the programs' base
/// period: any other step plays a game in which the programs' timers and gains mean nothing.
fn same_period(dt: f64, team: TeamName, schema: &nbh_runtime::trace::TraceSchema) -> Result<(), String> {
    let period = schema.base_period_us as f64 / 1e6;
    // A nanosecond: the TOML value of the right period always passes.
    if (dt - period).abs() <= 1e-9 {
        return Ok(());
    }
    Err(format!(
        "the simulator's `dt` = {dt} s differs from the base period of team `{}`'s program ({} ms): the world \
         steps once per program tick; set `dt = {period}` in the simulator config",
        team.name(),
        schema.base_period_us as f64 / 1000.0,
    ))
}

/// The robots' programs of one match, the team network and the GameController's broadcasts
/// (what a match, a penalty or a scenario test runs the world with).
pub struct Robots {
    seats: Vec<Seat>,
    vision: Box<dyn Vision + Send>,
    network: SimNetwork,
    packet: Option<Packet>,
}

impl Robots {
    /// One brain per entry of `teams` (world robot order: the first `home` are the home team).
    pub fn new(config: &SimConfig, teams: &[TeamName], seed: u64, bus: BusMode, home: usize) -> Result<Robots, String> {
        Ok(Robots {
            seats: seats(config, teams, seed, bus)?,
            vision: VisionMode::default().source(seed),
            network: SimNetwork::new(&config.network, config.dt, seed, home, teams.len() - home),
            packet: None,
        })
    }

    /// Every robot thinks once: the GameController's broadcast (when due, and before the first
    /// tick) reaches all of them, then each program runs one base tick.
    pub fn think(&mut self, world: &mut World, commands: &mut [RobotCommand]) {
        if world.gc_broadcast_due() || self.packet.is_none() {
            // The bytes a real GameController sends, decoded as a robot decodes them.
            self.packet = Packet::decode(&world.gc_packet().encode()).ok();
        }
        let mut hw =
            Hardware { world, vision: self.vision.as_mut(), packet: self.packet.as_ref(), network: &mut self.network };
        for (i, seat) in self.seats.iter_mut().enumerate() {
            commands[i] = seat.brain.think(&mut hw, i, seat.trace.as_mut());
        }
    }

    /// Takes the robots' percepts from `vision` (for a match with `seed`).
    pub fn set_vision(&mut self, vision: VisionMode, seed: u64) {
        self.vision = vision.source(seed);
    }

    /// Starts recording robot `robot`'s program (the newest `ticks` ticks are kept).
    pub fn record(&mut self, robot: usize, ticks: u64) -> Result<(), String> {
        let seat = self.seats.get_mut(robot).ok_or_else(|| format!("no robot {robot}"))?;
        seat.trace = Some(TraceRecorder::new(seat.brain.schema(), ticks).map_err(|e| e.to_string())?);
        Ok(())
    }

    /// Robot `robot`'s trace, when recorded.
    pub fn trace(&self, robot: usize) -> Option<&TraceRecorder> {
        self.seats.get(robot)?.trace.as_ref()
    }

    /// Robot `robot`'s role label.
    pub fn role(&self, robot: usize) -> &'static str {
        self.seats.get(robot).map_or("", |s| s.brain.role())
    }

    /// Robot `robot`'s newest self-localization (team frame), when its program reads it.
    pub fn localization(&self, robot: usize) -> Option<nbh_runtime::robot::Localization> {
        self.seats.get(robot)?.brain.localization()
    }
}

fn fallen(activity: &Activity) -> bool {
    matches!(activity, Activity::Falling { .. } | Activity::Down { .. } | Activity::GettingUp { .. })
}

/// Plays one match of `home` against `away`.
pub fn play(
    config: &SimConfig,
    home: TeamName,
    away: TeamName,
    options: &MatchOptions,
) -> Result<MatchOutcome, String> {
    let mut config = config.clone();
    if let Some(minutes) = options.half_minutes {
        if !(minutes.is_finite() && minutes > 0.0 && minutes <= 60.0) {
            return Err(format!("--half-minutes must be above 0 and at most 60, not {minutes}"));
        }
        config.game.half_duration = minutes * 60.0;
    }
    config.validate().map_err(|e| e.to_string())?;
    let n = options.players;
    let mut world = World::new(&config, options.seed, n, n).map_err(|e| e.to_string())?;
    let teams: Vec<TeamName> = (0..2 * n).map(|i| if i < n { home } else { away }).collect();
    let mut robots = Robots::new(&config, &teams, options.seed, options.bus, n)?;
    robots.set_vision(options.vision, options.seed);
    for i in (0..2 * n).filter(|&i| options.solo[usize::from(i >= n)]) {
        robots.network.silence(i);
    }
    let names = [home.name(), away.name()];
    let mut world_trace = None;
    if let Some(tap) = &options.record {
        let base_period_us = (config.dt * 1e6).round() as u64;
        world_trace = Some(tap.recorder(world_layout(n, base_period_us)).map_err(|e| e.to_string())?);
        for (i, seat) in robots.seats.iter_mut().enumerate() {
            let layout = TraceLayout::from_schema(seat.brain.schema()).under(&robot_name(i, n));
            seat.trace = Some(tap.recorder(layout).map_err(|e| e.to_string())?);
        }
    }
    let mut frames = Vec::new();
    let mut falls = [0u32; 2];
    let (mut kicks, mut missed) = ([0u32; 2], [0u32; 2]);
    let mut possession = [0u64; 2];
    let mut first_touch: [Option<f64>; 2] = [None, None];
    let mut played = 0u64;
    let mut goals = Vec::new();
    // The ball's x where the last kick met it, and the last kick-off: (playing tick, team).
    let mut last_kick_x: Option<f64> = None;
    let mut kick_off = (0u64, Team::Home);
    let mut commands = vec![RobotCommand::default(); 2 * n];
    // A generous bound: two halves, the break and stoppages many times over.
    let limit = ((config.game.half_duration * 2.0 + config.game.half_time_break) / config.dt * 4.0) as u64 + 100_000;
    let mut pending_events: Vec<String> = Vec::new();
    let started = std::time::Instant::now();
    while !world.game().over() {
        if options.realtime {
            // Absolute deadlines: a late tick does not push the later ones back.
            let due = started + std::time::Duration::from_secs_f64(world.tick() as f64 * config.dt);
            if let Some(wait) = due.checked_duration_since(std::time::Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        if world.tick() > limit {
            return Err(format!("the game did not end within {limit} ticks"));
        }
        robots.think(&mut world, &mut commands);
        let events = world.step(&commands);
        if world.game().state() == GameState::Playing {
            played += 1;
            if let Some(robot) = world.last_touch() {
                let team = usize::from(robot >= n);
                possession[team] += 1;
                first_touch[team].get_or_insert(played as f64 * config.dt);
            }
        }
        for event in events.iter() {
            let text = match event {
                Event::Goal { team } => {
                    let s = world.game().score();
                    let goal_line = world.attack_sign(*team) * world.field().half_length;
                    goals.push(GoalRecord {
                        team: u8::from(*team == Team::Away),
                        time: played as f64 * config.dt,
                        shot_distance: last_kick_x.map(|x| (goal_line - x).abs()),
                        after_kick_off: played.saturating_sub(kick_off.0) as f64 * config.dt,
                        own_kick_off: kick_off.1 == *team,
                    });
                    Some(format!("goal: {} ({}:{})", names[usize::from(*team == Team::Away)], s[0], s[1]))
                }
                Event::NoGoal { team, .. } => Some(format!(
                    "no goal: {} scored straight from the kick-off shot (goal kick)",
                    names[usize::from(*team == Team::Away)]
                )),
                Event::DropBall => Some(format!(
                    "drop ball: nobody touched the ball for {} s, it is placed on the centre mark",
                    config.game.stall_time
                )),
                Event::Fall { robot } => {
                    let team = usize::from(*robot >= n);
                    falls[team] += 1;
                    Some(format!("fall: {} robot {}", names[team], robot % n + 1))
                }
                Event::State(t) => {
                    if t.from == GameState::Set && t.to == GameState::Playing {
                        kick_off = (played, world.game().kick_off());
                        last_kick_x = None;
                    }
                    let change = format!("{:?} → {:?}", t.from, t.to).to_uppercase();
                    // FINISHED ends each half; only the second one ends the game.
                    Some(match (t.to, world.game().first_half()) {
                        (GameState::Finished, true) => format!("half time: {change} (the second half follows)"),
                        (GameState::Finished, false) => format!("full time: {change}"),
                        (GameState::Initial, false) if t.from == GameState::Finished => {
                            format!("second half: {change} (sides switched)")
                        }
                        _ => change,
                    })
                }
                Event::Kick { robot, .. } => {
                    kicks[usize::from(*robot >= n)] += 1;
                    last_kick_x = Some(world.ball().pos.x);
                    None
                }
                Event::KickMissed { robot } => {
                    missed[usize::from(*robot >= n)] += 1;
                    None
                }
                _ => None,
            };
            if let Some(text) = text {
                if options.verbose {
                    println!("[{:7.2} s] {text}", world.time());
                }
                pending_events.push(text);
            }
        }
        if let Some(trace) = &mut world_trace {
            record_world(&world, trace.row(0, world.tick()));
        }
        if options.replay_every > 0 && world.tick() % options.replay_every == 0 {
            let robots = (0..2 * n)
                .filter_map(|i| world.robot(i).map(|r| (i, r)))
                .map(|(i, r)| RobotFrame {
                    team: u8::from(i >= n),
                    number: r.number,
                    x: r.pose.x,
                    y: r.pose.y,
                    theta: r.pose.theta,
                    role: robots.seats[i].brain.role().to_string(),
                    fallen: fallen(&r.activity),
                })
                .collect();
            let s = world.game().score();
            frames.push(Frame {
                t: world.time(),
                ball: [world.ball().pos.x, world.ball().pos.y],
                robots,
                score: [u32::from(s[0]), u32::from(s[1])],
                state: format!("{:?}", world.game().state()).to_uppercase(),
                events: std::mem::take(&mut pending_events),
                home_left: world.defends_negative_x(Team::Home),
                half: if world.game().first_half() { 1 } else { 2 },
                clock: world.game().secs_remaining(),
            });
        }
    }
    let s = world.game().score();
    let replay = (options.replay_every > 0).then(|| {
        let f = &config.field;
        let mut field = Field::kid_size();
        field.length = f.length;
        field.width = f.width;
        field.goal_width = f.goal_width;
        field.goal_depth = f.goal_depth;
        field.penalty_mark = f.penalty_mark_distance;
        field.center_circle_diameter = f.centre_circle_diameter;
        field.border = f.border;
        field.robot_radius = config.robot.radius;
        field.ball_radius = config.ball.radius;
        field.yellow_negative_x = f.yellow_goal == nbh_sim::field::End::NegativeX;
        Replay {
            title: format!("{} vs {} (seed {})", names[0], names[1], options.seed),
            teams: [names[0].into(), names[1].into()],
            field,
            frames,
        }
    });
    let mut bus_failures = [0u64; 2];
    for (i, seat) in robots.seats.iter().enumerate() {
        bus_failures[usize::from(i >= n)] += seat.brain.bus_failures();
    }
    let traces = world_trace.map(|world| {
        let mut recorders = vec![world];
        recorders.extend(robots.seats.into_iter().filter_map(|seat| seat.trace));
        MatchTraces { recorders }
    });
    Ok(MatchOutcome {
        bus_failures,
        stalled_seconds: world.stalled_time(),
        drop_balls: world.drop_balls(),
        disallowed: world.disallowed_goals(),
        goals,
        traces,
        score: [u32::from(s[0]), u32::from(s[1])],
        ticks: world.tick(),
        falls,
        kicks,
        missed,
        possession,
        first_touch,
        replay,
    })
}

/// How one penalty kick ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PenaltyResult {
    Scored,
    Saved,
    Missed,
}

/// Longest time a penalty may take, s.
pub const PENALTY_SECONDS: f64 = 40.0;

/// One penalty kick: `striker`'s robot (player 2) starts 1 m behind the ball on the penalty mark
/// in front of the goal `keeper`'s robot (player 1) defends. Scored when the ball enters that goal within
/// [`PENALTY_SECONDS`]; saved when the keeper stops it; missed otherwise.
pub fn penalty(
    config: &SimConfig,
    striker: TeamName,
    keeper: TeamName,
    seed: u64,
    bus: BusMode,
) -> Result<PenaltyResult, String> {
    penalty_with_vision(config, striker, keeper, seed, bus, VisionMode::Simulated)
}

/// [`penalty`] with the robots' percepts from `vision`.
pub fn penalty_with_vision(
    config: &SimConfig,
    striker: TeamName,
    keeper: TeamName,
    seed: u64,
    bus: BusMode,
    vision: VisionMode,
) -> Result<PenaltyResult, String> {
    config.validate().map_err(|e| e.to_string())?;
    // The striker is a field player (number 2): its team's goalie (number 1) is taken off the
    // field for the shoot-out, as the other players are in a real one.
    let mut world = World::new(config, seed, 2, 1).map_err(|e| e.to_string())?;
    let mark = world.field().penalty_marks[1];
    let half_length = world.field().half_length;
    world.set_game_state(GameState::Playing);
    world.remove_robot(0);
    world.place_ball(mark, nbh_runtime::Vec2::zeros());
    world.place_robot(1, nbh_runtime::Pose2::new(mark.x - 1.0, mark.y, 0.0));
    world.place_robot(2, nbh_runtime::Pose2::new(half_length - 0.1, 0.0, std::f64::consts::PI));
    let mut robots = Robots::new(config, &[striker, striker, keeper], seed, bus, 2)?;
    robots.set_vision(vision, seed);
    let mut commands = [RobotCommand::default(); 3];
    let ticks = (PENALTY_SECONDS / config.dt) as u64;
    let mut saved = false;
    for _ in 0..ticks {
        robots.think(&mut world, &mut commands);
        for event in world.step(&commands).iter() {
            match event {
                Event::Goal { team: Team::Home } => return Ok(PenaltyResult::Scored),
                Event::Goal { team: Team::Away } | Event::BallOut { .. } => {
                    return Ok(if saved { PenaltyResult::Saved } else { PenaltyResult::Missed });
                }
                Event::Blocked { robot: 2 } => saved = true,
                _ => {}
            }
        }
        if world.game().state() != GameState::Playing {
            break;
        }
    }
    Ok(if saved { PenaltyResult::Saved } else { PenaltyResult::Missed })
}

/// The recorders of a recorded match: the world's (one layer `world`), then each robot's (its
/// program's layers under `home1/`, ...), in the order they joined the stream.
pub struct MatchTraces {
    pub recorders: Vec<TraceRecorder>,
}

/// `home1`, `home2`, ..., `away1`, ...: the name of robot `i` of a match with `n` per team.
fn robot_name(i: usize, n: usize) -> String {
    format!("{}{}", if i < n { "home" } else { "away" }, i % n + 1)
}

/// The world's columns, in the order [`record_world`] writes them.
const WORLD_COLUMNS: [&str; 7] = ["ball.x", "ball.y", "ball.vx", "ball.vy", "score.home", "score.away", "game_state"];
const ROBOT_COLUMNS: [&str; 4] = ["x", "y", "theta", "fallen"];

/// The world's trace layer of a match with `n` robots per team: the ball, the score, the game
/// state and every robot's pose and whether it is down.
fn world_layout(n: usize, base_period_us: u64) -> TraceLayout {
    let mut columns: Vec<String> = WORLD_COLUMNS.map(String::from).to_vec();
    for i in 0..2 * n {
        columns.extend(ROBOT_COLUMNS.map(|c| format!("{}.{c}", robot_name(i, n))));
    }
    TraceLayout {
        program: "world".into(),
        base_period_us,
        layers: vec![LayoutLayer {
            path: "world".into(),
            period_ticks: 1,
            columns: columns.into_iter().map(|name| TraceColumn { name, kind: ColumnKind::Sensor }).collect(),
        }],
    }
}

/// Writes the world's row (see [`world_layout`]); no allocation.
fn record_world(world: &World, row: &mut [f64]) {
    let ball = world.ball();
    let s = world.game().score();
    let head = [
        ball.pos.x,
        ball.pos.y,
        ball.vel.x,
        ball.vel.y,
        f64::from(s[0]),
        f64::from(s[1]),
        world.game().state() as u8 as f64,
    ];
    row[..head.len()].copy_from_slice(&head);
    for (i, cells) in row[head.len()..].chunks_exact_mut(ROBOT_COLUMNS.len()).enumerate() {
        let pose = match world.robot(i) {
            Some(r) => [r.pose.x, r.pose.y, r.pose.theta, if fallen(&r.activity) { 1.0 } else { 0.0 }],
            None => [f64::NAN; 4],
        };
        cells.copy_from_slice(&pose);
    }
}
