//! nbh's wire formats and sockets, shared by the robots and the simulator, so both run one codec.
//!
//! - [`gamecontroller`]: the GameController's control and status messages (HSL v19, HL v12).
//! - [`team`]: the team message with its HMAC-SHA256 tag, and the receiver that checks it.
//! - [`udp`]: a non-blocking UDP endpoint that reads at most a given number of datagrams per
//!   call, so a flood cannot stretch a control loop's tick.
//!
//! See docs/network.md for the layouts, the ports and the guarantees.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod gamecontroller;
pub mod team;
pub mod udp;
