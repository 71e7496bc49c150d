//! Per-model register layout of the 12 ms cycle: which block the SYNC_WRITE fills
//! (compliance + goal) and which block the read-back returns (position, speed, load,
//! voltage, temperature), and how those bytes are built and decoded.
//!
//! Guarantees: `encode_goal` appends exactly `write_len` bytes; `decode_state` reads only
//! within the `read_len` bytes it is given and never panics on short input.

use super::control_table::{Model, XM_INDIRECT_DATA_1};
use super::units::ComplianceRaw;

/// The cycle's register blocks for one model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub write_addr: u16,
    pub write_len: u16,
    pub read_addr: u16,
    pub read_len: u16,
}

/// X-series: Position P Gain (84, 2 B) and Goal Position (116, 4 B) are not adjacent, and the
/// state registers have 8 trajectory bytes between them, so the start-up points Indirect
/// Address 1–6 at gain and goal (written as Indirect Data 1–6) and 7–19 at current,
/// velocity, position, voltage and temperature (read as Indirect Data 7–19: 13 bytes
/// instead of 21, which matters on a noisy bus).
pub const XM_INDIRECT_TARGETS: [u16; 19] =
    [84, 85, 116, 117, 118, 119, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135, 144, 145, 146];

impl Layout {
    pub fn of(model: Model) -> Layout {
        match model {
            // 26–31: CW/CCW margin, CW/CCW slope, goal. 36–43: position … temperature.
            Model::Rx64 | Model::Dx117 => Layout { write_addr: 26, write_len: 6, read_addr: 36, read_len: 8 },
            // 28 P gain, 29 unused, 30–31 goal.
            Model::Mx28 | Model::Mx64 | Model::Mx106 => {
                Layout { write_addr: 28, write_len: 4, read_addr: 36, read_len: 8 }
            }
            // Indirect data 1–6 and 7–19 (see XM_INDIRECT_TARGETS).
            Model::Xm430 => {
                Layout { write_addr: XM_INDIRECT_DATA_1, write_len: 6, read_addr: XM_INDIRECT_DATA_1 + 6, read_len: 13 }
            }
        }
    }
}

/// Appends one servo's write block.
pub fn encode_goal(model: Model, compliance: ComplianceRaw, goal: u32, out: &mut Vec<u8>) {
    let [g0, g1, g2, g3] = goal.to_le_bytes();
    match (model, compliance) {
        (Model::Rx64 | Model::Dx117, ComplianceRaw::MarginSlope { margin, slope }) => {
            out.extend_from_slice(&[margin, margin, slope, slope, g0, g1]);
        }
        (Model::Xm430, ComplianceRaw::PGain(p)) => {
            let [p0, p1] = p.to_le_bytes();
            out.extend_from_slice(&[p0, p1, g0, g1, g2, g3]);
        }
        (_, ComplianceRaw::PGain(p)) => out.extend_from_slice(&[p.min(254) as u8, 0, g0, g1]),
        // A margin/slope for an MX/X servo cannot come from ComplianceMapping; write the
        // goal with the stiffest gain rather than leave the block short.
        (Model::Xm430, ComplianceRaw::MarginSlope { .. }) => out.extend_from_slice(&[0x20, 0x03, g0, g1, g2, g3]),
        (_, ComplianceRaw::MarginSlope { .. }) => out.extend_from_slice(&[32, 0, g0, g1]),
    }
}

/// Raw state registers of one servo.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawState {
    pub position: u32,
    pub speed: u32,
    pub load: u32,
    pub voltage: u32,
    pub temperature: u32,
}

fn le(data: &[u8], at: usize, size: usize) -> u32 {
    (0..size).fold(0u32, |acc, i| acc | u32::from(data.get(at + i).copied().unwrap_or(0)) << (8 * i))
}

/// Decodes a read-back block.
pub fn decode_state(model: Model, data: &[u8]) -> RawState {
    match model {
        Model::Xm430 => RawState {
            load: le(data, 0, 2),
            speed: le(data, 2, 4),
            position: le(data, 6, 4),
            voltage: le(data, 10, 2),
            temperature: le(data, 12, 1),
        },
        _ => RawState {
            position: le(data, 0, 2),
            speed: le(data, 2, 2),
            load: le(data, 4, 2),
            voltage: le(data, 6, 1),
            temperature: le(data, 7, 1),
        },
    }
}
