//! The team message: what a robot tells its teammates, in a compact versioned layout with an
//! HMAC-SHA256 tag over a team key. Its fields are those of the league's `robocup_extension`
//! team message that the tactics use (pose with covariance, ball with velocity and confidence,
//! role, ball-control claim and utility, time to ball, fallen).
//!
//! Version 1 layout, [`MESSAGE_SIZE`] = 120 bytes, little-endian, unpadded:
//!
//! ```text
//! 0   "NBTM"       magic
//! 4   u8  version  1
//! 5   u8  team     GameController team number of the sender
//! 6   u8  player   1 ..= 20
//! 7   u8  role     0 striker, 1 defender, 2 goalie
//! 8   u8  flags    bit 0 fallen, bit 1 claims the ball; the other bits 0
//! 9   3 × u8       0 (reserved)
//! 12  u32 sequence one more for every message the sender sends (per sender, wraps)
//! 16  u32 time     the sender's clock when it sent, ms (wraps)
//! 20  f32 × 3      pose x, y (m), θ (rad), team frame (own goal at −x)
//! 32  f32 × 6      pose covariance, upper triangle: xx, xy, xθ, yy, yθ, θθ (m², m·rad, rad²)
//! 56  f32          pose confidence 0 … 1
//! 60  f32 × 2      ball x, y (m), team frame
//! 68  f32 × 2      ball velocity x, y (m/s), team frame
//! 76  f32          ball confidence 0 … 1 (0: not seen)
//! 80  f32          time to reach the ball, s
//! 84  f32          utility of the robot's ball-control claim (higher plays the ball)
//! 88  [u8; 32]     HMAC-SHA256 of bytes 0..88 under the team key, full length
//! ```
//!
//! The tag is the full 32 bytes: the message stays far below the 512-byte limit, and a full tag
//! needs no argument about how much truncation costs. Keys: [`TeamKey::derive`] turns one
//! configured secret into a distinct key per team number.
//!
//! Guarantees: `decode(encode(m)) == m` for every message with finite numbers; [`TeamMessage::decode`]
//! never panics, checks the cheap things (length, magic, version, team) before the tag, compares
//! the tag in constant time, and names what it rejects ([`Reject`]). No allocation.

use std::fmt;

use hmac::{Hmac, Mac};
use sha2::Sha256;

/// Size of a version-1 team message, bytes.
pub const MESSAGE_SIZE: usize = 120;
/// The largest datagram a team message may be (the league's limit); larger ones are dropped
/// unread.
pub const MAX_DATAGRAM: usize = 512;
/// The highest player number a message may carry (the HSL GameController's `MAX_NUM_PLAYERS`).
pub const MAX_PLAYER: u8 = 20;
/// The version this codec writes and reads.
pub const VERSION: u8 = 1;
/// The shortest secret a team key may be made from, bytes.
pub const MIN_SECRET: usize = 16;

const MAGIC: [u8; 4] = *b"NBTM";
/// Bytes covered by the tag.
const SIGNED: usize = 88;
const TAG: usize = 32;

/// UDP port of team `team`'s messages (10000 + team number).
pub fn team_port(team: u8) -> u16 {
    10_000 + u16::from(team)
}

/// A prepared HMAC-SHA256 key (cloned per message: no allocation, no key schedule per call).
#[derive(Clone)]
pub struct TeamKey {
    mac: Hmac<Sha256>,
}

impl fmt::Debug for TeamKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("TeamKey(..)")
    }
}

/// Why a secret cannot make a team key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyError {
    pub len: usize,
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the team key has {} bytes; it needs at least {MIN_SECRET} (put a longer secret in the robot's config, the same on every robot of the team)",
            self.len
        )
    }
}

impl std::error::Error for KeyError {}

impl TeamKey {
    /// The key of team `team` from the shared `secret`: HMAC-SHA256(secret, "nbh team key" ‖ team),
    /// so a robot of one team cannot sign another team's messages with its own key.
    pub fn derive(secret: &[u8], team: u8) -> Result<TeamKey, KeyError> {
        if secret.len() < MIN_SECRET {
            return Err(KeyError { len: secret.len() });
        }
        let mut kdf = Hmac::<Sha256>::new_from_slice(secret).expect("HMAC takes keys of any length");
        kdf.update(b"nbh team key");
        kdf.update(&[team]);
        let key = kdf.finalize().into_bytes();
        Ok(TeamKey { mac: Hmac::new_from_slice(&key).expect("HMAC takes keys of any length") })
    }

    fn tag(&self, signed: &[u8]) -> [u8; TAG] {
        let mut mac = self.mac.clone();
        mac.update(signed);
        mac.finalize().into_bytes().into()
    }

    fn verify(&self, signed: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.mac.clone();
        mac.update(signed);
        mac.verify_slice(tag).is_ok()
    }
}

/// One robot's report to its teammates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TeamMessage {
    pub team: u8,
    pub player: u8,
    pub sequence: u32,
    /// The sender's clock, ms.
    pub time_ms: u32,
    /// 0 striker, 1 defender, 2 goalie.
    pub role: u8,
    pub fallen: bool,
    /// The sender claims the ball (it will play it).
    pub claim: bool,
    pub pose: [f32; 3],
    /// Upper triangle of the pose covariance: xx, xy, xθ, yy, yθ, θθ.
    pub pose_cov: [f32; 6],
    pub pose_conf: f32,
    pub ball: [f32; 2],
    pub ball_velocity: [f32; 2],
    pub ball_conf: f32,
    pub time_to_ball: f32,
    pub utility: f32,
}

