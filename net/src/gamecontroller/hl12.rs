//! The legacy RoboCup Humanoid League GameController messages (up to 2024/25, the Java GC and
//! its GC3 fork): control message `"RGme"` version 12 (688 bytes, the version a `u16`) and the
//! return message `"RGrt"` version 2 (8 bytes). Little-endian, unpadded.
//!
//! Control message layout: 0 header, 4 version (u16), 6 packetNumber, 7 playersPerTeam,
//! 8 gameType, 9 state, 10 firstHalf, 11 kickOffTeam, 12 secondaryState, 13 secondaryStateInfo[4],
//! 17 dropInTeam, 18 dropInTime (u16), 20 secsRemaining (u16), 22 secondaryTime (u16), 24 and
//! 356 the two teams. A team (332 bytes): 0 teamNumber, 1 fieldPlayerColour, 2 score,
//! 3 penaltyShot, 4 singleShots (u16), 6 coachSequence, 7 coachMessage[253], 260 the coach and
//! 266 eleven players, each robot 6 bytes (penalty, secsTillUnpenalised, warnings, yellow cards,
//! red cards, goalkeeper flag).
//!
//! Guarantees: as for [`super::packet`]: exact round trips both ways for accepted bytes, and a
//! decoder that never panics and names what it rejects (length, header, version, state,
//! booleans, return message code).

use super::GameState;
use super::packet::{Packet, PacketError};

/// Size of a v12 control message, bytes.
pub const HL_PACKET_SIZE: usize = 688;
/// Size of a v2 return message, bytes.
pub const HL_RETURN_SIZE: usize = 8;
/// Robot records per team.
pub const HL_PLAYERS: usize = 11;
/// Length of the coach message.
pub const COACH_MESSAGE_SIZE: usize = 253;
/// `kickOffTeam` for a dropped ball.
pub const DROPBALL: u8 = 255;
/// HL penalty `HL_PICKUP_OR_INCAPABLE`.
pub const HL_PICKUP_OR_INCAPABLE: u8 = 34;

const HEADER: [u8; 4] = *b"RGme";
const RETURN_HEADER: [u8; 4] = *b"RGrt";
const VERSION: u16 = 12;
const RETURN_VERSION: u8 = 2;
const TEAM_SIZE: usize = 332;

/// One robot's record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HlRobotInfo {
    pub penalty: u8,
    pub secs_till_unpenalised: u8,
    pub warnings: u8,
    pub yellow_cards: u8,
    pub red_cards: u8,
    pub goalkeeper: bool,
}

/// One team's record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HlTeamInfo {
    pub team_number: u8,
    pub field_player_colour: u8,
    pub score: u8,
    pub penalty_shot: u8,
    pub single_shots: u16,
    pub coach_sequence: u8,
    pub coach_message: [u8; COACH_MESSAGE_SIZE],
    pub coach: HlRobotInfo,
    pub players: [HlRobotInfo; HL_PLAYERS],
}

impl Default for HlTeamInfo {
    fn default() -> Self {
        HlTeamInfo {
            team_number: 0,
            field_player_colour: 0,
            score: 0,
            penalty_shot: 0,
            single_shots: 0,
            coach_sequence: 0,
            coach_message: [0; COACH_MESSAGE_SIZE],
            coach: HlRobotInfo::default(),
            players: [HlRobotInfo::default(); HL_PLAYERS],
        }
    }
}

/// A v12 control message.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HlPacket {
    pub packet_number: u8,
    pub players_per_team: u8,
    /// 0 kid, 1 adult, 2 drop-in.
    pub game_type: u8,
    pub state: GameState,
    pub first_half: bool,
    /// Team number of the kicking-off team, or [`DROPBALL`].
    pub kick_off_team: u8,
    /// 0 normal … 9 throw-in.
    pub secondary_state: u8,
    pub secondary_state_info: [u8; 4],
    pub drop_in_team: u8,
    pub drop_in_time: u16,
    pub secs_remaining: u16,
    pub secondary_time: u16,
    pub teams: [HlTeamInfo; 2],
}

/// A v2 return message: 0 manual penalise, 1 manual unpenalise, 2 alive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HlReturn {
    pub team: u8,
    pub player: u8,
    pub message: u8,
}

fn frame(bytes: &[u8], size: usize, header: [u8; 4]) -> Result<(), PacketError> {
    if bytes.len() != size {
        return Err(PacketError::Length { expected: size, got: bytes.len() });
    }
    let got = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if got != header {
        return Err(PacketError::Header { expected: header, got });
    }
    Ok(())
}

fn flag(bytes: &[u8], offset: usize, field: &'static str) -> Result<bool, PacketError> {
    match bytes[offset] {
        0 => Ok(false),
        1 => Ok(true),
        value => Err(PacketError::Value { field, offset, value }),
    }
}

fn le16(bytes: &[u8], offset: usize) -> u16 {
    u16::from_le_bytes([bytes[offset], bytes[offset + 1]])
}

impl HlRobotInfo {
    fn write(&self, w: &mut [u8]) {
        w.copy_from_slice(&[
            self.penalty,
            self.secs_till_unpenalised,
            self.warnings,
            self.yellow_cards,
            self.red_cards,
            u8::from(self.goalkeeper),
        ]);
    }

    fn read(b: &[u8], offset: usize) -> Result<HlRobotInfo, PacketError> {
        Ok(HlRobotInfo {
            penalty: b[offset],
            secs_till_unpenalised: b[offset + 1],
            warnings: b[offset + 2],
            yellow_cards: b[offset + 3],
            red_cards: b[offset + 4],
            goalkeeper: flag(b, offset + 5, "goalKeeper")?,
        })
    }
}

