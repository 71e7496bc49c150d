//! State read-back of the cycle: which servos to read, group reads (BULK_READ / SYNC_READ)
//! with single-READ fallback and retries inside the period, the reply loop with its
//! deadlines (shared with the sensor board's read, [`super::imu_read`]), X-series hardware
//! status, and the phantom-frame flush.
//! Bytes read before a request has left the wire are dropped as stale: no servo can have
//! sent them in reply to it.
//!
//! Guarantees: no transaction is started that cannot finish (at its deadline) before the end
//! of the cycle's period; every wait ends at the earlier of its deadline and one reply's time
//! of quiet wire; replies are matched by ID, so strays and noise never land in another
//! servo's state.

use super::bus::{BusError, BusMaster, Outcome};
use super::client::FLUSH_LEN;
use super::config::ReadPolicy;
use super::decoder::DecodeEvent;
use super::health::{HardwareFlags, ServoHealth};
use super::layout::{Layout, decode_state};
use super::packet::{BROADCAST_ID, BulkReadEntry, Instruction, Protocol, Status, StatusError, push_bulk_read};
use super::transport::{Transport, wire_time};

/// What the data of a good reply is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Store {
    /// A servo's state block ([`decode_state`]).
    State,
    /// An X-series servo's Hardware Error Status byte.
    HardwareStatus,
    /// The sensor board's live block.
    Imu,
}

impl<T: Transport> BusMaster<T> {
    /// Chooses this cycle's servos: the policy's share of the present ones plus lost servos
    /// whose (staggered) retry is due.
    pub(crate) fn plan_reads(&mut self) {
        self.plan.clear();
        let n = self.slots.len();
        let every = u64::from(self.config.retry_lost_every);
        let due = |i: usize, cycle: u64| (cycle + i as u64).is_multiple_of(every);
        match self.config.read_policy {
            ReadPolicy::All => {
                for step in 0..n {
                    let i = (self.resume_at + step) % n;
                    if !self.slots[i].health.lost || due(i, self.cycle) {
                        self.plan.push(i);
                    }
                }
            }
            ReadPolicy::Rotating { per_cycle } => {
                let mut taken = 0;
                for step in 0..n {
                    if taken == per_cycle {
                        break;
                    }
                    let i = (self.rotate_next + step) % n;
                    if !self.slots[i].health.lost {
                        self.plan.push(i);
                        taken += 1;
                    }
                }
                self.rotate_next = (self.rotate_next + per_cycle.max(1)) % n.max(1);
                for i in 0..n {
                    if self.slots[i].health.lost && due(i, self.cycle) && !self.plan.contains(&i) {
                        self.plan.push(i);
                    }
                }
            }
        }
    }

    /// True if a transaction of `tx_len` bytes expecting `replies` replies of `data_len`
    /// bytes still fits in this cycle's period, at its deadline.
    pub(crate) fn fits(&self, tx_len: usize, replies: usize, data_len: usize) -> bool {
        let reply_bytes = replies * self.config.protocol.status_len(data_len);
        let worst = wire_time(tx_len + reply_bytes, self.client.transport.baud())
            + self.client.return_delay * replies as u32
            + self.client.margin;
        self.client.reply_window_start() + worst <= self.budget_end
    }

