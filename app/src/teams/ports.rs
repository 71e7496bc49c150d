//! The parts of the one adapter to the robot interface that do not depend on the simulator:
//! which ports a program reads and when ([`Schedule`]), the GameController's packet as the
//! robot reads it ([`game_info`]), the teammates' messages through `nbh_net`'s [`Receiver`]
//! ([`MateTable`]), the camera's percepts into the camera ports ([`fill_camera`]), and the
//! program's outputs as a team message ([`team_message`]) and as the body's command
//! ([`command`]), and the robot's status message to the GameController ([`status_message`]).
//!
//! Used by the simulator's adapter (`interface.rs`) and by the robot process (`crate::robot`),
//! so a program sees the same inputs from the same packets, messages and percepts in both.
//!
//! Guarantees: pure functions of their arguments (no clock: times are given); no allocation.

use nbh_hal::body::Side;
use nbh_net::gamecontroller::StatusMessage;
use nbh_net::team::{MAX_PLAYER, Receiver, TeamKey, TeamMessage};
use nbh_runtime::ports::{PortDirection, PortSchema, find};
use nbh_runtime::robot::{Dive, Game, GameInfo, Inputs, KickLeg, MATES, Mate, Outputs, Percept, Role};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{Kick, Packet, Percepts, RobotCommand};

/// A team message every this many ticks (96 ms, about 10 Hz as HL teams send).
pub const MESSAGE_TICKS: u64 = 8;

/// A received team message is dropped when it arrived this much later than the sender's fastest
/// delivery (far above the simulated network's latency and jitter, and loopback's).
pub const MAX_MESSAGE_AGE_MS: u32 = 1_000;

/// The interface's ports the adapter serves, each with the program's use of it (`None`: unused).
#[derive(Clone, Copy, Debug, Default)]
pub struct Schedule {
    pub servo: Option<PortSchema>,
    pub goal: Option<PortSchema>,
    pub imu: Option<PortSchema>,
    pub ball: Option<PortSchema>,
    pub ball_velocity: Option<PortSchema>,
    pub own_goal: Option<PortSchema>,
    pub opponent_goal: Option<PortSchema>,
    pub posts: Option<PortSchema>,
    pub obstacle: Option<PortSchema>,
    pub localization: Option<PortSchema>,
    pub game: Option<PortSchema>,
    pub player_number: Option<PortSchema>,
    pub field: Option<PortSchema>,
    pub config: Option<PortSchema>,
    pub mates: Option<PortSchema>,
    /// The program writes at least one `tell_*` port: it talks to its team.
    pub tells: bool,
}

impl Schedule {
    pub fn of(ports: &[PortSchema]) -> Schedule {
        let used = |name: &str, direction| find(ports, name, direction).filter(PortSchema::used);
        let input = |name: &str| used(name, PortDirection::In);
        Schedule {
            servo: input("servo"),
            goal: used("goal", PortDirection::Out).or(used("stiffness", PortDirection::Out)),
            imu: input("imu"),
            ball: input("ball"),
            ball_velocity: input("ball_velocity"),
            own_goal: input("own_goal"),
            opponent_goal: input("opponent_goal"),
            posts: input("posts"),
            obstacle: input("obstacle"),
            localization: input("localization"),
            game: input("game"),
            player_number: input("player_number"),
            field: input("field"),
            config: input("config"),
            mates: input("mates"),
            tells: ports.iter().any(|p| p.direction == PortDirection::Out && p.name.starts_with("tell_") && p.used()),
        }
    }

    /// The bus cycles: on the ticks the servo states are read, or, for a program that only
    /// commands servos, written.
    pub fn servo_cycle(&self) -> Option<PortSchema> {
        self.servo.or(self.goal)
    }

    pub fn camera(&self) -> [Option<PortSchema>; 6] {
        [self.ball, self.ball_velocity, self.own_goal, self.opponent_goal, self.posts, self.obstacle]
    }

    /// A camera frame is needed at tick `n`: a camera port or the localization is due.
    pub fn frame_due(&self, n: u64) -> bool {
        self.camera().iter().any(|&p| due(p, n)) || due(self.localization, n)
    }
}

/// Whether `port` is used and due at tick `tick`.
pub fn due(port: Option<PortSchema>, tick: u64) -> bool {
    port.is_some_and(|p| p.due(tick))
}

