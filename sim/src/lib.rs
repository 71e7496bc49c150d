//! nbh's deterministic 2D soccer simulator: the world a match is played in.
//!
//! - [`config`]: every parameter, TOML, documented defaults and the field presets
//!   ([`SimConfig::kid_size`], the paper's 6 m × 4 m field; [`SimConfig::hl9x6`]).
//! - [`field`]: field geometry and line judgements.
//! - [`world`]: [`World`], stepped once per base period with one [`RobotCommand`] per robot.
//! - [`sensors`]: [`Percepts`] of the three cameras and the [`ImuReading`].
//! - [`gamecontroller`]: the GameController state machine and its wire packets.
//! - [`network`]: the team WLAN, [`SimNetwork`].
//! - [`rng`]: the seeded generator every random draw comes from.
//!
//! See docs/sim.md for the model, the parameters and the guarantees.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod config;
mod defaults;
pub mod field;
pub mod gamecontroller;
pub mod network;
pub mod rng;
pub mod sensors;
pub mod world;

pub use config::{ConfigError, FieldPreset, SimConfig};
pub use gamecontroller::{Game, GameState, Packet, StatusMessage, Team};
pub use network::SimNetwork;
pub use sensors::{ImuReading, Percept, Percepts};
pub use world::{
    Activity, BallState, Dive, Event, Events, Kick, MAX_ROBOTS, RobotCommand, RobotState, STALL_REPORT_SECONDS,
    Snapshot, World, WorldError,
};
