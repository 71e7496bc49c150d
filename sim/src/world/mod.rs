//! The deterministic 2D world: field, ball, robots and the GameController, advanced one fixed
//! step (the programs' base period) per [`World::step`].
//!
//! Order within a step: (1) the GameController's clock and timed transitions, (2) each robot in
//! index order applies its command (gait, kick, dive) or continues its motion (fall, get-up,
//! removal), (3) robot–robot and robot–pole contacts, (4) the ball: goalie blocks, friction,
//! bounces, then goal and out detection, (5) the stall rule (`referee.rs`: the kick-off shot
//! that may not score, the dropped ball).
//!
//! Sides: home defends −x in the first half and +x in the second ([`World::defends_negative_x`]).
//! Nobody is placed at the side switch: the robots walk in ready; at each switch to set, a robot in an illegal kick-off position (not in its own half, or
//! of the defending team inside the centre circle) is placed at its start pose, as referees do
//! (manual placement). After the kick-off, the team that does not kick off is kept out of the
//! centre circle until the ball is touched or `game.kick_off_time` has passed.
//!
//! Guarantees: no wall clock, no global state, no allocation per step; all randomness comes from
//! the world's seeded streams (physics and sensors separate, so asking for percepts never
//! changes the physics); the same seed and commands give bit-identical states.

mod ball;
mod referee;
mod robot;
pub mod types;

use std::fmt;

use nbh_hal::body::{GaitEngine, GaitOutput};
use nbh_runtime::{Pose2, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, SimConfig};
use crate::field::{End, Field};
use crate::gamecontroller::state::to_ticks;
use crate::gamecontroller::{Game, GameState, Packet, RobotInfo, Team, TeamInfo, Transition};
use crate::rng::Rng;
pub use referee::STALL_REPORT_SECONDS;
pub use types::{Activity, BallState, Dive, Event, Events, Kick, MAX_EVENTS, RobotCommand, RobotState};

/// Largest team (the packet's records hold more, but the event capacity is sized for this).
pub const MAX_ROBOTS: usize = 11;

/// HSL penalty codes the simulator uses.
const PENALTY_PICK_UP: u8 = 5;
pub(crate) const PENALTY_LEAVING_THE_FIELD: u8 = 7;

/// Why a world cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum WorldError {
    Config(ConfigError),
    /// More robots in a team than [`MAX_ROBOTS`].
    TeamSize {
        team: Team,
        robots: usize,
    },
}

impl fmt::Display for WorldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WorldError::Config(e) => e.fmt(f),
            WorldError::TeamSize { team, robots } => {
                write!(f, "{team:?} team has {robots} robots; the simulator supports 0 to {MAX_ROBOTS} per team")
            }
        }
    }
}

impl std::error::Error for WorldError {}

/// Durations of the configured motions in ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Timing {
    pub kick: u32,
    pub kick_contact: u32,
    pub dive: u32,
    pub bend: u32,
    pub cover: u32,
    pub fall: u32,
    pub down: u32,
    pub getup: u32,
    pub removal: u32,
    pub kick_off: u64,
    pub broadcast: u64,
    pub stall: u64,
    pub stall_report: u64,
}

/// The gait engine of one robot. Its state is private to `nbh_hal` and has no `PartialEq`; it is
/// a deterministic function of the commands it received, so two robots are compared through the
/// engine's last output (kept next to it) instead.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Gait(pub GaitEngine);

impl PartialEq for Gait {
    fn eq(&self, _: &Gait) -> bool {
        true
    }
}

/// One robot's full simulation state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Robot {
    pub state: RobotState,
    pub gait: Gait,
    pub gait_out: GaitOutput,
    /// Acceleration in the robot frame during the last step, m/s².
    pub accel: Vec2,
    /// Tilt rate (roll, pitch) during the last step, rad/s.
    pub tilt_rate: Vec2,
    /// Tilt when lying after the current fall or dive.
    pub lying: Vec2,
    pub accel_bias: Vec2,
    pub gyro_bias: Vec2,
    /// Bit j set while in contact with robot j.
    pub contacts: u32,
    /// Penalty code while removed.
    pub penalty: u8,
    /// The gait's own odometry summed since the start (what the robot measures of its motion,
    /// without the world's slip noise, pushes and placements).
    pub odometry: Pose2,
}

