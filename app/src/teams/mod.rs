//! The teams that can play in the simulator, and the simulated hardware their programs run on.
//!
//! Each team is a `.nbh` program written against the robot interface (`behaviors/lib/robot.nbh`),
//! compiled by `nbh-behaviors`, which lists them in `nbh_behaviors::TEAMS`, or loaded from a path
//! and run by the interpreter ([`TeamName::load`]); a [`Brain`] is one robot's instance of it plus
//! the one adapter from the simulator to the interface ([`InterfaceBrain`]), the same for both. Guarantees: a brain is a deterministic function of the seed, the world and
//! the packets and messages it received; it never reads a clock.

mod interface;
mod localization;
pub mod pixels;
pub mod ports;
mod servos;

use nbh_runtime::robot::{Lineup, Localization, RobotProgram, Task, TeamConfig};
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_sim::{Packet, Percepts, RobotCommand, SimNetwork, World};

pub use interface::InterfaceBrain;
pub use localization::{BodyState, SelfLocalization, field_landmarks, goal_colour, observations};
/// The team message is `nbh_net`'s, the one codec of robots and the simulator.
pub use nbh_net::team::{MESSAGE_SIZE, TeamMessage};
pub use pixels::PixelVision;
pub use servos::{BusMode, ServoBank, ServoReading};

/// A team that can play: a program directory of `behaviors/programs/` written against the robot
/// interface, compiled (an index into `nbh_behaviors::TEAMS`, so adding a team is adding a
/// directory), or `.nbh` files loaded from a path and run by the interpreter (`nbh_interp`);
/// with the variant its program reads on the `config` port (`nimbro+solo+field`).
#[derive(Clone, Copy)]
pub struct TeamName(TeamSource, Variant);

/// A team's variant: its `config` port, and its name with the suffixes (`nimbro+solo`).
#[derive(Clone, Copy, Default, PartialEq, Eq)]
struct Variant {
    config: TeamConfig,
    /// The name with its suffixes, when there are any (leaked once per parsed name).
    label: Option<&'static str>,
}

/// The suffixes of a team name, each a switch of [`TeamConfig`].
const VARIANTS: [(&str, &str); 3] = [
    ("solo", "the team level off: every player attacks alone"),
    ("field", "no goalkeeper: every robot is a field player (the 2007 final's lineup)"),
    ("dribble", "dribble instead of kicking close to the opponent goal"),
];

impl Variant {
    /// The variant of the suffixes `+solo`, `+field` after a team's name.
    fn parse(name: &str, suffixes: &str) -> Result<Variant, String> {
        let mut config = TeamConfig::default();
        for suffix in suffixes.split('+') {
            match suffix {
                "solo" => config.solo = true,
                "field" => config.lineup = Lineup::Field,
                "dribble" => config.dribble_at_goal = true,
                other => {
                    let known: Vec<String> = VARIANTS.iter().map(|(v, what)| format!("`+{v}` ({what})")).collect();
                    return Err(format!(
                        "unknown variant `+{other}` of team `{name}`; the variants are: {}",
                        known.join(", ")
                    ));
                }
            }
        }
        let label: &'static str = Box::leak(format!("{name}+{suffixes}").into_boxed_str());
        Ok(Variant { config, label: Some(label) })
    }
}

#[derive(Clone, Copy)]
enum TeamSource {
    Compiled(usize),
    /// Loaded once per process and kept for its lifetime (teams are few; brains share the plan).
    Interpreted(&'static InterpretedTeam),
}

/// A team loaded from `.nbh` files, checked and built for the interpreter.
pub struct InterpretedTeam {
    /// The directory's (or first file's) name.
    name: String,
    plan: std::sync::Arc<nbh_interp::Plan>,
}

impl PartialEq for TeamName {
    fn eq(&self, other: &Self) -> bool {
        self.1.config == other.1.config
            && match (self.0, other.0) {
                (TeamSource::Compiled(a), TeamSource::Compiled(b)) => a == b,
                (TeamSource::Interpreted(a), TeamSource::Interpreted(b)) => std::ptr::eq(a, b),
                _ => false,
            }
    }
}

impl Eq for TeamName {}

impl std::fmt::Debug for TeamName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TeamName({})", self.name())
    }
}

