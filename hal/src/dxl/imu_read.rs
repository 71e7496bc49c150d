//! The bus master's side of the attitude sensor board ([`super::imu`]): one READ of its live
//! block per cycle, the newest sample kept with its age, and the board's health.
//!
//! Why its own READ, on either protocol: Protocol 2.0's SYNC_READ reads one address range from
//! every device and the servos' (X-series indirect data 7–19) is not the board's, while switching
//! the servos to a BULK_READ to carry the board costs 4 bytes more per servo (84 for 20 servos
//! and the board's entry) against the READ's 14-byte request; the board's 22-byte reply is the
//! same either way. On Protocol 1.0, RX/DX servos have no group read at all and are read one by
//! one; an MX bus's BULK_READ could carry the board as its last entry for 3 bytes instead of the
//! READ's 8 and one turn-around less, which is not done: one transaction kind for the board
//! keeps it out of the servos' group reads, which stop at the first device that does not answer.
//!
//! Guarantees: the board is read before the servos, so it is never starved by deferred servos;
//! every wait has the cycle's deadlines (the same reply loop as the servos'); a board that does
//! not answer, fails its checksum or sends a reply of the wrong size is counted in its
//! [`ServoHealth`] like a servo (and, after `lost_after` cycles, tried only every
//! `retry_lost_every`), and the newest good sample is kept with its age; a sample the board marks
//! as faulty is counted and not used; a sample counter that does not change for
//! `imu_stale_after` cycles while the board answers is reported as stale (a fault).

use super::bus::{BusError, BusMaster, Outcome};
use super::health::ServoHealth;
use super::imu::{IMU_LIVE_ADDR, IMU_LIVE_LEN, ImuReading, ImuSample};
use super::packet::Instruction;
use super::readback::Store;
use super::transport::Transport;

/// The board's counters and faults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImuHealth {
    /// The bus side, as for a servo: good replies, timeouts, checksum errors, bad replies, lost.
    pub bus: ServoHealth,
    /// Good replies that carried a new sample (the counter had changed).
    pub new_samples: u64,
    /// Samples with at least one axis at its sensor's range.
    pub saturated_samples: u64,
    /// Samples the board flagged as faulty (not used).
    pub sensor_faults: u64,
    /// The sample counter has not changed for `imu_stale_after` cycles of good replies.
    pub stale: bool,
    /// How often the board became stale.
    pub stale_events: u64,
}

/// What the program may know of the board after a cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuState {
    pub id: u8,
    /// The newest usable sample; `None` before the first.
    pub reading: Option<ImuReading>,
    /// Cycles since that sample was new (0 = this cycle); `u32::MAX` before the first.
    pub age_cycles: u32,
    /// The cycle in which it was new.
    pub sample_cycle: Option<u64>,
    pub health: ImuHealth,
}

/// The board as the bus master tracks it.
pub(crate) struct ImuSlot {
    pub(crate) id: u8,
    pub(crate) health: ImuHealth,
    /// The newest usable sample and the cycle it was new in.
    sample: Option<(ImuSample, u64)>,
    /// The counter of the newest good reply (faulty samples included): a change is a new sample.
    last_counter: Option<u16>,
}

impl ImuSlot {
    pub(crate) fn new(id: u8) -> ImuSlot {
        ImuSlot { id, health: ImuHealth::default(), sample: None, last_counter: None }
    }
}

impl<T: Transport> BusMaster<T> {
    /// The index of the board in `ok`, `attempted` and the reply loop's device indices.
    pub(crate) fn imu_index(&self) -> usize {
        self.slots.len()
    }

    /// The sensor board's newest sample, its age and health; `None` without a board.
    pub fn imu(&self) -> Option<ImuState> {
        let board = self.imu.as_ref()?;
        let age = |cycle: u64| u32::try_from(self.cycle.saturating_sub(cycle)).unwrap_or(u32::MAX);
        Some(ImuState {
            id: board.id,
            reading: board.sample.map(|(s, _)| s.reading()),
            age_cycles: board.sample.map_or(u32::MAX, |(_, cycle)| age(cycle)),
            sample_cycle: board.sample.map(|(_, cycle)| cycle),
            health: board.health,
        })
    }

    /// Reads the board's live block, with the servos' retries, if it is due this cycle and fits.
    pub(crate) fn read_imu(&mut self) -> Result<(), BusError> {
        let Some(board) = &self.imu else {
            return Ok(());
        };
        let (id, lost) = (board.id, board.health.bus.lost);
        let index = self.imu_index();
        // A lost board is tried every `retry_lost_every` cycles, staggered after the servos'.
        if lost && !(self.cycle + index as u64).is_multiple_of(u64::from(self.config.retry_lost_every)) {
            return Ok(());
        }
        for _ in 0..=self.config.retries {
            self.client.tx.clear();
            Instruction::Read { addr: IMU_LIVE_ADDR, len: IMU_LIVE_LEN }.encode(
                self.config.protocol,
                id,
                &mut self.client.tx,
            )?;
            if !self.fits(self.client.tx.len(), 1, usize::from(IMU_LIVE_LEN)) {
                break;
            }
            self.attempted[index] = true;
            self.send_and_collect(&[index], usize::from(IMU_LIVE_LEN), Store::Imu)?;
            if self.outcomes[0] == Outcome::Missing
                && let Some(board) = &mut self.imu
            {
                board.health.bus.timeouts += 1;
            }
            if self.ok[index] {
                break;
            }
        }
        Ok(())
    }

    /// Keeps a good reply's sample (called from the reply loop with exactly the live block).
    pub(crate) fn store_imu(&mut self, data: &[u8]) {
        let (cycle, stale_after) = (self.cycle, self.config.imu_stale_after);
        let Some(board) = &mut self.imu else {
            return;
        };
        board.health.bus.reads_ok += 1;
        let Some(sample) = ImuSample::decode(data) else {
            board.health.bus.bad_replies += 1;
            return;
        };
        let new = board.last_counter != Some(sample.counter);
        board.last_counter = Some(sample.counter);
        let reading = sample.reading();
        if new {
            board.health.stale = false;
            if reading.sensor_fault {
                board.health.sensor_faults += 1;
                return;
            }
            board.health.new_samples += 1;
            board.health.saturated_samples += u64::from(reading.saturated.any());
            board.sample = Some((sample, cycle));
            return;
        }
        // The same sample again: stale once the counter has stood still for `stale_after`
        // cycles (counted from the newest usable sample, or from the first reply).
        let since = board.sample.map_or(0, |(_, c)| c);
        if !board.health.stale && cycle.saturating_sub(since) >= u64::from(stale_after) {
            board.health.stale = true;
            board.health.stale_events += 1;
        }
    }

    /// Ends the cycle for the board: health, and what the cycle report says of it.
    pub(crate) fn end_imu_cycle(&mut self) -> (bool, bool) {
        let index = self.imu_index();
        let lost_after = self.config.lost_after;
        let (attempted, ok) = (self.attempted.get(index).copied(), self.ok.get(index).copied());
        let Some(board) = &mut self.imu else {
            return (false, false);
        };
        let (attempted, ok) = (attempted.unwrap_or(false), ok.unwrap_or(false));
        if attempted {
            board.health.bus.end_cycle(ok, lost_after);
        }
        (attempted, attempted && !ok)
    }
}