/// The simulated match.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    pub(crate) config: SimConfig,
    pub(crate) field: Field,
    pub(crate) timing: Timing,
    pub(crate) tick: u64,
    pub(crate) rng: Rng,
    pub(crate) sensor_rng: Rng,
    pub(crate) ball: BallState,
    pub(crate) robots: Vec<Robot>,
    pub(crate) home: usize,
    pub(crate) game: Game,
    pub(crate) gait_template: Gait,
    pub(crate) broadcasts: u8,
    pub(crate) last_touch: Option<usize>,
    /// While a kick-off (or a dropped ball) is not yet in play: the tick at which it is in play
    /// anyway.
    pub(crate) kick_off_until: Option<u64>,
    pub(crate) referee: referee::Referee,
}

/// Everything observable about the world at one tick (for replays and determinism checks).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub tick: u64,
    pub ball: BallState,
    pub robots: Vec<RobotState>,
    pub game: Game,
}

impl World {
    /// A world with `home` and `away` robots (home first, player numbers from 1), the ball on
    /// the centre mark and the game in initial. `seed` fixes every random draw.
    pub fn new(config: &SimConfig, seed: u64, home: usize, away: usize) -> Result<World, WorldError> {
        config.validate().map_err(WorldError::Config)?;
        for (team, robots) in [(Team::Home, home), (Team::Away, away)] {
            if robots > MAX_ROBOTS {
                return Err(WorldError::TeamSize { team, robots });
            }
        }
        let dt = config.dt;
        let t = |s: f64| to_ticks(s, dt).min(u64::from(u32::MAX)) as u32;
        let timing = Timing {
            kick: t(config.kick.duration).max(1),
            kick_contact: t(config.kick.contact_time),
            dive: t(config.dive.duration).max(1),
            bend: t(config.dive.bend_duration).max(1),
            cover: t(config.dive.cover_delay),
            fall: t(config.contact.fall_time).max(1),
            down: t(config.contact.down_time),
            getup: t(config.contact.getup_time).max(1),
            removal: t(config.game.removal_time),
            kick_off: to_ticks(config.game.kick_off_time, dt),
            broadcast: to_ticks(config.game.broadcast_period, dt).max(1),
            stall: to_ticks(config.game.stall_time, dt).max(1),
            stall_report: to_ticks(referee::STALL_REPORT_SECONDS, dt).max(1),
        };
        let field = Field::new(&config.field);
        let gait = Gait(GaitEngine::new(dt));
        let mut rng = Rng::stream(seed, 1);
        let mut robots = Vec::with_capacity(home + away);
        for i in 0..home + away {
            let (team, k, n) = if i < home { (Team::Home, i, home) } else { (Team::Away, i - home, away) };
            // The first half: home defends −x.
            let pose = start_pose(&field, if team == Team::Home { 1.0 } else { -1.0 }, k, n);
            let (ab, gb) = (config.imu.accel_bias, config.imu.gyro_bias);
            robots.push(Robot {
                state: RobotState {
                    team,
                    number: k as u8 + 1,
                    pose,
                    velocity: Vec3::zeros(),
                    activity: Activity::Walking,
                    tilt: Vec2::zeros(),
                    gaze: 0.0,
                    illegal_motion_ticks: 0,
                    kicks_refused: 0,
                },
                gait,
                gait_out: GaitOutput::default(),
                accel: Vec2::zeros(),
                tilt_rate: Vec2::zeros(),
                lying: Vec2::zeros(),
                accel_bias: Vec2::new(rng.gauss(ab), rng.gauss(ab)),
                gyro_bias: Vec2::new(rng.gauss(gb), rng.gauss(gb)),
                contacts: 0,
                penalty: 0,
                odometry: Pose2::default(),
            });
        }
        Ok(World {
            config: config.clone(),
            field,
            timing,
            tick: 0,
            rng,
            sensor_rng: Rng::stream(seed, 2),
            ball: BallState::default(),
            robots,
            home,
            game: Game::new(&config.game, dt),
            gait_template: gait,
            broadcasts: 0,
            last_touch: None,
            kick_off_until: None,
            referee: referee::Referee::default(),
        })
    }

