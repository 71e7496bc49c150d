//! The robot interface: the Rust side of `behaviors/lib/robot.nbh`, the hardware every soccer
//! program is written against, in the simulator and on a real robot.
//!
//! The library declares these types as `extern struct`/`extern enum` and binds its `hardware`
//! block to [`Inputs`] and [`Outputs`]
//! (`hardware = "nbh_runtime::robot::Inputs", "nbh_runtime::robot::Outputs" { ... }`), so every
//! program that `use`s it has exactly these `Inputs` and `Outputs` types and one adapter serves
//! them all. Guarantees: the generated code of each such program checks, through rustc, that every
//! port it declares is a field here with the declared type; each struct has exactly the fields the
//! library declares (struct literals in `.nbh` name them all); every type is `Copy` and `Default`
//! (a zero value: not seen, not valid, the first variant). Which ports a program actually reads or
//! writes, and how often, is its [`crate::ports::PortSchema`] table (`Program::PORTS`).

use crate::program::DynProgram;
use crate::{Pose2, Vec2, Vec3};

/// Servos of the KidSize robot (`servo`, `goal`, `stiffness`).
pub const SERVOS: usize = 20;
/// Goal posts a camera reports (`posts`): own left, own right, opponent left, opponent right.
pub const POSTS: usize = 4;
/// Teammates whose newest message a robot keeps (`mates`).
pub const MATES: usize = 4;

/// The GameController's game state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Game {
    #[default]
    Initial,
    Ready,
    Set,
    Playing,
    Finished,
}

/// The leg of a kick, or none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum KickLeg {
    #[default]
    None,
    Left,
    Right,
}

/// A goalie motion: a dive to one side, a bend forward, or none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Dive {
    #[default]
    None,
    Left,
    Right,
    Bend,
}

/// A robot's role in its team, as it plays it and as it tells its teammates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Role {
    #[default]
    Striker,
    Defender,
    Goalie,
}

impl Role {
    /// The role's name, lower case (the replay's label).
    pub fn label(self) -> &'static str {
        match self {
            Role::Striker => "striker",
            Role::Defender => "defender",
            Role::Goalie => "goalie",
        }
    }
}

/// Who keeps the goal: player 1, or nobody (every robot a field player).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Lineup {
    #[default]
    Goalie,
    Field,
}

/// What the robot is asked to do: play a game, or one of the technical challenges (the team
/// level's special behaviors for them; `nbh challenge`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Task {
    #[default]
    Game,
    /// Walk through a course of poles without touching one.
    Obstacles,
    /// Dribble the ball in slalom around poles.
    Slalom,
    /// Pass the ball between two field players.
    Passing,
}

/// The field's size (the simulator's configuration, or the venue's on a real robot).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FieldInfo {
    /// Half the touch line: the goal lines are at x = ±`half_length`, m.
    pub half_length: f64,
    /// Half the goal line: the touch lines are at y = ±`half_width`, m.
    pub half_width: f64,
    /// Half the inner distance between the posts, m.
    pub goal_half_width: f64,
}

/// A team's variant, fixed for a game: the same program plays several ways with no Rust per team.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TeamConfig {
    /// The team level is off: every player attacks alone.
    pub solo: bool,
    pub lineup: Lineup,
    /// Dribble instead of kicking close to the opponent goal (the paper's default ball handling).
    pub dribble_at_goal: bool,
    /// A game, or a technical challenge.
    pub task: Task,
}

/// One servo's state as the bus reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoState {
    /// rad.
    pub position: f64,
    /// rad/s.
    pub speed: f64,
    /// Signed fraction of the maximum torque.
    pub load: f64,
    /// °C.
    pub temperature: f64,
    /// V.
    pub voltage: f64,
}

/// The trunk's IMU.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Imu {
    /// Specific force (x, y) in the trunk frame, g.
    pub accel: Vec2,
    /// Angular velocity (roll rate, pitch rate), rad/s.
    pub gyro: Vec2,
}

