//! Checksums of both protocols: the Protocol 1.0 one-byte checksum and the Protocol 2.0
//! CRC-16 (CRC-16/UMTS: poly 0x8005, init 0, no reflection, no final XOR).
//!
//! Guarantees: pure functions of their input, no panics, no allocation.

use crc::{CRC_16_UMTS, Crc};

/// The Protocol 2.0 CRC. `CRC_16_UMTS` (a.k.a. BUYPASS) is the one the e-manual means; the
/// "IBM" label found elsewhere is misleading (CRC-16/ARC would be reflected).
const CRC16: Crc<u16> = Crc::<u16>::new(&CRC_16_UMTS);

/// Protocol 1.0 checksum: `~(sum of the bytes) & 0xFF`, over ID, LEN, INST/ERR and params.
pub fn checksum_p1(bytes: &[u8]) -> u8 {
    let sum = bytes.iter().fold(0u8, |acc, b| acc.wrapping_add(*b));
    !sum
}

/// Protocol 2.0 CRC-16 over header .. last parameter (stuffed bytes included).
pub fn crc16_p2(bytes: &[u8]) -> u16 {
    CRC16.checksum(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_catalogue_check_value() {
        assert_eq!(crc16_p2(b"123456789"), 0xFEE8);
    }

    #[test]
    fn crc_of_the_emanual_ping() {
        let crc = crc16_p2(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01]);
        assert_eq!(crc.to_le_bytes(), [0x19, 0x4E]);
    }

    #[test]
    fn p1_checksum_example() {
        assert_eq!(checksum_p1(&[0x01, 0x05, 0x03, 0x0C, 0x64, 0xAA]), 0xDC);
    }
}