impl TeamName {
    /// Every compiled team, in name order.
    pub fn all() -> impl Iterator<Item = TeamName> {
        (0..nbh_behaviors::TEAMS.len()).map(|i| TeamName(TeamSource::Compiled(i), Variant::default()))
    }

    /// A compiled team by name, with optional variant suffixes (`nimbro+solo+field`).
    pub fn parse(text: &str) -> Result<TeamName, String> {
        let (name, suffixes) = text.split_once('+').unwrap_or((text, ""));
        let team = Self::all().find(|t| t.name() == name).ok_or_else(|| {
            let known: Vec<&str> = Self::all().map(TeamName::name).collect();
            format!("unknown team `{name}`; the teams are: {}", known.join(", "))
        })?;
        if suffixes.is_empty() {
            return Ok(team);
        }
        Ok(TeamName(team.0, Variant::parse(name, suffixes)?))
    }

    /// The variant the team's program reads on its `config` port.
    pub fn config(self) -> TeamConfig {
        self.1.config
    }

    /// The same team asked to do `task` (its program reads it on the `config` port); the name
    /// stays the team's.
    pub fn with_task(self, task: Task) -> TeamName {
        TeamName(self.0, Variant { config: TeamConfig { task, ..self.1.config }, label: self.1.label })
    }

    /// A team from `.nbh` files: checked (errors are the compiler's diagnostics), its program
    /// chosen, built for the interpreter, and written against the robot interface. Also returns
    /// the load (program, files, warnings) for messages.
    pub fn load(
        source: &nbh_interp::Source,
        color: nbh_compiler::diagnostics::Color,
    ) -> Result<(TeamName, nbh_interp::Loaded), nbh_interp::LoadFailure> {
        let loaded = nbh_interp::load(source, color)?;
        loaded.plan.on_interface().map_err(|e| nbh_interp::LoadFailure::Rejected(format!("error: {e}")))?;
        let path = source.paths.first().cloned().unwrap_or_default();
        let stem = if path.is_dir() { path.file_name() } else { path.file_stem() };
        let name = stem.map_or_else(|| loaded.program.clone(), |n| n.to_string_lossy().into_owned());
        let team: &'static InterpretedTeam =
            Box::leak(Box::new(InterpretedTeam { name, plan: std::sync::Arc::clone(&loaded.plan) }));
        Ok((TeamName(TeamSource::Interpreted(team), Variant::default()), loaded))
    }

    /// The team's name: its directory's.
    pub fn name(self) -> &'static str {
        if let Some(label) = self.1.label {
            return label;
        }
        match self.0 {
            TeamSource::Compiled(i) => nbh_behaviors::TEAMS[i].name,
            TeamSource::Interpreted(t) => &t.name,
        }
    }

    /// Whether the team runs in the interpreter.
    pub fn interpreted(self) -> bool {
        matches!(self.0, TeamSource::Interpreted(_))
    }

    /// A new brain for robot `setup.robot` of the world (its team's program in its initial state).
    pub fn brain(self, setup: &BrainSetup) -> Result<Box<dyn Brain>, String> {
        Ok(Box::new(InterfaceBrain::new(self.program()?, setup)?.configured(self.1.config)))
    }

    /// A new instance of the team's program in its initial state (compiled, or interpreted).
    pub fn program(self) -> Result<RobotProgram, String> {
        Ok(match self.0 {
            TeamSource::Compiled(i) => (nbh_behaviors::TEAMS[i].new)(),
            TeamSource::Interpreted(t) => Box::new(nbh_interp::InterfaceProgram::new(std::sync::Arc::clone(&t.plan))?),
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

    /// The robot's newest self-localization (team frame), when its program reads it.
    fn localization(&self) -> Option<Localization> {
        None
    }
}