    pub(crate) fn read_states(&mut self) -> Result<(), BusError> {
        // Group read for the servos whose firmware supports it (one layout), except those
        // that recently did not answer at all.
        let mut group: Vec<usize> = Vec::new();
        let mut group_layout = None;
        for &i in &self.plan {
            let s = &self.slots[i];
            if s.model.supports_group_read() && !s.missing && !s.health.lost {
                let layout = Layout::of(s.model);
                if group_layout.is_none_or(|l: Layout| l.read_addr == layout.read_addr && l.read_len == layout.read_len)
                {
                    group_layout = Some(layout);
                    group.push(i);
                }
            }
        }
        let mut singles_budget: Vec<(usize, u8)> = Vec::with_capacity(self.plan.len());
        if let Some(layout) = group_layout.filter(|_| group.len() >= 2) {
            let mut members = group.clone();
            for attempt in 0..=self.config.retries {
                if !self.group_read(&members, layout)? {
                    break;
                }
                // Blame the first servo that did not answer (the group stops there); the
                // rest of the failed ones try again as a group, then singly.
                // Total silence blames nobody: the request itself was lost.
                let anyone = self.outcomes.iter().any(|o| *o != Outcome::Missing);
                let first_missing = self.outcomes.iter().position(|o| *o == Outcome::Missing).filter(|_| anyone);
                if let Some(k) = first_missing {
                    self.slots[members[k]].health.timeouts += 1;
                    self.slots[members[k]].missing = true;
                }
                let blamed = first_missing.map(|k| members[k]);
                members.retain(|&i| !self.ok[i] && Some(i) != blamed);
                if members.len() < 2 || attempt == self.config.retries {
                    break;
                }
            }
        }
        for k in 0..self.plan.len() {
            let i = self.plan[k];
            if !self.ok[i] {
                // Servos that already had a go in the group get the retries only.
                let tries = if self.attempted[i] { self.config.retries } else { 1 + self.config.retries };
                singles_budget.push((i, tries));
            }
        }
        for (i, tries) in singles_budget {
            for _ in 0..tries {
                let layout = Layout::of(self.slots[i].model);
                self.client.tx.clear();
                Instruction::Read { addr: layout.read_addr, len: layout.read_len }.encode(
                    self.config.protocol,
                    self.slots[i].id,
                    &mut self.client.tx,
                )?;
                if !self.fits(self.client.tx.len(), 1, usize::from(layout.read_len)) {
                    // Out of time: this servo and the rest wait for the next cycle.
                    return self.read_alerts();
                }
                self.attempted[i] = true;
                self.exchange(&[i], usize::from(layout.read_len))?;
                let missing = self.outcomes[0] == Outcome::Missing;
                self.slots[i].missing = missing;
                if missing {
                    self.slots[i].health.timeouts += 1;
                }
                if self.ok[i] {
                    break;
                }
            }
        }
        self.read_alerts()
    }

    /// One BULK_READ (P1) / SYNC_READ (P2) of `members`; false if it did not fit the period.
    fn group_read(&mut self, members: &[usize], layout: Layout) -> Result<bool, BusError> {
        self.params.clear();
        for &i in members {
            let id = self.slots[i].id;
            match self.config.protocol {
                Protocol::V1 => push_bulk_read(
                    Protocol::V1,
                    &mut self.params,
                    BulkReadEntry { id, addr: layout.read_addr, len: layout.read_len },
                ),
                Protocol::V2 => self.params.push(id),
            }
        }
        self.client.tx.clear();
        let instruction = match self.config.protocol {
            Protocol::V1 => Instruction::BulkRead { params: &self.params },
            Protocol::V2 => Instruction::SyncRead { addr: layout.read_addr, len: layout.read_len, ids: &self.params },
        };
        instruction.encode(self.config.protocol, BROADCAST_ID, &mut self.client.tx)?;
        if !self.fits(self.client.tx.len(), members.len(), usize::from(layout.read_len)) {
            return Ok(false);
        }
        for &i in members {
            self.attempted[i] = true;
        }
        self.exchange(members, usize::from(layout.read_len))?;
        for (k, &i) in members.iter().enumerate() {
            if self.outcomes[k] != Outcome::Missing {
                self.slots[i].missing = false;
            }
        }
        Ok(true)
    }

    /// X-series alert: fetch the Hardware Error Status of the servos that raised it.
    fn read_alerts(&mut self) -> Result<(), BusError> {
        for k in 0..self.plan.len() {
            let i = self.plan[k];
            if self.slots[i].alert && self.ok[i] && self.fits(14, 1, 1) {
                self.read_hardware_status(i)?;
            }
        }
        Ok(())
    }

    fn read_hardware_status(&mut self, i: usize) -> Result<(), BusError> {
        let id = self.slots[i].id;
        self.client.tx.clear();
        Instruction::Read { addr: 70, len: 1 }.encode(self.config.protocol, id, &mut self.client.tx)?;
        let was_ok = self.ok[i];
        // Reuse the exchange machinery with a one-byte data block; it must not clobber the
        // state just read, so it is decoded separately.
        self.send_and_collect(&[i], 1, Store::HardwareStatus)?;
        self.ok[i] = was_ok;
        Ok(())
    }

    /// Sends `client.tx` and collects state replies of `data_len` bytes from `expected`.
    fn exchange(&mut self, expected: &[usize], data_len: usize) -> Result<(), BusError> {
        self.send_and_collect(expected, data_len, Store::State)
    }

    /// The ID of device `i`: a servo's slot, or the sensor board at [`BusMaster::imu_index`].
    fn device_id(&self, i: usize) -> u8 {
        match self.slots.get(i) {
            Some(slot) => slot.id,
            None => self.imu.as_ref().map_or(BROADCAST_ID, |b| b.id),
        }
    }

    /// The bus health of device `i` (see [`BusMaster::device_id`]).
    fn device_health(&mut self, i: usize) -> Option<&mut ServoHealth> {
        match self.slots.get_mut(i) {
            Some(slot) => Some(&mut slot.health),
            None => self.imu.as_mut().map(|b| &mut b.health.bus),
        }
    }

