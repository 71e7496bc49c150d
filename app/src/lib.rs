//! Library parts of the `nbh` application, shared by its binaries and tests.

pub mod cli;
pub mod game;
pub mod monitor;
pub mod replay;
pub mod teams;
