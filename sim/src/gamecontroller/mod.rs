//! Game control: the GameController state machine the world runs ([`Game`]) and the wire format
//! a real GameController speaks ([`Packet`], [`StatusMessage`]), so simulated robots read the same
//! bytes as on the field.
//!
//! Guarantees: see [`state`] (transition order, who may move when), [`packet`] (the HSL v19
//! byte layout, a decoder that never panics) and [`hl12`] (the legacy HL v12 messages, likewise).

pub mod hl12;
pub mod packet;
pub mod state;

pub use hl12::{HlPacket, HlReturn};
pub use packet::{PACKET_SIZE, PLAYERS, Packet, PacketError, RobotInfo, STATUS_SIZE, StatusMessage, TeamInfo};
pub use state::{Game, GameState, Team, Transition};