    /// Keeps the data of a good reply of device `i`.
    fn store(&mut self, store: Store, i: usize, data: &[u8]) {
        match (store, self.slots.get_mut(i)) {
            (Store::State, Some(slot)) => {
                slot.raw = decode_state(slot.model, data);
                slot.health.reads_ok += 1;
            }
            (Store::HardwareStatus, Some(slot)) => {
                if let Some(&bits) = data.first() {
                    slot.health.note_flags(HardwareFlags::from_hardware_error_status(bits));
                }
            }
            (Store::Imu, None) => self.store_imu(data),
            // A store of the wrong kind for the device cannot be asked for; keep nothing.
            _ => {}
        }
    }

    /// The reply loop shared by state, status and sensor-board reads: deadline from the expected
    /// bytes, replies matched by ID, noise and strays skipped, outcomes in `self.outcomes`.
    /// `expected` holds device indices (servo slots, or [`BusMaster::imu_index`]).
    pub(crate) fn send_and_collect(
        &mut self,
        expected: &[usize],
        data_len: usize,
        store: Store,
    ) -> Result<(), BusError> {
        let protocol = self.config.protocol;
        self.outcomes.clear();
        self.outcomes.resize(expected.len(), Outcome::Waiting);
        self.client.send_tx()?;
        let reply_len = protocol.status_len(data_len);
        let baud = self.client.transport.baud();
        let n = expected.len() as u32;
        let window = self.client.reply_window_start();
        let deadline =
            window + wire_time(reply_len * expected.len(), baud) + self.client.return_delay * n + self.client.margin;
        // Replies follow each other back to back; once the wire has been quiet for longer
        // than one reply needs, no more are coming (a group read stopped at a silent servo,
        // or nobody heard the request), so stop waiting early.
        let quiet_limit = wire_time(reply_len, baud) + self.client.return_delay + self.client.margin;
        let mut last_activity = window;
        let mut remaining = expected.len();
        let mut data = [0u8; 64];
        let received_before = self.client.stats.received;
        loop {
            while remaining > 0 {
                let Some(event) = self.client.decoder.next_event() else {
                    break;
                };
                let (id, status) = match event {
                    DecodeEvent::BadChecksum { id } => (id, None),
                    DecodeEvent::Frame(frame) => match Status::parse(protocol, &frame) {
                        Ok(status) if status.data.len() <= data.len() => {
                            data[..status.data.len()].copy_from_slice(status.data);
                            (status.id, Some((status.error, status.data.len())))
                        }
                        _ => {
                            self.client.stats.stray_frames += 1;
                            continue;
                        }
                    },
                };
                // Match by ID; a corrupted frame whose ID is not expected is charged to the
                // first servo still waiting (its ID byte was likely the corrupted one).
                let k = expected
                    .iter()
                    .zip(&self.outcomes)
                    .position(|(&i, o)| *o == Outcome::Waiting && self.device_id(i) == id)
                    .or_else(|| {
                        status.is_none().then(|| self.outcomes.iter().position(|o| *o == Outcome::Waiting)).flatten()
                    });
                let Some(k) = k else {
                    self.client.stats.stray_frames += 1;
                    continue;
                };
                remaining -= 1;
                self.replies += 1;
                let i = expected[k];
                let Some(health) = self.device_health(i) else {
                    self.outcomes[k] = Outcome::Failed;
                    continue;
                };
                let Some((error, len)) = status else {
                    health.checksum_errors += 1;
                    self.outcomes[k] = Outcome::Failed;
                    continue;
                };
                health.note_status(error);
                let refused = error.rejected_instruction() || len != data_len;
                if refused {
                    health.bad_replies += 1;
                }
                if let (StatusError::V2(e), Some(slot)) = (error, self.slots.get_mut(i)) {
                    slot.alert = e.alert();
                    if !e.alert() {
                        slot.health.flags = HardwareFlags::default();
                    }
                }
                if refused {
                    self.outcomes[k] = Outcome::Failed;
                    continue;
                }
                self.store(store, i, &data[..len]);
                self.ok[i] = true;
                self.outcomes[k] = Outcome::Ok;
            }
            if remaining == 0 {
                break;
            }
            let now = self.client.transport.now();
            let deadline = deadline.min(last_activity + quiet_limit);
            if now >= deadline {
                // A partial frame at the head (corrupted LEN) may hide whole frames behind it.
                if self.client.decoder.pending() > 0 {
                    self.client.decoder.abandon_partial();
                    continue;
                }
                break;
            }
            let want =
                (remaining * reply_len).saturating_sub(self.client.decoder.pending()).clamp(1, self.client.rx.len());
            let got = self.client.transport.receive(&mut self.client.rx[..want], deadline - now)?;
            let read_at = self.client.transport.now();
            if got > 0 && read_at < window {
                // Read while the request was still on the wire: late replies to an earlier
                // request (after a timeout), which would otherwise pass for this one's.
                self.client.stats.stale_bytes += got as u64;
                continue;
            }
            self.client.stats.received += got as u64;
            self.client.decoder.push(&self.client.rx[..got]);
            if got > 0 {
                last_activity = read_at;
            }
        }
        for o in &mut self.outcomes {
            if *o == Outcome::Waiting {
                *o = Outcome::Missing;
            }
        }
        if self.client.stats.received == received_before {
            // Silence from a whole group, or twice in a row, points at a phantom frame.
            self.silent_streak += if expected.len() > 1 { 2 } else { 1 };
            if self.silent_streak >= 2 {
                self.flush_bus()?;
            }
        } else {
            self.silent_streak = 0;
        }
        Ok(())
    }

