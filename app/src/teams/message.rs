//! The message a `nimbro` robot broadcasts to its teammates over the simulated WLAN.
//!
//! An interim fixed layout (40 bytes, little-endian) carrying the fields of the HL's
//! `robocup_extension` team message that the behaviors use (pose, ball, confidences, time to
//! ball, role); the team-communication work replaces it with the protobuf message itself.
//!
//! ```text
//! 0  "NBT1"      magic and version
//! 4  u8 player   1..=11
//! 5  u8 role     0 striker, 1 defender, 2 goalie
//! 6  u8 flags    bit 0: fallen
//! 7  u8          0
//! 8  f32 × 8     pose x, y (m, field), θ (rad), pose confidence,
//!                ball x, y (m, field), ball confidence, time to ball (s)
//! ```
//!
//! Guarantees: `decode` never panics; it rejects wrong lengths, magic, roles and non-finite
//! numbers with a reason.

/// Encoded size in bytes.
pub const MESSAGE_SIZE: usize = 40;
const MAGIC: &[u8; 4] = b"NBT1";

/// One robot's report to its teammates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TeamMessage {
    pub player: u8,
    pub role: u8,
    pub fallen: bool,
    /// Pose estimate in the field frame (x, y, θ).
    pub pose: [f32; 3],
    pub pose_conf: f32,
    /// Ball estimate in the field frame.
    pub ball: [f32; 2],
    pub ball_conf: f32,
    /// Estimated time to reach the ball, s.
    pub time_to_ball: f32,
}

impl TeamMessage {
    pub fn encode(&self) -> [u8; MESSAGE_SIZE] {
        let mut out = [0u8; MESSAGE_SIZE];
        out[..4].copy_from_slice(MAGIC);
        out[4] = self.player;
        out[5] = self.role;
        out[6] = u8::from(self.fallen);
        let values = [
            self.pose[0],
            self.pose[1],
            self.pose[2],
            self.pose_conf,
            self.ball[0],
            self.ball[1],
            self.ball_conf,
            self.time_to_ball,
        ];
        for (k, v) in values.iter().enumerate() {
            out[8 + 4 * k..12 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    pub fn decode(bytes: &[u8]) -> Result<TeamMessage, String> {
        if bytes.len() != MESSAGE_SIZE {
            return Err(format!("team message of {} bytes; expected {MESSAGE_SIZE}", bytes.len()));
        }
        if &bytes[..4] != MAGIC {
            return Err("team message without the `NBT1` magic".into());
        }
        if bytes[5] > 2 || !(1..=11).contains(&bytes[4]) {
            return Err(format!("team message with player {} and role {}", bytes[4], bytes[5]));
        }
        let mut v = [0f32; 8];
        for (k, slot) in v.iter_mut().enumerate() {
            let mut raw = [0u8; 4];
            raw.copy_from_slice(&bytes[8 + 4 * k..12 + 4 * k]);
            *slot = f32::from_le_bytes(raw);
            if !slot.is_finite() {
                return Err(format!("team message field {k} is not a finite number"));
            }
        }
        Ok(TeamMessage {
            player: bytes[4],
            role: bytes[5],
            fallen: bytes[6] & 1 != 0,
            pose: [v[0], v[1], v[2]],
            pose_conf: v[3],
            ball: [v[4], v[5]],
            ball_conf: v[6],
            time_to_ball: v[7],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let m = TeamMessage {
            player: 3,
            role: 2,
            fallen: true,
            pose: [1.5, -2.0, 0.25],
            pose_conf: 0.75,
            ball: [0.5, 0.125],
            ball_conf: 0.5,
            time_to_ball: 7.0,
        };
        assert_eq!(TeamMessage::decode(&m.encode()), Ok(m));
    }

    #[test]
    fn bad_bytes_are_rejected_with_a_reason() {
        let good = TeamMessage { player: 1, ..TeamMessage::default() }.encode();
        assert!(TeamMessage::decode(&good[..39]).unwrap_err().contains("40"));
        let mut bad = good;
        bad[0] = b'X';
        assert!(TeamMessage::decode(&bad).unwrap_err().contains("magic"));
        let mut bad = good;
        bad[8..12].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(TeamMessage::decode(&bad).unwrap_err().contains("finite"));
        let mut bad = good;
        bad[4] = 0;
        assert!(TeamMessage::decode(&bad).is_err());
        for len in 0..60 {
            let _ = TeamMessage::decode(&vec![0xAB; len]);
        }
    }
}