/// Copies one camera frame's percepts into the camera ports due at tick `n`.
pub fn fill_camera(s: &Schedule, n: u64, seen: &Percepts, inputs: &mut Inputs) {
    let percept = |p: nbh_sim::Percept| Percept { pos: p.pos, conf: p.conf };
    if due(s.ball, n) {
        inputs.ball = percept(seen.ball);
    }
    if due(s.ball_velocity, n) {
        inputs.ball_velocity = seen.ball_velocity;
    }
    if due(s.own_goal, n) {
        inputs.own_goal = percept(seen.own_goal);
    }
    if due(s.opponent_goal, n) {
        inputs.opponent_goal = percept(seen.opponent_goal);
    }
    if due(s.posts, n) {
        for (slot, p) in inputs.posts.iter_mut().zip(seen.goalposts) {
            *slot = percept(p);
        }
    }
    if due(s.obstacle, n) {
        inputs.obstacle = percept(seen.obstacle);
    }
}

/// Logical milliseconds of tick `tick` (the robots' shared clock in a simulation).
pub fn millis(tick: u64, dt: f64) -> u32 {
    (tick as f64 * dt * 1000.0).round() as u64 as u32
}

/// The team-message receiver of one robot and the newest message of each teammate (by player
/// number − 1, with its sending tick).
#[derive(Clone, Debug, Default)]
pub struct MateTable {
    /// Made on the first tick, when the robot's team and number are known.
    pub receiver: Option<Receiver>,
    newest: [Option<(u64, TeamMessage)>; MAX_PLAYER as usize],
}

impl MateTable {
    /// The receiver of player `number` of team `team`, made with `key()` the first time.
    pub fn open(&mut self, team: u8, number: u8, key: impl FnOnce() -> TeamKey) -> &mut Receiver {
        self.receiver.get_or_insert_with(|| Receiver::new(team, number, key(), MAX_MESSAGE_AGE_MS))
    }

    /// Keeps the newest accepted message of each player (its time orders them; whatever the
    /// receiver drops is counted there).
    pub fn receive(&mut self, now: u64, dt: f64, bytes: &[u8]) {
        let Some(receiver) = self.receiver.as_mut() else { return };
        let Ok(accepted) = receiver.accept(bytes, millis(now, dt)) else { return };
        let m = accepted.message;
        let sent = (f64::from(m.time_ms) / (dt * 1000.0)).round() as u64;
        let slot = &mut self.newest[usize::from(m.player - 1)];
        if slot.is_none_or(|(newest, _)| newest <= sent) {
            *slot = Some((sent, m));
        }
    }

    /// The newest message of player `number` and the tick it was sent at, if any arrived.
    pub fn newest(&self, number: u8) -> Option<&(u64, TeamMessage)> {
        self.newest.get(usize::from(number.checked_sub(1)?))?.as_ref()
    }

    /// Up to [`MATES`] teammates other than `number`, lowest number first; the rest invalid.
    pub fn fill(&self, number: u8, tick: u64, dt: f64, mates: &mut [Mate; MATES]) {
        *mates = [Mate::default(); MATES];
        let others = self.newest.iter().enumerate().filter(|(slot, _)| slot + 1 != usize::from(number));
        let known = others.filter_map(|(_, m)| m.as_ref());
        for (mate, (sent, m)) in mates.iter_mut().zip(known) {
            *mate = Mate {
                valid: true,
                number: i64::from(m.player),
                role: role_of(m.role),
                fallen: m.fallen,
                ball: Vec2::new(f64::from(m.ball[0]), f64::from(m.ball[1])),
                ball_conf: f64::from(m.ball_conf),
                time_to_ball: f64::from(m.time_to_ball),
                pose: Pose2::new(f64::from(m.pose[0]), f64::from(m.pose[1]), f64::from(m.pose[2])),
                age: tick.saturating_sub(*sent) as f64 * dt,
                claim: m.claim,
                utility: f64::from(m.utility),
            };
        }
    }
}

/// The `field` port's value: the size of `field`.
pub fn field_info(field: &nbh_sim::field::Field) -> nbh_runtime::robot::FieldInfo {
    nbh_runtime::robot::FieldInfo {
        half_length: field.half_length,
        half_width: field.half_width,
        goal_half_width: field.half_goal_width,
    }
}