    /// Two transactions in a row met total silence: most likely the servos are collecting
    /// a phantom frame announced by a corrupted LEN byte; flush (see [`Client::flush_bus`]).
    /// At most once per cycle, and only if it fits the period.
    fn flush_bus(&mut self) -> Result<(), BusError> {
        self.silent_streak = 0;
        let cost = wire_time(FLUSH_LEN, self.client.transport.baud());
        if self.flushed_this_cycle || self.client.reply_window_start() + cost > self.budget_end {
            return Ok(());
        }
        self.flushed_this_cycle = true;
        self.client.flush_bus()?;
        self.flushes += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;
    use std::time::Duration;

    use super::super::bus::{BusMaster, JointGoal};
    use super::super::config::BusConfig;
    use super::super::control_table::Model;
    use super::super::packet::Protocol;
    use super::super::protocol1;
    use super::super::transport::{Transport, TransportError};

    /// A pty-like transport on a scripted clock: `send` returns at once, `receive` hands out
    /// the scripted chunks at their times.
    struct Scripted {
        now: Duration,
        inbox: VecDeque<(Duration, Vec<u8>)>,
    }

    impl Transport for Scripted {
        fn send(&mut self, _bytes: &[u8]) -> Result<(), TransportError> {
            Ok(())
        }
        fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
            match self.inbox.front() {
                Some((at, bytes)) if *at <= self.now + timeout && bytes.len() <= buf.len() => {
                    self.now = self.now.max(*at);
                    buf[..bytes.len()].copy_from_slice(bytes);
                    let n = bytes.len();
                    self.inbox.pop_front();
                    Ok(n)
                }
                _ => {
                    self.now += timeout;
                    Ok(0)
                }
            }
        }
        fn discard_input(&mut self) -> Result<(), TransportError> {
            while self.inbox.front().is_some_and(|(at, _)| *at <= self.now) {
                self.inbox.pop_front();
            }
            Ok(())
        }
        fn baud(&self) -> u32 {
            1_000_000
        }
        fn now(&self) -> Duration {
            self.now
        }
        fn wait_until(&mut self, t: Duration) {
            self.now = self.now.max(t);
        }
        fn describe(&self) -> String {
            "scripted".into()
        }
    }

    fn status(position: u16) -> Vec<u8> {
        let mut data = vec![0u8; 8];
        data[..2].copy_from_slice(&position.to_le_bytes());
        let mut out = Vec::new();
        protocol1::encode_status(1, 0, &data, &mut out).expect("status encodes");
        out
    }

    #[test]
    fn a_reply_read_while_the_request_is_still_on_the_wire_is_stale() {
        // A late reply to an earlier READ arrives 10 µs into this cycle, while the SYNC_WRITE
        // and the READ are still on the wire; this READ's own reply comes after them.
        let inbox =
            VecDeque::from([(Duration::from_micros(10), status(100)), (Duration::from_micros(400), status(512))]);
        let config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, [1]);
        let mut bus = BusMaster::new(Scripted { now: Duration::ZERO, inbox }, config).expect("bus");
        let report = bus.cycle(&[JointGoal { position: 0.0, compliance: 0.2 }]).expect("cycle");
        assert_eq!(report.read_failures, 0);
        assert_eq!(bus.slots[0].raw.position, 512, "the stale reply must not pass for this one");
        assert_eq!(bus.client.stats().stale_bytes, 14);
        assert_eq!(report.bytes_received, 14);
    }
}