/// A vision percept in the robot frame (x forward, y left); `conf` 0 means not seen.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Percept {
    pub pos: Vec2,
    pub conf: f64,
}

/// Self-localization in the team's frame (own goal at −x, the opponent goal at +x).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Localization {
    pub pose: Pose2,
    pub conf: f64,
}

/// The GameController's newest packet, as this robot reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GameInfo {
    pub state: Game,
    /// Our team kicks off (or kicked off the current half).
    pub our_kickoff: bool,
    /// This robot is penalized (taken off the field).
    pub penalized: bool,
    /// Players per team.
    pub players: i64,
    /// The team's side: it defends the goal at the field's −x end (the packet's first team).
    pub left_side: bool,
}

/// The newest message of one teammate (`valid` false when none has arrived).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mate {
    pub valid: bool,
    /// The teammate's player number.
    pub number: i64,
    pub role: Role,
    pub fallen: bool,
    /// Its ball estimate, field frame (the team's frame), m.
    pub ball: Vec2,
    pub ball_conf: f64,
    /// Its estimated time to reach the ball, s.
    pub time_to_ball: f64,
    /// Its pose estimate, field frame.
    pub pose: Pose2,
    /// Seconds since it sent the message.
    pub age: f64,
    /// It claims ball control (it plays the ball).
    pub claim: bool,
    /// The utility of its claim (higher plays the ball).
    pub utility: f64,
}

/// Every physical sensor of the interface (the `in` ports of `behaviors/lib/robot.nbh`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    pub servo: [ServoState; SERVOS],
    pub imu: Imu,
    pub ball: Percept,
    /// Ball velocity in the robot frame, m/s (0 when the ball is not seen).
    pub ball_velocity: Vec2,
    pub own_goal: Percept,
    pub opponent_goal: Percept,
    pub posts: [Percept; POSTS],
    pub obstacle: Percept,
    pub localization: Localization,
    pub game: GameInfo,
    pub player_number: i64,
    pub field: FieldInfo,
    pub config: TeamConfig,
    pub mates: [Mate; MATES],
}

/// Every physical actuator of the interface (the `out` ports of `behaviors/lib/robot.nbh`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Servo goal positions, rad.
    pub goal: [f64; SERVOS],
    /// Servo stiffness, 1 stiff … 0 limp.
    pub stiffness: [f64; SERVOS],
    /// The gait target (vx m/s, vy m/s, vθ rad/s) the legs walk with.
    pub walk: Vec3,
    /// Trunk twist that turns the cameras, rad.
    pub gaze: f64,
    /// The kick the legs play: leg, strength (0 … 1) and direction (rad).
    pub kick: KickLeg,
    pub kick_strength: f64,
    pub kick_yaw: f64,
    /// The goalie motion.
    pub dive: Dive,
    /// The role the robot plays (shown in the replay, sent in the team message).
    pub role: Role,
    /// The team message's contents (a program that writes none of them sends no message).
    pub tell_fallen: bool,
    pub tell_ball: Vec2,
    pub tell_ball_conf: f64,
    pub tell_time_to_ball: f64,
    pub tell_pose: Pose2,
    pub tell_pose_conf: f64,
    pub tell_claim: bool,
    pub tell_utility: f64,
}

/// A program written against the interface, behind a pointer (so a driver can pick it by name).
pub type RobotProgram = Box<dyn DynProgram<Inputs, Outputs> + Send>;

/// One program written against the interface: `behaviors/build.rs` lists every team directory
/// whose program binds its hardware to [`Inputs`] and [`Outputs`] (`nbh_behaviors::TEAMS`).
#[derive(Clone, Copy, Debug)]
pub struct TeamProgram {
    /// The directory's name under `behaviors/programs/` (the team's name).
    pub name: &'static str,
    /// The `.nbh` program's name.
    pub program: &'static str,
    /// A new instance of the program in its initial state.
    pub new: fn() -> RobotProgram,
}
