//! Game control: the GameController state machine the world runs ([`Game`]) and the wire format
//! a real GameController speaks ([`Packet`], [`StatusMessage`]), so simulated robots read the same
//! bytes as on the field. The wire formats live in `nbh-net` (robots use the same codec); they
//! are re-exported here under their old paths.
//!
//! Guarantees: see [`state`] (transition order, who may move when), [`controller`] (the
//! headless GameController's referee commands and packets), and `nbh_net::gamecontroller`
//! (the HSL v19 and HL v12 byte layouts, decoders that never panic).

pub mod controller;
pub mod state;

pub use nbh_net::gamecontroller::{hl12, packet};

pub use controller::{Command, Controller};
pub use hl12::{HlPacket, HlReturn};
pub use packet::{PACKET_SIZE, PLAYERS, Packet, PacketError, RobotInfo, STATUS_SIZE, StatusMessage, TeamInfo};
pub use state::{Game, GameState, Team, Transition};
