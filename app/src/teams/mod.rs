//! The teams that can play in the simulator, and the simulated hardware their programs run on.
//!
//! Each team is a `.nbh` program compiled by `nbh-behaviors`; a [`Brain`] is one robot's
//! instance of it plus the adapter from the simulator to the program's `hardware` block
//! (inputs) and back (outputs → [`RobotCommand`]). Guarantees: a brain is a deterministic
//! function of the seed, the world and the packets and messages it received; it never reads a
//! clock.

// Every team program declares the same `Game`, `KickLeg` and (goalie teams) `Dive` enums, each
// as its own generated type; these map the simulator's values to and from any of them.

/// The simulator's game state as the program's `Game` enum.
macro_rules! program_game {
    ($state:expr, $Game:ident) => {
        match $state {
            nbh_sim::GameState::Initial => $Game::Initial,
            nbh_sim::GameState::Ready => $Game::Ready,
            nbh_sim::GameState::Set => $Game::Set,
            nbh_sim::GameState::Playing => $Game::Playing,
            nbh_sim::GameState::Finished => $Game::Finished,
        }
    };
}

/// The program's `KickLeg` output as the leg of a kick, if any.
macro_rules! kick_side {
    ($leg:expr, $KickLeg:ident) => {
        match $leg {
            $KickLeg::None => None,
            $KickLeg::Left => Some(nbh_hal::body::Side::Left),
            $KickLeg::Right => Some(nbh_hal::body::Side::Right),
        }
    };
}

/// The program's `Dive` output as the world's goalie motion, if any.
macro_rules! goalie_dive {
    ($dive:expr, $Dive:ident) => {
        match $dive {
            $Dive::None => None,
            $Dive::Left => Some(nbh_sim::Dive::Left),
            $Dive::Right => Some(nbh_sim::Dive::Right),
            $Dive::Bend => Some(nbh_sim::Dive::Bend),
        }
    };
}

mod chaser;
mod message;
mod nimbro;
mod osaka;
mod servos;

use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_sim::{Packet, Percepts, RobotCommand, SimNetwork, World};

pub use message::{MESSAGE_SIZE, TeamMessage};
pub use servos::{BusMode, ServoBank, ServoReading};

/// The teams that can play (compiled from `behaviors/programs/`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TeamName {
    /// The paper's behavior hierarchy: joints, body parts, player, team (`behaviors/programs/nimbro`).
    Nimbro,
    /// Baseline: every player chases the ball and kicks it toward the goal.
    Chaser,
    /// Baseline: a dedicated goalie and a fast striker that kicks hard.
    Osaka,
}

impl TeamName {
    pub const ALL: &'static [(&'static str, TeamName)] =
        &[("nimbro", TeamName::Nimbro), ("chaser", TeamName::Chaser), ("osaka", TeamName::Osaka)];

    pub fn parse(name: &str) -> Result<TeamName, String> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| {
            let known: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
            format!("unknown team `{name}`; the teams are: {}", known.join(", "))
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            TeamName::Nimbro => "nimbro",
            TeamName::Chaser => "chaser",
            TeamName::Osaka => "osaka",
        }
    }

    /// A new brain for robot `robot` of the world (its team's program in its initial state).
    pub fn brain(self, setup: &BrainSetup) -> Result<Box<dyn Brain>, String> {
        Ok(match self {
            TeamName::Nimbro => Box::new(nimbro::NimbroBrain::new(setup)?),
            TeamName::Chaser => Box::new(chaser::ChaserBrain::default()),
            TeamName::Osaka => Box::new(osaka::OsakaBrain::default()),
        })
    }
}

/// What a brain is built from.
#[derive(Clone, Copy, Debug)]
pub struct BrainSetup {
    /// The robot's index in the world.
    pub robot: usize,
    /// The match seed (each brain derives its own noise stream from it).
    pub seed: u64,
    /// How servo states are produced for programs with joints.
    pub bus: BusMode,
    /// Base period, s.
    pub dt: f64,
}

/// Where the robots' percepts come from.
pub trait Vision {
    /// One camera frame of robot `robot` (robot frame, with confidences).
    fn frame(&mut self, world: &mut World, robot: usize) -> Percepts;
}

/// The simulator's camera model (`docs/sim.md`): the default, `--vision simulated`.
pub struct CameraModel;

impl Vision for CameraModel {
    fn frame(&mut self, world: &mut World, robot: usize) -> Percepts {
        world.percepts(robot)
    }
}

/// `--vision`: the simulator's camera model, or rendered camera images run through the vision
/// pipeline (`pixels`, which arrives with the vision work; until then it is refused).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VisionMode {
    #[default]
    Simulated,
}

impl VisionMode {
    pub fn parse(text: &str) -> Result<VisionMode, String> {
        match text {
            "simulated" => Ok(VisionMode::Simulated),
            "pixels" => Err("`--vision pixels` (rendered camera images through the vision pipeline) is not available \
                             yet: it comes with the vision pipeline; use `--vision simulated`"
                .into()),
            _ => Err(format!("unknown vision mode `{text}`; use `simulated`")),
        }
    }

    /// The percept source of this mode.
    pub fn source(self) -> Box<dyn Vision + Send> {
        match self {
            VisionMode::Simulated => Box::new(CameraModel),
        }
    }
}

/// The simulated hardware of one tick, shared by all robots.
pub struct Hardware<'a> {
    pub world: &'a mut World,
    /// The cameras (and, with `pixels`, the vision pipeline).
    pub vision: &'a mut dyn Vision,
    /// The GameController broadcast the robots received last (`None` before the first).
    pub packet: Option<&'a Packet>,
    pub network: &'a mut SimNetwork,
}

/// One robot's program and its adapter to the simulator.
pub trait Brain {
    /// Fills the program's inputs from the simulated hardware, runs one base tick and turns the
    /// outputs into the robot's command.
    fn think(&mut self, hw: &mut Hardware<'_>, robot: usize, trace: Option<&mut TraceRecorder>) -> RobotCommand;

    /// The program's trace layout.
    fn schema(&self) -> &'static TraceSchema;

    /// A short label of what the robot does now (its role), for the replay.
    fn role(&self) -> &'static str;

    /// Servo bus cycles that failed so far (the program kept the last states); 0 without a bus.
    fn bus_failures(&self) -> u64 {
        0
    }
}

/// The game state of the newest GameController packet, in the programs' terms.
fn packet_state(packet: Option<&Packet>) -> nbh_sim::GameState {
    packet.map_or(nbh_sim::GameState::Initial, |p| p.state)
}
