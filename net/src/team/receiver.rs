//! The receiving end of the team messages of one robot: authentication, a replay window per
//! sender, staleness, and a counter for every reason a datagram is dropped.
//!
//! Staleness without synchronized clocks: for each sender the receiver keeps the smallest
//! `local clock − sender clock` seen on an authenticated message (the clock offset plus the
//! fastest delivery). A message's age is how much later than that it arrived; a message older
//! than `max_age_ms` is stale. Clocks are u32 milliseconds that may wrap; differences are taken
//! modulo 2³² (delays must stay below 24 days).
//!
//! Replay: per sender, the highest sequence number accepted and a 64-message window below it
//! (as IPsec and DTLS do): a number seen before or below the window is replayed. A sender must
//! therefore never reuse sequence numbers under one key, also across restarts (see
//! [`initial_sequence`]).
//!
//! Guarantees: [`Receiver::accept`] does bounded work (no loop over unbounded data, no
//! allocation), never panics, changes a sender's window and offset only for authenticated,
//! well-formed, fresh messages, and counts every datagram in exactly one [`Counts`] field.

use std::time::{SystemTime, UNIX_EPOCH};

use super::message::{MAX_PLAYER, Reject, TeamKey, TeamMessage};

/// Sequence numbers a sender may be behind its newest and still be accepted (reordering).
pub const REPLAY_WINDOW: u32 = 64;

/// What the receiver did with the datagrams it was given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub accepted: u64,
    pub oversized: u64,
    pub malformed: u64,
    pub version: u64,
    pub wrong_team: u64,
    pub unauthenticated: u64,
    pub replayed: u64,
    pub stale: u64,
    pub own: u64,
}

impl Counts {
    /// Datagrams dropped, for any reason.
    pub fn dropped(&self) -> u64 {
        self.oversized
            + self.malformed
            + self.version
            + self.wrong_team
            + self.unauthenticated
            + self.replayed
            + self.stale
            + self.own
    }

    fn count(&mut self, reject: &Reject) {
        *match reject {
            Reject::Oversized { .. } => &mut self.oversized,
            Reject::Malformed { .. } => &mut self.malformed,
            Reject::Version { .. } => &mut self.version,
            Reject::WrongTeam { .. } => &mut self.wrong_team,
            Reject::Unauthenticated => &mut self.unauthenticated,
            Reject::Replayed { .. } => &mut self.replayed,
            Reject::Stale { .. } => &mut self.stale,
            Reject::Own => &mut self.own,
        } += 1;
    }
}

/// One sender's replay window and clock offset.
#[derive(Clone, Copy, Debug, Default)]
struct Sender {
    seen: bool,
    highest: u32,
    /// Bit k: `highest − k` was accepted.
    window: u64,
    /// The smallest `local − sender` clock difference seen, ms (mod 2³²).
    offset: u32,
}

impl Sender {
    fn replayed(&self, sequence: u32) -> bool {
        if !self.seen {
            return false;
        }
        let ahead = sequence.wrapping_sub(self.highest) as i32;
        if ahead > 0 {
            return false;
        }
        let back = ahead.unsigned_abs();
        back >= REPLAY_WINDOW || self.window & (1 << back) != 0
    }

    /// How much later than the fastest delivery so far the message arrived, ms (0 for the first,
    /// or for one that arrived faster).
    fn age(&self, now_ms: u32, sent_ms: u32) -> u32 {
        if !self.seen {
            return 0;
        }
        let late = now_ms.wrapping_sub(sent_ms).wrapping_sub(self.offset) as i32;
        late.max(0) as u32
    }

    fn commit(&mut self, sequence: u32, now_ms: u32, sent_ms: u32) {
        let difference = now_ms.wrapping_sub(sent_ms);
        if !self.seen {
            *self = Sender { seen: true, highest: sequence, window: 1, offset: difference };
            return;
        }
        if (difference.wrapping_sub(self.offset) as i32) < 0 {
            self.offset = difference;
        }
        let ahead = sequence.wrapping_sub(self.highest) as i32;
        if ahead > 0 {
            let shift = ahead as u32;
            self.window = if shift >= 64 { 0 } else { self.window << shift };
            self.window |= 1;
            self.highest = sequence;
        } else {
            self.window |= 1 << ahead.unsigned_abs();
        }
    }
}

/// An accepted message and its age (ms later than the sender's fastest delivery).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accepted {
    pub message: TeamMessage,
    pub age_ms: u32,
}

/// The team-message receiver of robot `player` of team `team`.
#[derive(Clone, Debug)]
pub struct Receiver {
    team: u8,
    player: u8,
    key: TeamKey,
    max_age_ms: u32,
    senders: [Sender; MAX_PLAYER as usize],
    counts: Counts,
}

impl Receiver {
    /// Drops messages older than `max_age_ms` (relative to the sender's fastest delivery).
    pub fn new(team: u8, player: u8, key: TeamKey, max_age_ms: u32) -> Receiver {
        Receiver {
            team,
            player,
            key,
            max_age_ms,
            senders: [Sender::default(); MAX_PLAYER as usize],
            counts: Counts::default(),
        }
    }

    /// Checks one datagram that arrived at local time `now_ms`; counts what it was.
    pub fn accept(&mut self, bytes: &[u8], now_ms: u32) -> Result<Accepted, Reject> {
        let result = self.check(bytes, now_ms);
        match &result {
            Ok(_) => self.counts.accepted += 1,
            Err(reject) => self.counts.count(reject),
        }
        result
    }

    fn check(&mut self, bytes: &[u8], now_ms: u32) -> Result<Accepted, Reject> {
        let message = TeamMessage::decode(bytes, self.team, &self.key)?;
        if message.player == self.player {
            return Err(Reject::Own);
        }
        let sender = &mut self.senders[usize::from(message.player - 1)];
        if sender.replayed(message.sequence) {
            return Err(Reject::Replayed { player: message.player, sequence: message.sequence });
        }
        let age_ms = sender.age(now_ms, message.time_ms);
        if age_ms > self.max_age_ms {
            return Err(Reject::Stale { player: message.player, age_ms });
        }
        sender.commit(message.sequence, now_ms, message.time_ms);
        Ok(Accepted { message, age_ms })
    }

    /// The key messages of this team are signed with (a sender signs with the same key).
    pub fn key(&self) -> &TeamKey {
        &self.key
    }

    /// What was accepted and dropped so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }
}

/// The first sequence number of a robot that starts now: the UNIX time in 10 ms units (mod 2³²),
/// so a robot that restarts continues above every number it sent before (it sends fewer than
/// 100 messages a second). The simulator starts at 0 instead (logical time).
pub fn initial_sequence(now: SystemTime) -> u32 {
    let since = now.duration_since(UNIX_EPOCH).unwrap_or_default();
    (since.as_millis() / 10) as u32
}
