//! Per-servo health: what went wrong how often, and whether the servo is still on the bus.
//!
//! Guarantees: counters only grow; a servo is `lost` after `lost_after` consecutive cycles
//! without a good reply and becomes present again at its first good reply.

use super::control_table::hardware_error;
use super::packet::{P1Error, StatusError};

/// Hardware error conditions a servo reported, protocol-independent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HardwareFlags {
    pub overheating: bool,
    pub overload: bool,
    pub voltage: bool,
    /// Anything else the servo flagged (angle limit, encoder, electrical shock).
    pub other: bool,
}

impl HardwareFlags {
    /// From a Protocol 1.0 ERR byte.
    pub fn from_p1(err: u8) -> HardwareFlags {
        HardwareFlags {
            overheating: err & P1Error::OVERHEATING != 0,
            overload: err & P1Error::OVERLOAD != 0,
            voltage: err & P1Error::INPUT_VOLTAGE != 0,
            other: err & P1Error::ANGLE_LIMIT != 0,
        }
    }

    /// From an X-series Hardware Error Status register.
    pub fn from_hardware_error_status(bits: u8) -> HardwareFlags {
        HardwareFlags {
            overheating: bits & hardware_error::OVERHEATING != 0,
            overload: bits & hardware_error::OVERLOAD != 0,
            voltage: bits & hardware_error::INPUT_VOLTAGE != 0,
            other: bits & (hardware_error::MOTOR_ENCODER | hardware_error::ELECTRICAL_SHOCK) != 0,
        }
    }

    pub fn any(self) -> bool {
        self.overheating || self.overload || self.voltage || self.other
    }

    /// Either flag set.
    pub fn union(self, other: HardwareFlags) -> HardwareFlags {
        HardwareFlags {
            overheating: self.overheating || other.overheating,
            overload: self.overload || other.overload,
            voltage: self.voltage || other.voltage,
            other: self.other || other.other,
        }
    }
}

/// Counters and state of one servo.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServoHealth {
    /// Good state replies.
    pub reads_ok: u64,
    /// Expected replies that never came.
    pub timeouts: u64,
    /// Replies whose checksum/CRC failed.
    pub checksum_errors: u64,
    /// Replies the servo sent but that could not be used (instruction refused, wrong length).
    pub bad_replies: u64,
    /// Replies that reported overheating / overload / input voltage / another hardware error.
    pub overheating: u64,
    pub overload: u64,
    pub voltage: u64,
    pub other_errors: u64,
    /// The hardware flags of the latest reply.
    pub flags: HardwareFlags,
    /// Cycles in a row with no good reply.
    pub consecutive_failures: u32,
    /// Not answering: read only every `retry_lost_every` cycles.
    pub lost: bool,
    /// How often the servo was marked lost, and how often it came back.
    pub lost_events: u64,
    pub recoveries: u64,
}

impl ServoHealth {
    /// Counts the hardware flags of a reply.
    pub fn note_flags(&mut self, flags: HardwareFlags) {
        self.overheating += u64::from(flags.overheating);
        self.overload += u64::from(flags.overload);
        self.voltage += u64::from(flags.voltage);
        self.other_errors += u64::from(flags.other);
        self.flags = flags;
    }

    /// Counts a P1 status's hardware bits (P2 reports them through the alert bit and the
    /// Hardware Error Status register instead).
    pub fn note_status(&mut self, error: StatusError) {
        if let StatusError::V1(e) = error {
            self.note_flags(HardwareFlags::from_p1(e.0));
        }
    }

    /// Ends a cycle in which the servo was read (`ok`: at least one good reply).
    pub fn end_cycle(&mut self, ok: bool, lost_after: u32) {
        if ok {
            if self.lost {
                self.recoveries += 1;
            }
            self.lost = false;
            self.consecutive_failures = 0;
        } else {
            self.consecutive_failures = self.consecutive_failures.saturating_add(1);
            if !self.lost && self.consecutive_failures >= lost_after {
                self.lost = true;
                self.lost_events += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lost_after_consecutive_failures_and_back_on_success() {
        let mut h = ServoHealth::default();
        for _ in 0..2 {
            h.end_cycle(false, 3);
        }
        assert!(!h.lost);
        h.end_cycle(false, 3);
        assert!(h.lost);
        h.end_cycle(false, 3);
        assert_eq!(h.lost_events, 1);
        h.end_cycle(true, 3);
        assert!(!h.lost);
        assert_eq!((h.recoveries, h.consecutive_failures), (1, 0));
    }

    #[test]
    fn p1_bits_map_to_flags() {
        let f = HardwareFlags::from_p1(0x24);
        assert!(f.overheating && f.overload && !f.voltage);
    }
}