/// Why a datagram is not an acceptable team message (each kind is counted by the receiver).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Larger than [`MAX_DATAGRAM`].
    Oversized { len: usize },
    /// Not a team message of this layout: wrong length, magic, reserved bits, player, role or a
    /// non-finite number.
    Malformed { what: &'static str },
    /// Another version of the format.
    Version { got: u8 },
    /// From another team.
    WrongTeam { got: u8 },
    /// The tag does not match: forged, corrupted or signed with another key.
    Unauthenticated,
    /// A sequence number already accepted, or older than the replay window.
    Replayed { player: u8, sequence: u32 },
    /// Older than the receiver's limit.
    Stale { player: u8, age_ms: u32 },
    /// The robot's own message (a broadcast comes back to its sender).
    Own,
}

impl fmt::Display for Reject {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reject::Oversized { len } => {
                write!(f, "team message of {len} bytes exceeds the limit of {MAX_DATAGRAM}: dropped unread")
            }
            Reject::Malformed { what } => write!(f, "not a team message: {what}"),
            Reject::Version { got } => write!(
                f,
                "team message version {got}, this robot reads version {VERSION} (run the same nbh on every robot)"
            ),
            Reject::WrongTeam { got } => write!(f, "team message from team {got}, not ours"),
            Reject::Unauthenticated => {
                write!(f, "team message with a wrong tag (forged, corrupted, or the robots' team keys differ)")
            }
            Reject::Replayed { player, sequence } => {
                write!(f, "team message {sequence} of player {player} was accepted before or is too old (replayed)")
            }
            Reject::Stale { player, age_ms } => write!(f, "team message of player {player} is {age_ms} ms old (stale)"),
            Reject::Own => f.write_str("the robot's own team message"),
        }
    }
}

impl std::error::Error for Reject {}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

impl TeamMessage {
    /// The payload's numbers in wire order.
    fn numbers(&self) -> [f32; 17] {
        let (p, c) = (self.pose, self.pose_cov);
        [
            p[0],
            p[1],
            p[2],
            c[0],
            c[1],
            c[2],
            c[3],
            c[4],
            c[5],
            self.pose_conf,
            self.ball[0],
            self.ball[1],
            self.ball_velocity[0],
            self.ball_velocity[1],
            self.ball_conf,
            self.time_to_ball,
            self.utility,
        ]
    }

    /// The wire bytes, signed with `key`.
    pub fn encode(&self, key: &TeamKey) -> [u8; MESSAGE_SIZE] {
        let mut out = [0u8; MESSAGE_SIZE];
        out[0..4].copy_from_slice(&MAGIC);
        out[4..9].copy_from_slice(&[
            VERSION,
            self.team,
            self.player,
            self.role,
            u8::from(self.fallen) | u8::from(self.claim) << 1,
        ]);
        out[12..16].copy_from_slice(&self.sequence.to_le_bytes());
        out[16..20].copy_from_slice(&self.time_ms.to_le_bytes());
        for (k, v) in self.numbers().iter().enumerate() {
            out[20 + 4 * k..24 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        let tag = key.tag(&out[..SIGNED]);
        out[SIGNED..].copy_from_slice(&tag);
        out
    }

    /// The team and player a datagram claims to be from, without checking it: the cheap first
    /// look of a receiver (length, magic, version, team) before the tag is computed.
    pub fn peek(bytes: &[u8]) -> Result<(u8, u8), Reject> {
        if bytes.len() > MAX_DATAGRAM {
            return Err(Reject::Oversized { len: bytes.len() });
        }
        if bytes.len() < 8 || bytes[0..4] != MAGIC {
            return Err(Reject::Malformed { what: "no `NBTM` magic" });
        }
        if bytes[4] != VERSION {
            return Err(Reject::Version { got: bytes[4] });
        }
        if bytes.len() != MESSAGE_SIZE {
            return Err(Reject::Malformed { what: "wrong length for version 1 (120 bytes)" });
        }
        Ok((bytes[5], bytes[6]))
    }

    /// Parses and authenticates a datagram of team `team` under `key`.
    pub fn decode(bytes: &[u8], team: u8, key: &TeamKey) -> Result<TeamMessage, Reject> {
        let (got_team, player) = Self::peek(bytes)?;
        if got_team != team {
            return Err(Reject::WrongTeam { got: got_team });
        }
        if !key.verify(&bytes[..SIGNED], &bytes[SIGNED..]) {
            return Err(Reject::Unauthenticated);
        }
        // Authenticated from here on: what fails now is a teammate's bug, not an attacker.
        if !(1..=MAX_PLAYER).contains(&player) {
            return Err(Reject::Malformed { what: "player number outside 1..=20" });
        }
        let role = bytes[7];
        if role > 2 {
            return Err(Reject::Malformed { what: "role outside 0..=2" });
        }
        let flags = bytes[8];
        if flags & !0b11 != 0 || bytes[9..12] != [0, 0, 0] {
            return Err(Reject::Malformed { what: "reserved bits set" });
        }
        let mut v = [0f32; 17];
        for (k, slot) in v.iter_mut().enumerate() {
            *slot = f32_at(bytes, 20 + 4 * k);
            if !slot.is_finite() {
                return Err(Reject::Malformed { what: "a number is not finite" });
            }
        }
        let word = |at: usize| u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
        Ok(TeamMessage {
            team,
            player,
            sequence: word(12),
            time_ms: word(16),
            role,
            fallen: flags & 1 != 0,
            claim: flags & 2 != 0,
            pose: [v[0], v[1], v[2]],
            pose_cov: [v[3], v[4], v[5], v[6], v[7], v[8]],
            pose_conf: v[9],
            ball: [v[10], v[11]],
            ball_velocity: [v[12], v[13]],
            ball_conf: v[14],
            time_to_ball: v[15],
            utility: v[16],
        })
    }
}
