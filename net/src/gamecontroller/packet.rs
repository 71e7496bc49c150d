//! The RoboCup Humanoid Soccer League GameController messages (GameController v6, 2026):
//! the control message `"RGme"` version 19 (198 bytes, GC → robots, UDP 3838, 2 Hz) and the
//! status message `"RGrt"` version 4 (32 bytes, robot → GC, UDP 3939). Little-endian, unpadded.
//!
//! Control message layout (offsets in bytes): 0 header, 4 version, 5 packetNumber,
//! 6 playersPerTeam, 7 competitionType, 8 stopped, 9 gamePhase, 10 state, 11 setPlay,
//! 12 firstHalf, 13 kickingTeam, 14 secsRemaining (i16), 16 secondaryTime (i16), 18 and 108 the
//! two teams. A team (90 bytes): 0 teamNumber, 1 fieldPlayerColour, 2 goalkeeperColour,
//! 3 goalkeeper, 4 score, 5 penaltyShot, 6 singleShots (u16), 8 messageBudget (u16), 10 twenty
//! robots of 4 bytes (penalty, secsTillUnpenalised, warnings, cautions).
//!
//! Guarantees: `decode(encode(p)) == p` for every packet; `encode(decode(b)) == b` for every
//! accepted byte string; [`Packet::decode`] never panics, reads no byte out of bounds and rejects
//! a wrong length, header, version, state or boolean with a [`PacketError`] that says which.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::GameState;

/// Size of a control message, bytes.
pub const PACKET_SIZE: usize = 198;
/// Size of a status (return) message, bytes.
pub const STATUS_SIZE: usize = 32;
/// Robot records per team (`MAX_NUM_PLAYERS`).
pub const PLAYERS: usize = 20;
/// Control message version.
pub const VERSION: u8 = 19;
/// Status message version.
pub const STATUS_VERSION: u8 = 4;
/// `kickingTeam` when no team kicks.
pub const KICKING_TEAM_NONE: u8 = 255;

const HEADER: [u8; 4] = *b"RGme";
const STATUS_HEADER: [u8; 4] = *b"RGrt";
const TEAM_SIZE: usize = 10 + 4 * PLAYERS;

/// One robot's record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RobotInfo {
    /// Penalty code (0 none; 1–11 HSL penalties, e.g. 5 pick-up, 7 leaving the field).
    pub penalty: u8,
    pub secs_till_unpenalised: u8,
    pub warnings: u8,
    pub cautions: u8,
}

/// One team's record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TeamInfo {
    pub team_number: u8,
    pub field_player_colour: u8,
    pub goalkeeper_colour: u8,
    /// Player number of the goalkeeper (0: none).
    pub goalkeeper: u8,
    pub score: u8,
    pub penalty_shot: u8,
    pub single_shots: u16,
    pub message_budget: u16,
    pub players: [RobotInfo; PLAYERS],
}

/// A control message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Packet {
    pub packet_number: u8,
    pub players_per_team: u8,
    /// 0 small, 1 middle, 2 large.
    pub competition_type: u8,
    pub stopped: bool,
    /// 0 normal, 1 penalty shoot-out, 2 extra time, 3 timeout.
    pub game_phase: u8,
    pub state: GameState,
    /// 0 none … 6 corner kick.
    pub set_play: u8,
    pub first_half: bool,
    /// Team number of the kicking team, or [`KICKING_TEAM_NONE`].
    pub kicking_team: u8,
    pub secs_remaining: i16,
    pub secondary_time: i16,
    pub teams: [TeamInfo; 2],
}

/// A status message from a robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StatusMessage {
    pub player_num: u8,
    pub team_num: u8,
    pub fallen: bool,
    /// x, y in mm (field centre, +x towards the goal the team attacks), θ in rad.
    pub pose: [f32; 3],
    /// Seconds since the ball was seen, −1 if never.
    pub ball_age: f32,
    /// Ball position relative to the robot, mm.
    pub ball: [f32; 2],
}

/// Why bytes are not a valid message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PacketError {
    /// The message has `got` bytes, not `expected`.
    Length { expected: usize, got: usize },
    /// The first four bytes are not the expected magic.
    Header { expected: [u8; 4], got: [u8; 4] },
    /// An unsupported version.
    Version { expected: u16, got: u16 },
    /// A field holds a value outside its range.
    Value { field: &'static str, offset: usize, value: u8 },
}

impl fmt::Display for PacketError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PacketError::Length { expected, got } => {
                write!(
                    f,
                    "GameController message has {got} bytes, expected {expected} (truncated or another protocol version)"
                )
            }
            PacketError::Header { expected, got } => write!(
                f,
                "GameController message starts with {:?}, expected {:?} (not a GameController message)",
                String::from_utf8_lossy(got),
                String::from_utf8_lossy(expected)
            ),
            PacketError::Version { expected, got } => {
                write!(
                    f,
                    "GameController message version {got}, expected {expected} (update the GameController or nbh)"
                )
            }
            PacketError::Value { field, offset, value } => {
                write!(
                    f,
                    "GameController message field `{field}` at byte {offset} holds {value}, which is out of range"
                )
            }
        }
    }
}

impl std::error::Error for PacketError {}

