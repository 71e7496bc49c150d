//! Team communication: the authenticated team message ([`message`]) and the receiver that
//! checks it ([`receiver`]). The same bytes go over UDP on a robot (port [`team_port`]) and
//! through the simulator's in-memory network.
//!
//! Guarantees: see [`message`] (layout, tag, a decoder that never panics) and [`receiver`]
//! (replay window, staleness, a counter per drop reason, bounded work per datagram).

pub mod message;
pub mod receiver;

pub use message::{
    KeyError, MAX_DATAGRAM, MAX_PLAYER, MESSAGE_SIZE, MIN_SECRET, Reject, TeamKey, TeamMessage, team_port,
};
pub use receiver::{Accepted, Counts, REPLAY_WINDOW, Receiver, initial_sequence};
