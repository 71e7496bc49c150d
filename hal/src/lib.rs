//! nbh hardware abstraction: everything between the generated behavior code and the robot.
//!
//! - [`dxl`]: Dynamixel Protocol 1.0/2.0 codecs, control tables, the bus master over a
//!   [`dxl::Transport`], and a servo-chain emulator with fault injection.
//! - [`body`]: the robot model, attitude estimation, the kinematic interface, the
//!   omnidirectional gait engine and the motions (kick, get-up, goalie).
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod body;
pub mod dxl;