    /// Advances one tick. `commands[i]` is robot i's command; robots without one (a short slice)
    /// get the default command (stand still).
    pub fn step(&mut self, commands: &[RobotCommand]) -> Events {
        let mut events = Events::default();
        if let Some(t) = self.game.tick() {
            self.on_transition(t, &mut events);
        }
        for i in 0..self.robots.len() {
            let command = commands.get(i).copied().unwrap_or_default();
            self.step_robot(i, &command, &mut events);
        }
        self.robot_contacts(&mut events);
        self.step_ball(&mut events);
        if self.game.state() == GameState::Playing {
            self.stall_rule(&mut events);
        }
        self.tick += 1;
        events
    }

    pub(crate) fn on_transition(&mut self, t: Transition, events: &mut Events) {
        events.push(Event::State(t));
        if matches!(t.to, GameState::Ready | GameState::Set | GameState::Initial) {
            self.ball = BallState::default();
            self.last_touch = None;
        }
        // A kick-off (playing after set) is in play once the ball is touched or after
        // `kick_off_time`; until then the other team keeps out of the centre circle. At half time
        // nobody is placed: the robots walk to their new side in ready, and those that stand
        // illegally at set are placed below.
        let kick_off = t.from == GameState::Set && t.to == GameState::Playing;
        self.kick_off_until = kick_off.then_some(self.tick + self.timing.kick_off);
        self.referee.keep_out_both = false;
        if kick_off {
            self.kick_off_starts();
        }
        if t.to == GameState::Set {
            for i in 0..self.robots.len() {
                if self.robots[i].state.activity.on_field() && !self.legal_kick_off_position(i) {
                    let pose = self.start_pose_of(i);
                    self.place_robot(i, pose);
                }
            }
        }
    }

    /// Robot `i`'s start pose for the side its team plays on now.
    pub(crate) fn start_pose_of(&self, i: usize) -> Pose2 {
        let team = self.robots[i].state.team;
        let (k, n) = if team == Team::Home { (i, self.home) } else { (i - self.home, self.robots.len() - self.home) };
        start_pose(&self.field, self.game.attack_sign(team), k, n)
    }

    /// At a kick-off every robot is in its own half, and the defending team's robots are outside
    /// the centre circle.
    fn legal_kick_off_position(&self, i: usize) -> bool {
        let r = &self.robots[i].state;
        let p = r.pose.position();
        let own_half = p.x * self.game.attack_sign(r.team) <= 0.0;
        let kicking = self.game.kick_off() == r.team;
        own_half && (kicking || p.norm() >= self.field.centre_circle_radius + self.config.robot.radius)
    }

    /// Sets the game state (a referee's decision, or a technical challenge that starts in
    /// playing); returns the resulting event, if the state changed.
    pub fn set_game_state(&mut self, state: GameState) -> Option<Event> {
        let t = self.game.set_state(state)?;
        let mut events = Events::default();
        self.on_transition(t, &mut events);
        Some(Event::State(t))
    }

    /// Puts the ball at `pos` with velocity `vel` (set pieces, technical challenges, tests).
    /// Returns false, and changes nothing, for a non-finite position or velocity.
    pub fn place_ball(&mut self, pos: Vec2, vel: Vec2) -> bool {
        let ok = pos.iter().chain(vel.iter()).all(|v| v.is_finite());
        if ok {
            self.ball = BallState { pos, vel };
        }
        ok
    }

