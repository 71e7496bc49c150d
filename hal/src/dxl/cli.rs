//! Helpers behind `nbh dxl` that are worth testing without a terminal: ID-list parsing, value
//! formatting and parsing, the scan loop, and the interrupt flag of `emulate`.
//!
//! Guarantees: parsers return messages that name the bad input and the accepted forms;
//! the interrupt handler only stores to an atomic (async-signal-safe).
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use super::client::{Client, ClientError, PingInfo};
use super::control_table::Model;
use super::imu::IMU_MODEL_NUMBER;
use super::packet::Protocol;
use super::transport::Transport;

/// Parses an ID list: `5`, `1-20`, `1,2,7-9`. IDs must be valid for `protocol`.
pub fn parse_ids(spec: &str, protocol: Protocol) -> Result<Vec<u8>, String> {
    let max = protocol.max_servo_id();
    let mut ids = std::collections::BTreeSet::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || format!("`{part}` is not an ID or a range of IDs (0–{max}): write e.g. `3`, `1-20` or `1,2,5-8`");
        let (lo, hi) = match part.split_once('-') {
            Some((a, b)) => (a.trim().parse::<u8>().map_err(|_| bad())?, b.trim().parse::<u8>().map_err(|_| bad())?),
            None => {
                let id = part.parse::<u8>().map_err(|_| bad())?;
                (id, id)
            }
        };
        if lo > hi || hi > max {
            return Err(bad());
        }
        ids.extend(lo..=hi);
    }
    if ids.is_empty() {
        return Err(format!("no IDs in `{spec}`: write e.g. `1-20`"));
    }
    Ok(ids.into_iter().collect())
}

/// Parses a register value: decimal, or hex with `0x`.
pub fn parse_value(text: &str) -> Result<u32, String> {
    let t = text.trim();
    let parsed = match t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        Some(hex) => u32::from_str_radix(hex, 16),
        None => t.parse::<u32>(),
    };
    parsed.map_err(|_| format!("`{text}` is not a register value: write a whole number like 512 or 0x200"))
}

/// Little-endian bytes of `value` in `len` bytes (1, 2 or 4), if it fits.
pub fn value_bytes(value: u32, len: u16) -> Result<Vec<u8>, String> {
    let fits = match len {
        1 => value <= 0xFF,
        2 => value <= 0xFFFF,
        4 => true,
        _ => return Err(format!("a register is 1, 2 or 4 bytes long, not {len}")),
    };
    if !fits {
        return Err(format!("{value} does not fit in {len} byte(s)"));
    }
    Ok(value.to_le_bytes()[..usize::from(len)].to_vec())
}

/// Formats read data: an integer for 1/2/4 bytes (little-endian), hex bytes otherwise.
pub fn format_value(data: &[u8]) -> String {
    match data.len() {
        1 | 2 | 4 => {
            let v = data.iter().rev().fold(0u32, |acc, b| acc << 8 | u32::from(*b));
            format!("{v} (0x{v:0width$X})", width = data.len() * 2)
        }
        _ => data.iter().map(|b| format!("{b:02X}")).collect::<Vec<_>>().join(" "),
    }
}

/// One line of `nbh dxl scan` output.
pub fn describe(info: &PingInfo) -> String {
    let name = match Model::from_model_number(info.model_number) {
        Some(m) => m.name(),
        None if info.model_number == IMU_MODEL_NUMBER => "attitude sensor board",
        None => "unknown model",
    };
    format!("id {}: {} (model number {}), firmware {}", info.id, name, info.model_number, info.firmware)
}

/// Pings every ID in `ids` with `timeout` of slack each; calls `found` for each answer.
/// Transport errors stop the scan; other errors (no answer) are skipped.
pub fn scan<T: Transport>(
    client: &mut Client<T>,
    ids: &[u8],
    timeout: Duration,
    mut found: impl FnMut(&PingInfo),
) -> Result<Vec<PingInfo>, ClientError> {
    client.margin = timeout;
    let mut all = Vec::new();
    for &id in ids {
        match client.ping(id) {
            Ok(info) => {
                found(&info);
                all.push(info);
            }
            Err(ClientError::Transport(e)) => return Err(ClientError::Transport(e)),
            Err(_) => {}
        }
    }
    Ok(all)
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Installs SIGINT/SIGTERM handlers that set a flag, and returns the flag.
pub fn interrupt_flag() -> &'static AtomicBool {
    let handler: extern "C" fn(libc::c_int) = on_signal;
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler as libc::sighandler_t);
        libc::signal(libc::SIGTERM, handler as libc::sighandler_t);
    }
    &INTERRUPTED
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dxl::emulator::{ChainConfig, EmulatedLink, FaultConfig, ImuBoardConfig};

    #[test]
    fn id_lists() {
        assert_eq!(parse_ids("1-3,7", Protocol::V1), Ok(vec![1, 2, 3, 7]));
        assert!(parse_ids("3-1", Protocol::V1).is_err());
        assert!(parse_ids("253", Protocol::V2).is_err_and(|e| e.contains("0–252")));
        assert!(parse_ids("x", Protocol::V1).is_err_and(|e| e.contains("`x`")));
    }

    #[test]
    fn values() {
        assert_eq!(parse_value("0x200"), Ok(512));
        assert_eq!(value_bytes(512, 2), Ok(vec![0x00, 0x02]));
        assert!(value_bytes(300, 1).is_err());
        assert_eq!(format_value(&[0x00, 0x02]), "512 (0x0200)");
        assert_eq!(format_value(&[1, 2, 3]), "01 02 03");
    }

    #[test]
    fn scan_finds_the_chain_but_not_the_silent_servo() {
        let mut config = ChainConfig::uniform(Protocol::V1, Model::Rx64, 4, 1_000_000);
        config.faults = FaultConfig::parse("silent=2").expect("faults");
        let mut client = Client::new(EmulatedLink::new(&config).expect("chain"), Protocol::V1);
        let mut lines = Vec::new();
        let found = scan(&mut client, &[0, 1, 2, 3, 4, 5], Duration::from_millis(2), |i| lines.push(describe(i)))
            .expect("scan");
        assert_eq!(found.iter().map(|i| i.id).collect::<Vec<_>>(), vec![1, 3, 4]);
        assert_eq!(lines[0], "id 1: RX-64 (model number 64), firmware 24");
    }

    #[test]
    fn scan_names_the_sensor_board_on_either_protocol() {
        for (protocol, model) in [(Protocol::V1, Model::Rx64), (Protocol::V2, Model::Xm430)] {
            let config = ChainConfig {
                imu: Some(ImuBoardConfig::default()),
                ..ChainConfig::uniform(protocol, model, 2, 1_000_000)
            };
            let mut client = Client::new(EmulatedLink::new(&config).expect("chain"), protocol);
            let mut lines = Vec::new();
            scan(&mut client, &[1, 200], Duration::from_millis(2), |i| lines.push(describe(i))).expect("scan");
            assert_eq!(lines[1], "id 200: attitude sensor board (model number 20300), firmware 1", "{protocol}");
        }
    }
}
