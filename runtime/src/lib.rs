//! The fixed-step runtime of nbh: what generated layer code calls, and the drivers around it.
//!
//! Per layer step, generated code uses [`arbitration`] (activation clamping, inhibition,
//! blending, discrete arbitration), [`timers`], [`prev`], [`aggregate`] and [`guard`]; none of
//! them allocates. A generated robot implements [`program::Program`]; [`clock`] runs it on a
//! virtual clock (simulation, tests) or against the wall clock; [`trace`] records and exports what
//! happened (MCAP, CSV) and [`plot`] draws it (SVG, PNG), like the paper's Fig. 5; every file
//! they write goes through [`output::AtomicFile`], so it appears whole or not at all. [`ports`]
//! describes which hardware ports a program uses and how often; [`robot`] is the robot interface
//! every soccer program is written against (`behaviors/lib/robot.nbh`).
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod aggregate;
pub mod arbitration;
pub mod builtins;
pub mod clock;
pub mod demo;
pub mod guard;
pub mod monitor;
pub mod output;
pub mod plot;
pub mod ports;
pub mod prev;
pub mod program;
pub mod robot;
pub mod timers;
pub mod trace;
pub mod value;

pub use value::{Pose2, Vec2, Vec3};