    /// Puts robot `robot` at `pose`, standing. Returns false, and changes nothing, for an unknown
    /// index or a non-finite pose.
    pub fn place_robot(&mut self, robot: usize, pose: Pose2) -> bool {
        let template = self.gait_template;
        if ![pose.x, pose.y, pose.theta].iter().all(|v| v.is_finite()) {
            return false;
        }
        let Some(r) = self.robots.get_mut(robot) else { return false };
        r.state.pose = Pose2::new(pose.x, pose.y, nbh_hal::body::gait::wrap_angle(pose.theta));
        r.state.velocity = Vec3::zeros();
        r.state.activity = Activity::Walking;
        r.state.tilt = Vec2::zeros();
        r.gait = template;
        r.gait_out = GaitOutput::default();
        r.contacts = 0;
        true
    }

    /// Takes a robot off the field for `game.removal_time` (the referee's pick-up penalty); it
    /// re-enters at its own half's touch line. Returns false for an unknown or removed robot.
    pub fn remove_robot(&mut self, robot: usize) -> bool {
        let ticks = self.timing.removal;
        match self.robots.get_mut(robot) {
            Some(r) if r.state.activity.on_field() => {
                r.state.activity = Activity::Removed { left: ticks };
                r.penalty = PENALTY_PICK_UP;
                true
            }
            _ => false,
        }
    }

    /// Pushes an upright robot over toward `towards` (field frame), as a hard contact would: it
    /// falls, lies, and gets up as after any fall. False, with nothing changed, for an unknown
    /// robot, one that is not upright, or a non-finite or zero direction.
    pub fn push_over(&mut self, robot: usize, towards: Vec2) -> bool {
        let ok = towards.iter().all(|v| v.is_finite()) && towards.norm() > 0.0;
        match self.robots.get(robot) {
            Some(r) if ok && r.state.activity.upright() => {
                let mut events = Events::default();
                self.fall(robot, towards, &mut events);
                true
            }
            _ => false,
        }
    }

