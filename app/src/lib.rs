//! Library parts of the `nbh` application, shared by its binaries and tests.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod cli;
pub mod game;
pub mod monitor;
pub mod replay;
pub mod teams;
