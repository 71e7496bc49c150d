//! The servo emulator: a chain of N servos (models and IDs configurable) with their control
//! tables, EEPROM/RAM rules, a physical model and fault injection, and optionally the attitude
//! sensor board ([`imu_board`]).
//!
//! - [`Chain`]: the pure state machine (bytes in at a logical time, replies out with times).
//! - [`EmulatedLink`]: a deterministic [`crate::dxl::transport::Transport`] at logical time
//!   (what the simulator and most tests use).
//! - [`serve()`] / [`PtyEmulator`]: the same chain in real time on any transport or on a pty.
//! - [`FaultConfig`]: dropped replies, corrupted bytes, silent servos, raised error bits, a
//!   stale sensor board.
//! - [`ImuBoard`]: the sensor board, on the table code the bus master decodes with.

pub mod chain;
pub mod faults;
pub mod imu_board;
pub mod link;
pub mod serve;
pub mod servo;

pub use chain::{Chain, ChainConfig, ChainStats, Reply, ServoSpec};
pub use faults::FaultConfig;
pub use imu_board::{ImuBoard, ImuBoardConfig};
pub use link::{EmulatedLink, LinkStats};
pub use serve::{PtyEmulator, serve};
pub use servo::Servo;