    /// Ticks simulated so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.config.dt
    }

    /// The configuration the world runs with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The field's landmarks.
    pub fn field(&self) -> &Field {
        &self.field
    }

    /// The ball's true state.
    pub fn ball(&self) -> BallState {
        self.ball
    }

    /// Number of robots (home + away).
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Number of home robots (indices 0..home; away robots follow).
    pub fn home_count(&self) -> usize {
        self.home
    }

    /// A robot's state (`None` for an unknown index).
    pub fn robot(&self, robot: usize) -> Option<RobotState> {
        self.robots.get(robot).map(|r| r.state)
    }

    /// The last output of a robot's gait engine (walking velocity, phase, joint targets).
    pub fn gait_output(&self, robot: usize) -> Option<GaitOutput> {
        self.robots.get(robot).map(|r| r.gait_out)
    }

    /// Robot `robot`'s odometry: the increments its gait engine measured (forward kinematics of
    /// the support foot), composed since the world began, in the frame it started in. The world
    /// moves the robot by these increments with slip noise, and contacts and placements move it
    /// without them, so this is what the robot itself knows of its motion, not its true pose.
    pub fn odometry(&self, robot: usize) -> Option<Pose2> {
        self.robots.get(robot).map(|r| r.odometry)
    }

    /// The GameController's state.
    pub fn game(&self) -> &Game {
        &self.game
    }

    /// True if `team` defends the goal at −x now (home in the first half, away in the second).
    pub fn defends_negative_x(&self, team: Team) -> bool {
        self.game.defends_negative_x(team)
    }

    /// +1 if `team` attacks towards +x now, −1 if towards −x.
    pub fn attack_sign(&self, team: Team) -> f64 {
        self.game.attack_sign(team)
    }

    /// The end of the field `team` defends now.
    pub fn defended_end(&self, team: Team) -> End {
        End::defended(self.game.defends_negative_x(team))
    }

    /// The team that defends `end` now.
    pub fn defender(&self, end: End) -> Team {
        let negative = self.game.negative_x_team();
        if end == End::NegativeX { negative } else { negative.other() }
    }

    /// Goals of (home, away).
    pub fn score(&self) -> [u8; 2] {
        self.game.score()
    }

    /// The robot that touched the ball last (kick or bounce).
    pub fn last_touch(&self) -> Option<usize> {
        self.last_touch
    }

    /// All observable state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            tick: self.tick,
            ball: self.ball,
            robots: self.robots.iter().map(|r| r.state).collect(),
            game: self.game.clone(),
        }
    }

    /// True on the ticks at which the GameController broadcasts (every `game.broadcast_period`).
    pub fn gc_broadcast_due(&self) -> bool {
        self.tick.is_multiple_of(self.timing.broadcast)
    }

    /// The control message a GameController would send now (encode it with [`Packet::encode`]).
    /// The packet number counts broadcasts, so call this once per broadcast. As in the
    /// GameController, `teams[0]` is the team that defends the −x goal (the left one as the GC
    /// sees the field), so the two records swap at half time; robots find their own record by
    /// team number, and the half (`firstHalf`) with that order tells them their side.
    pub fn gc_packet(&mut self) -> Packet {
        let g = &self.game;
        let numbers = self.config.game.team_numbers;
        let order = [g.negative_x_team(), g.negative_x_team().other()];
        let mut teams = [TeamInfo::default(); 2];
        for (info, team) in teams.iter_mut().zip(order) {
            let t = team.index();
            info.team_number = numbers[t];
            info.field_player_colour = t as u8; // blue, red: a team keeps its colour
            info.goalkeeper_colour = 2 + t as u8;
            info.goalkeeper = 1;
            info.score = g.score()[t];
            info.message_budget = u16::MAX;
        }
        for r in &self.robots {
            let slot = usize::from(r.state.number.saturating_sub(1));
            let record = usize::from(r.state.team != order[0]);
            let Some(p) = teams[record].players.get_mut(slot) else { continue };
            if let Activity::Removed { left } = r.state.activity {
                let secs = (f64::from(left) * self.config.dt).round().min(255.0) as u8;
                *p = RobotInfo { penalty: r.penalty, secs_till_unpenalised: secs, ..RobotInfo::default() };
            }
        }
        let secondary = match g.state() {
            GameState::Ready => self.config.game.ready_time - g.secs_in_state(),
            GameState::Set => self.config.game.set_time - g.secs_in_state(),
            _ => 0.0,
        };
        let packet = Packet {
            packet_number: self.broadcasts,
            players_per_team: self.home.max(self.robots.len() - self.home) as u8,
            competition_type: 0,
            stopped: false,
            game_phase: 0,
            state: g.state(),
            set_play: 0,
            first_half: g.first_half(),
            kicking_team: numbers[g.kick_off().index()],
            secs_remaining: g.secs_remaining().ceil().min(f64::from(i16::MAX)) as i16,
            secondary_time: secondary.max(0.0).ceil().min(f64::from(i16::MAX)) as i16,
            teams,
        };
        self.broadcasts = self.broadcasts.wrapping_add(1);
        packet
    }
}

/// The start pose of robot `k` of `n` in a team that attacks towards `sign` · x: player 1 in
/// front of its goal, the others spread across the own half, all facing the opponent goal. The
/// poses of a team attacking −x are those of one attacking +x turned by π about the centre mark,
/// the field's symmetry, so both sides line up alike.
fn start_pose(field: &Field, sign: f64, k: usize, n: usize) -> Pose2 {
    let (x, y) = if k == 0 {
        (-(field.half_length - 0.5), 0.0)
    } else {
        let others = (n - 1).max(1) as f64;
        (-0.5 * field.half_length, field.half_width * (2.0 * (k as f64 - 0.5) / others - 1.0) * 0.8)
    };
    if sign > 0.0 { Pose2::new(x, y, 0.0) } else { Pose2::new(-x, -y, -std::f64::consts::PI) }
}

pub(crate) use PENALTY_LEAVING_THE_FIELD as LEAVING_PENALTY;
pub(crate) use robot::to_local as robot_frame;