/// The role of a team message's wire code.
pub fn role_of(code: u8) -> Role {
    match code {
        0 => Role::Striker,
        1 => Role::Defender,
        _ => Role::Goalie,
    }
}

/// The team message of robot `number` of team `team` from the program's outputs. The interface
/// has no ports yet for the pose covariance and the ball velocity: they go out as 0 ("not
/// given").
pub fn team_message(out: &Outputs, team: u8, number: u8, sequence: u32, time_ms: u32) -> TeamMessage {
    TeamMessage {
        team,
        player: number,
        sequence,
        time_ms,
        role: match out.role {
            Role::Striker => 0,
            Role::Defender => 1,
            Role::Goalie => 2,
        },
        fallen: out.tell_fallen,
        pose: [out.tell_pose.x as f32, out.tell_pose.y as f32, out.tell_pose.theta as f32],
        pose_conf: out.tell_pose_conf as f32,
        ball: [out.tell_ball.x as f32, out.tell_ball.y as f32],
        ball_conf: out.tell_ball_conf as f32,
        time_to_ball: out.tell_time_to_ball.min(999.0) as f32,
        claim: out.tell_claim,
        // A finite number always (the receiver refuses messages with NaN or ∞).
        utility: if out.tell_utility.is_finite() { out.tell_utility.clamp(-1e6, 1e6) as f32 } else { 0.0 },
        ..TeamMessage::default()
    }
}

/// The status message robot `number` of team `team` sends the GameController: its pose
/// (`pose`, team frame, m and rad: +x toward the goal it attacks, as the GameController counts),
/// whether it lies, and the ball relative to it as the camera saw it `ball_age` seconds ago
/// (`None`: never). In mm, as the message carries them.
pub fn status_message(team: u8, number: u8, fallen: bool, pose: Pose2, ball: Option<(Vec2, f64)>) -> StatusMessage {
    let mm = |v: f64| (v * 1000.0) as f32;
    let (ball, ball_age) = match ball {
        Some((at, age)) => ([mm(at.x), mm(at.y)], age as f32),
        None => ([0.0, 0.0], -1.0),
    };
    StatusMessage {
        player_num: number,
        team_num: team,
        fallen,
        pose: [mm(pose.x), mm(pose.y), pose.theta as f32],
        ball_age,
        ball,
    }
}

/// The GameController's newest packet as robot `number` of the team `team_number` reads it.
pub fn game_info(packet: Option<&Packet>, team_number: u8, number: u8) -> GameInfo {
    let Some(p) = packet else {
        return GameInfo { players: 1, ..GameInfo::default() };
    };
    let ours = p.teams.iter().find(|t| t.team_number == team_number);
    GameInfo {
        state: match p.state {
            nbh_sim::GameState::Initial => Game::Initial,
            nbh_sim::GameState::Ready => Game::Ready,
            nbh_sim::GameState::Set => Game::Set,
            nbh_sim::GameState::Playing => Game::Playing,
            nbh_sim::GameState::Finished => Game::Finished,
        },
        our_kickoff: p.kicking_team == team_number,
        penalized: ours
            .and_then(|t| t.players.get(usize::from(number.saturating_sub(1))))
            .is_some_and(|r| r.penalty != 0),
        players: i64::from(p.players_per_team),
        // The packet lists the team that defends the −x goal first.
        left_side: p.teams[0].team_number == team_number,
    }
}

/// The program's outputs as the body's command.
pub fn command(out: &Outputs) -> RobotCommand {
    let leg = match out.kick {
        KickLeg::None => None,
        KickLeg::Left => Some(Side::Left),
        KickLeg::Right => Some(Side::Right),
    };
    RobotCommand {
        walk: out.walk,
        kick: leg.map(|leg| Kick { leg, strength: out.kick_strength, yaw: out.kick_yaw }),
        dive: match out.dive {
            Dive::None => None,
            Dive::Left => Some(nbh_sim::Dive::Left),
            Dive::Right => Some(nbh_sim::Dive::Right),
            Dive::Bend => Some(nbh_sim::Dive::Bend),
        },
        gaze: out.gaze,
    }
}