/// A little-endian reader over a slice whose length was checked before.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn u8(&mut self) -> u8 {
        let v = self.bytes.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        v
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn bool(&mut self, field: &'static str) -> Result<bool, PacketError> {
        let offset = self.at;
        match self.u8() {
            0 => Ok(false),
            1 => Ok(true),
            value => Err(PacketError::Value { field, offset, value }),
        }
    }
}

fn check_frame(bytes: &[u8], size: usize, header: [u8; 4], version: u8) -> Result<(), PacketError> {
    if bytes.len() != size {
        return Err(PacketError::Length { expected: size, got: bytes.len() });
    }
    let got = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if got != header {
        return Err(PacketError::Header { expected: header, got });
    }
    if bytes[4] != version {
        return Err(PacketError::Version { expected: version.into(), got: bytes[4].into() });
    }
    Ok(())
}

impl Packet {
    /// The wire bytes.
    pub fn encode(&self) -> [u8; PACKET_SIZE] {
        let mut out = [0u8; PACKET_SIZE];
        out[0..4].copy_from_slice(&HEADER);
        out[4] = VERSION;
        out[5] = self.packet_number;
        out[6] = self.players_per_team;
        out[7] = self.competition_type;
        out[8] = u8::from(self.stopped);
        out[9] = self.game_phase;
        out[10] = self.state as u8;
        out[11] = self.set_play;
        out[12] = u8::from(self.first_half);
        out[13] = self.kicking_team;
        out[14..16].copy_from_slice(&self.secs_remaining.to_le_bytes());
        out[16..18].copy_from_slice(&self.secondary_time.to_le_bytes());
        for (t, team) in self.teams.iter().enumerate() {
            let o = 18 + t * TEAM_SIZE;
            let w = &mut out[o..o + TEAM_SIZE];
            w[..6].copy_from_slice(&[
                team.team_number,
                team.field_player_colour,
                team.goalkeeper_colour,
                team.goalkeeper,
                team.score,
                team.penalty_shot,
            ]);
            w[6..8].copy_from_slice(&team.single_shots.to_le_bytes());
            w[8..10].copy_from_slice(&team.message_budget.to_le_bytes());
            for (i, r) in team.players.iter().enumerate() {
                w[10 + 4 * i..14 + 4 * i].copy_from_slice(&[
                    r.penalty,
                    r.secs_till_unpenalised,
                    r.warnings,
                    r.cautions,
                ]);
            }
        }
        out
    }

    /// Parses wire bytes (exactly [`PACKET_SIZE`] of them).
    pub fn decode(bytes: &[u8]) -> Result<Packet, PacketError> {
        check_frame(bytes, PACKET_SIZE, HEADER, VERSION)?;
        let mut r = Reader { bytes, at: 5 };
        let packet_number = r.u8();
        let players_per_team = r.u8();
        let competition_type = r.u8();
        let stopped = r.bool("stopped")?;
        let game_phase = r.u8();
        let state_offset = r.at;
        let code = r.u8();
        let state = GameState::from_code(code).ok_or(PacketError::Value {
            field: "state",
            offset: state_offset,
            value: code,
        })?;
        let set_play = r.u8();
        let first_half = r.bool("firstHalf")?;
        let kicking_team = r.u8();
        let secs_remaining = r.u16() as i16;
        let secondary_time = r.u16() as i16;
        let mut teams = [TeamInfo::default(); 2];
        for team in &mut teams {
            team.team_number = r.u8();
            team.field_player_colour = r.u8();
            team.goalkeeper_colour = r.u8();
            team.goalkeeper = r.u8();
            team.score = r.u8();
            team.penalty_shot = r.u8();
            team.single_shots = r.u16();
            team.message_budget = r.u16();
            for p in &mut team.players {
                *p = RobotInfo { penalty: r.u8(), secs_till_unpenalised: r.u8(), warnings: r.u8(), cautions: r.u8() };
            }
        }
        Ok(Packet {
            packet_number,
            players_per_team,
            competition_type,
            stopped,
            game_phase,
            state,
            set_play,
            first_half,
            kicking_team,
            secs_remaining,
            secondary_time,
            teams,
        })
    }
}

impl StatusMessage {
    /// The wire bytes.
    pub fn encode(&self) -> [u8; STATUS_SIZE] {
        let mut out = [0u8; STATUS_SIZE];
        out[0..4].copy_from_slice(&STATUS_HEADER);
        out[4] = STATUS_VERSION;
        out[5] = self.player_num;
        out[6] = self.team_num;
        out[7] = u8::from(self.fallen);
        let floats = [self.pose[0], self.pose[1], self.pose[2], self.ball_age, self.ball[0], self.ball[1]];
        for (i, v) in floats.iter().enumerate() {
            out[8 + 4 * i..12 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Parses wire bytes (exactly [`STATUS_SIZE`] of them). Floats are taken as they are (NaN
    /// included: the receiver decides what a NaN pose means).
    pub fn decode(bytes: &[u8]) -> Result<StatusMessage, PacketError> {
        check_frame(bytes, STATUS_SIZE, STATUS_HEADER, STATUS_VERSION)?;
        let mut r = Reader { bytes, at: 5 };
        let player_num = r.u8();
        let team_num = r.u8();
        let fallen = r.bool("fallen")?;
        let pose = [r.f32(), r.f32(), r.f32()];
        let ball_age = r.f32();
        let ball = [r.f32(), r.f32()];
        Ok(StatusMessage { player_num, team_num, fallen, pose, ball_age, ball })
    }
}
