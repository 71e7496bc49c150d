//! The RoboCup GameController's wire messages, the one codec robots and the simulator share:
//! the Humanoid Soccer League control message v19 and its 32-byte status (return) message
//! ([`packet`]), and the legacy Humanoid League v12 messages ([`hl12`]). The GameController
//! broadcasts control messages on UDP [`GAMECONTROLLER_DATA_PORT`]; robots send status messages
//! to it on UDP [`GAMECONTROLLER_RETURN_PORT`].
//!
//! Guarantees: every decoder never panics, reads no byte out of bounds and names what it rejects
//! ([`PacketError`]); accepted bytes re-encode exactly and every value round-trips.

use serde::{Deserialize, Serialize};

pub mod hl12;
pub mod packet;

pub use hl12::{HlPacket, HlReturn};
pub use packet::{PACKET_SIZE, PLAYERS, Packet, PacketError, RobotInfo, STATUS_SIZE, StatusMessage, TeamInfo};

/// UDP port the GameController broadcasts its control messages to.
pub const GAMECONTROLLER_DATA_PORT: u16 = 3838;
/// UDP port robots send their status messages to.
pub const GAMECONTROLLER_RETURN_PORT: u16 = 3939;

/// The primary game state, with its wire code (`STATE_*`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum GameState {
    #[default]
    Initial = 0,
    Ready = 1,
    Set = 2,
    Playing = 3,
    Finished = 4,
}

impl GameState {
    /// The state of a wire code, if valid.
    pub fn from_code(code: u8) -> Option<GameState> {
        Some(match code {
            0 => GameState::Initial,
            1 => GameState::Ready,
            2 => GameState::Set,
            3 => GameState::Playing,
            4 => GameState::Finished,
            _ => return None,
        })
    }

    /// Robots may walk (ready: to their positions; playing).
    pub fn may_walk(self) -> bool {
        matches!(self, GameState::Ready | GameState::Playing)
    }

    /// Robots may kick and dive.
    pub fn may_kick(self) -> bool {
        self == GameState::Playing
    }

    /// The state's name in lower case, as the GameController shows it.
    pub fn label(self) -> &'static str {
        match self {
            GameState::Initial => "initial",
            GameState::Ready => "ready",
            GameState::Set => "set",
            GameState::Playing => "playing",
            GameState::Finished => "finished",
        }
    }
}
