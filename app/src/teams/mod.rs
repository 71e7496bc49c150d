//! The teams that can play in the simulator, and the simulated hardware their programs run on.
//!
//! Each team is a `.nbh` program written against the robot interface (`behaviors/lib/robot.nbh`)
//! and compiled by `nbh-behaviors`, which lists them in `nbh_behaviors::TEAMS`; a [`Brain`] is one
//! robot's instance of it plus the one adapter from the simulator to the interface
//! ([`InterfaceBrain`]). Guarantees: a brain is a deterministic function of the seed, the world and
//! the packets and messages it received; it never reads a clock.

mod interface;
mod message;
pub mod pixels;
mod servos;

use nbh_runtime::robot::TeamProgram;
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_sim::{Packet, Percepts, RobotCommand, SimNetwork, World};

pub use interface::{InterfaceBrain, LocalizationStandIn};
pub use message::{MESSAGE_SIZE, TeamMessage};
pub use pixels::PixelVision;
pub use servos::{BusMode, ServoBank, ServoReading};

/// A team that can play: a program directory of `behaviors/programs/` written against the robot
/// interface (an index into `nbh_behaviors::TEAMS`, so adding a team is adding a directory).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TeamName(usize);

impl TeamName {
    /// Every team, in name order.
    pub fn all() -> impl Iterator<Item = TeamName> {
        (0..nbh_behaviors::TEAMS.len()).map(TeamName)
    }

    pub fn parse(name: &str) -> Result<TeamName, String> {
        Self::all().find(|t| t.name() == name).ok_or_else(|| {
            let known: Vec<&str> = Self::all().map(TeamName::name).collect();
            format!("unknown team `{name}`; the teams are: {}", known.join(", "))
        })
    }

    fn program(self) -> &'static TeamProgram {
        &nbh_behaviors::TEAMS[self.0]
    }

    /// The team's directory name.
    pub fn name(self) -> &'static str {
        self.program().name
    }

    /// A new brain for robot `setup.robot` of the world (its team's program in its initial state).
    pub fn brain(self, setup: &BrainSetup) -> Result<Box<dyn Brain>, String> {
        Ok(Box::new(InterfaceBrain::new((self.program().new)(), setup)?))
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

/// `--vision`: the simulator's camera model (`simulated`), or camera images rendered from the
/// world and run through the vision pipeline (`pixels`, [`PixelVision`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VisionMode {
    #[default]
    Simulated,
    Pixels,
}

impl VisionMode {
    pub fn parse(text: &str) -> Result<VisionMode, String> {
        match text {
            "simulated" => Ok(VisionMode::Simulated),
            "pixels" => Ok(VisionMode::Pixels),
            _ => Err(format!("unknown vision mode `{text}`; use `simulated` or `pixels`")),
        }
    }

    /// The percept source of this mode for a match with `seed` (the pixels' noise and lighting
    /// derive from it).
    pub fn source(self, seed: u64) -> Box<dyn Vision + Send> {
        match self {
            VisionMode::Simulated => Box::new(CameraModel),
            VisionMode::Pixels => Box::new(PixelVision::new(seed)),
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