impl HlPacket {
    /// The wire bytes.
    pub fn encode(&self) -> [u8; HL_PACKET_SIZE] {
        let mut out = [0u8; HL_PACKET_SIZE];
        out[0..4].copy_from_slice(&HEADER);
        out[4..6].copy_from_slice(&VERSION.to_le_bytes());
        out[6..13].copy_from_slice(&[
            self.packet_number,
            self.players_per_team,
            self.game_type,
            self.state as u8,
            u8::from(self.first_half),
            self.kick_off_team,
            self.secondary_state,
        ]);
        out[13..17].copy_from_slice(&self.secondary_state_info);
        out[17] = self.drop_in_team;
        out[18..20].copy_from_slice(&self.drop_in_time.to_le_bytes());
        out[20..22].copy_from_slice(&self.secs_remaining.to_le_bytes());
        out[22..24].copy_from_slice(&self.secondary_time.to_le_bytes());
        for (t, team) in self.teams.iter().enumerate() {
            let w = &mut out[24 + t * TEAM_SIZE..24 + (t + 1) * TEAM_SIZE];
            w[..4].copy_from_slice(&[team.team_number, team.field_player_colour, team.score, team.penalty_shot]);
            w[4..6].copy_from_slice(&team.single_shots.to_le_bytes());
            w[6] = team.coach_sequence;
            w[7..260].copy_from_slice(&team.coach_message);
            team.coach.write(&mut w[260..266]);
            for (i, p) in team.players.iter().enumerate() {
                p.write(&mut w[266 + 6 * i..272 + 6 * i]);
            }
        }
        out
    }

    /// Parses wire bytes (exactly [`HL_PACKET_SIZE`] of them).
    pub fn decode(b: &[u8]) -> Result<HlPacket, PacketError> {
        frame(b, HL_PACKET_SIZE, HEADER)?;
        let version = le16(b, 4);
        if version != VERSION {
            return Err(PacketError::Version { expected: VERSION, got: version });
        }
        let state = GameState::from_code(b[9]).ok_or(PacketError::Value { field: "state", offset: 9, value: b[9] })?;
        let mut teams = [HlTeamInfo::default(); 2];
        for (t, team) in teams.iter_mut().enumerate() {
            let o = 24 + t * TEAM_SIZE;
            team.team_number = b[o];
            team.field_player_colour = b[o + 1];
            team.score = b[o + 2];
            team.penalty_shot = b[o + 3];
            team.single_shots = le16(b, o + 4);
            team.coach_sequence = b[o + 6];
            team.coach_message.copy_from_slice(&b[o + 7..o + 260]);
            team.coach = HlRobotInfo::read(b, o + 260)?;
            for (i, p) in team.players.iter_mut().enumerate() {
                *p = HlRobotInfo::read(b, o + 266 + 6 * i)?;
            }
        }
        Ok(HlPacket {
            packet_number: b[6],
            players_per_team: b[7],
            game_type: b[8],
            state,
            first_half: flag(b, 10, "firstHalf")?,
            kick_off_team: b[11],
            secondary_state: b[12],
            secondary_state_info: [b[13], b[14], b[15], b[16]],
            drop_in_team: b[17],
            drop_in_time: le16(b, 18),
            secs_remaining: le16(b, 20),
            secondary_time: le16(b, 22),
            teams,
        })
    }

    /// The same game as a v12 message (for robots that speak the legacy protocol). HSL penalties
    /// become `HL_PICKUP_OR_INCAPABLE`; player 1 is flagged as goalkeeper when the team names
    /// one; negative times become 0.
    pub fn from_hsl(p: &Packet) -> HlPacket {
        let mut teams = [HlTeamInfo::default(); 2];
        for (hl, hsl) in teams.iter_mut().zip(&p.teams) {
            hl.team_number = hsl.team_number;
            hl.field_player_colour = hsl.field_player_colour;
            hl.score = hsl.score;
            hl.penalty_shot = hsl.penalty_shot;
            hl.single_shots = hsl.single_shots;
            for (i, (r, s)) in hl.players.iter_mut().zip(&hsl.players).enumerate() {
                r.penalty = if s.penalty == 0 { 0 } else { HL_PICKUP_OR_INCAPABLE };
                r.secs_till_unpenalised = s.secs_till_unpenalised;
                r.warnings = s.warnings;
                r.goalkeeper = usize::from(hsl.goalkeeper) == i + 1;
            }
        }
        HlPacket {
            packet_number: p.packet_number,
            players_per_team: p.players_per_team,
            game_type: 0,
            state: p.state,
            first_half: p.first_half,
            kick_off_team: p.kicking_team,
            secondary_state: 0,
            secondary_state_info: [0; 4],
            drop_in_team: 0,
            drop_in_time: u16::MAX,
            secs_remaining: p.secs_remaining.max(0) as u16,
            secondary_time: p.secondary_time.max(0) as u16,
            teams,
        }
    }
}

impl HlReturn {
    /// The wire bytes.
    pub fn encode(&self) -> [u8; HL_RETURN_SIZE] {
        let h = RETURN_HEADER;
        [h[0], h[1], h[2], h[3], RETURN_VERSION, self.team, self.player, self.message]
    }

    /// Parses wire bytes (exactly [`HL_RETURN_SIZE`] of them).
    pub fn decode(b: &[u8]) -> Result<HlReturn, PacketError> {
        frame(b, HL_RETURN_SIZE, RETURN_HEADER)?;
        if b[4] != RETURN_VERSION {
            return Err(PacketError::Version { expected: RETURN_VERSION.into(), got: b[4].into() });
        }
        if b[7] > 2 {
            return Err(PacketError::Value { field: "message", offset: 7, value: b[7] });
        }
        Ok(HlReturn { team: b[5], player: b[6], message: b[7] })
    }
}
