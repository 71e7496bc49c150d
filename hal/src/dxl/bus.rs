//! The bus master: logical-joint goals in, logical-joint states out, one cycle at a time.
//!
//! A cycle is one SYNC_WRITE of compliance and goal per register layout (one for a
//! homogeneous robot), then state read-back: BULK_READ (MX on 1.0) or SYNC_READ (X on 2.0)
//! for the servos whose firmware supports it, one READ per servo otherwise and for servos
//! that failed recently, following the [`ReadPolicy`]. Failed reads are retried within the
//! cycle; a servo that stops answering is marked lost and only retried every
//! `retry_lost_every` cycles, so the others go on. Guarantees: every wait has a deadline; a
//! cycle never panics whatever arrives; the joint mapping (pairs, reversal, offsets) is
//! applied in both directions.

use std::fmt;
use std::time::Duration;

use super::client::{Client, ClientError, FLUSH_LEN};
use super::config::{BusConfig, ReadPolicy};
use super::control_table::Model;
use super::decoder::DecodeEvent;
use super::health::{HardwareFlags, ServoHealth};
use super::layout::{Layout, RawState, decode_state, encode_goal};
use super::packet::{
    BROADCAST_ID, BulkReadEntry, Instruction, PacketError, Protocol, Status, StatusError,
    push_bulk_read,
};
use super::transport::{Transport, TransportError, wire_nanos, wire_time};

/// Goal of one logical joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGoal {
    /// rad.
    pub position: f64,
    /// 0 = stiffest … 1 = softest.
    pub compliance: f64,
}

/// State of one logical joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointState {
    /// rad.
    pub position: f64,
    /// rad/s.
    pub velocity: f64,
    /// Signed fraction of the joint's maximum torque.
    pub load: f64,
    /// V.
    pub voltage: f64,
    /// °C, the hotter servo of a pair.
    pub temperature: f64,
    /// Cycles since the state was last read (0 = read this cycle); `u32::MAX` = never.
    pub age_cycles: u32,
    /// Servos of this joint currently marked lost.
    pub lost_servos: u8,
    /// Hardware errors reported by the joint's servos in their latest replies.
    pub hardware: HardwareFlags,
}

/// What a cycle did, for timing and accounting.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CycleReport {
    /// Cycle number, from 1.
    pub cycle: u64,
    pub bytes_sent: u64,
    pub bytes_received: u64,
    /// Wire-time lower bound: all bytes at 10 bits each plus one return delay per reply.
    pub lower_bound: Duration,
    /// Time the cycle took on the transport's clock.
    pub elapsed: Duration,
    pub servos_read: usize,
    pub read_failures: usize,
    /// Servos not read because the period was used up (they are read first next cycle).
    pub deferred: usize,
}

/// Why the bus master could not start or run.
#[derive(Debug)]
pub enum BusError {
    Config(String),
    Transport(TransportError),
    Packet(PacketError),
    /// A servo failed its start-up configuration.
    Startup {
        id: u8,
        error: ClientError,
    },
    /// The servo at `id` is a different model than configured.
    WrongModel {
        id: u8,
        configured: Model,
        found: u16,
    },
    /// `cycle` was given the wrong number of goals.
    Goals {
        expected: usize,
        got: usize,
    },
}

impl fmt::Display for BusError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BusError::Config(e) => write!(f, "bus configuration: {e}"),
            BusError::Transport(e) => e.fmt(f),
            BusError::Packet(e) => e.fmt(f),
            BusError::Startup { id, error } => write!(f, "start-up of servo {id}: {error}"),
            BusError::WrongModel {
                id,
                configured,
                found,
            } => {
                let found_name = Model::from_model_number(*found)
                    .map(|m| m.name())
                    .unwrap_or("an unknown model");
                write!(
                    f,
                    "servo {id} is {found_name} (model number {found}) but the configuration says {configured}: fix the \
                     configuration or the servo's ID"
                )
            }
            BusError::Goals { expected, got } => {
                write!(f, "cycle needs {expected} joint goals, got {got}")
            }
        }
    }
}

impl std::error::Error for BusError {}

impl From<TransportError> for BusError {
    fn from(e: TransportError) -> Self {
        BusError::Transport(e)
    }
}

impl From<PacketError> for BusError {
    fn from(e: PacketError) -> Self {
        BusError::Packet(e)
    }
}

/// One servo as the bus master tracks it.
pub(crate) struct Slot {
    pub(crate) id: u8,
    pub(crate) model: Model,
    pub(crate) joint: usize,
    pub(crate) reversed: bool,
    pub(crate) offset: f64,
    pub(crate) raw: RawState,
    pub(crate) last_ok_cycle: Option<u64>,
    pub(crate) health: ServoHealth,
    /// P2 alert bit seen: read Hardware Error Status this cycle.
    pub(crate) alert: bool,
    /// The last read attempt got no reply at all: keep the servo out of group reads (it
    /// would stop the servos after it) until it answers a single READ.
    pub(crate) missing: bool,
}

/// How one expected reply of an exchange ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Waiting,
    Ok,
    Failed,
    Missing,
}

/// The bus master.
pub struct BusMaster<T: Transport> {
    pub(crate) client: Client<T>,
    pub(crate) config: BusConfig,
    pub(crate) slots: Vec<Slot>,
    /// Slot indices per distinct write layout, in configuration order.
    write_groups: Vec<(Layout, Vec<usize>)>,
    cycle: u64,
    rotate_next: usize,
    params: Vec<u8>,
    plan: Vec<usize>,
    outcomes: Vec<Outcome>,
    ok: Vec<bool>,
    /// Read (successfully or not) this cycle; planned but unattempted servos were deferred
    /// because the period was used up.
    attempted: Vec<bool>,
    /// Where the next cycle's plan starts (the first servo deferred last time).
    resume_at: usize,
    /// End of this cycle's time budget on the transport clock.
    budget_end: Duration,
    /// Transactions in a row that received no byte at all.
    silent_streak: u32,
    flushed_this_cycle: bool,
    flushes: u64,
    replies: u64,
    pub(crate) missing_at_start: Vec<u8>,
    pub(crate) startup_problems: Vec<(u8, String)>,
}

impl<T: Transport> BusMaster<T> {
    /// Builds the master without talking to the bus (start-up is [`BusMaster::start`]).
    pub(crate) fn new(transport: T, config: BusConfig) -> Result<BusMaster<T>, BusError> {
        config.validate().map_err(BusError::Config)?;
        let mut client = Client::new(transport, config.protocol);
        client.margin = Duration::from_micros(u64::from(config.reply_margin_us));
        client.return_delay = Duration::from_micros(2 * u64::from(config.return_delay));
        let mut slots = Vec::new();
        for (joint, j) in config.joints.iter().enumerate() {
            for s in &j.servos {
                slots.push(Slot {
                    id: s.id,
                    model: s.model,
                    joint,
                    reversed: s.reversed,
                    offset: s.offset,
                    raw: RawState::default(),
                    last_ok_cycle: None,
                    health: ServoHealth::default(),
                    alert: false,
                    missing: false,
                });
            }
        }
        let mut write_groups: Vec<(Layout, Vec<usize>)> = Vec::new();
        for (i, slot) in slots.iter().enumerate() {
            let layout = Layout::of(slot.model);
            match write_groups
                .iter_mut()
                .find(|(l, _)| l.write_addr == layout.write_addr && l.write_len == layout.write_len)
            {
                Some((_, members)) => members.push(i),
                None => write_groups.push((layout, vec![i])),
            }
        }
        let n = slots.len();
        Ok(BusMaster {
            client,
            config,
            slots,
            write_groups,
            cycle: 0,
            rotate_next: 0,
            params: Vec::with_capacity(512),
            plan: Vec::with_capacity(n),
            outcomes: Vec::with_capacity(n),
            ok: vec![false; n],
            attempted: vec![false; n],
            resume_at: 0,
            budget_end: Duration::ZERO,
            silent_streak: 0,
            flushed_this_cycle: false,
            flushes: 0,
            replies: 0,
            missing_at_start: Vec::new(),
            startup_problems: Vec::new(),
        })
    }

    pub fn config(&self) -> &BusConfig {
        &self.config
    }

    pub fn transport(&self) -> &T {
        self.client.transport()
    }

    pub fn transport_mut(&mut self) -> &mut T {
        self.client.transport_mut()
    }

    pub fn into_transport(self) -> T {
        self.client.into_transport()
    }

    /// Cycles run so far.
    pub fn cycles(&self) -> u64 {
        self.cycle
    }

    /// Servos that did not answer at start-up (they start as lost).
    pub fn missing_at_start(&self) -> &[u8] {
        &self.missing_at_start
    }

    /// Why each servo in [`BusMaster::missing_at_start`] failed its start-up.
    pub fn startup_problems(&self) -> &[(u8, String)] {
        &self.startup_problems
    }

    /// Health of every servo, in configuration order.
    pub fn health(&self) -> impl Iterator<Item = (u8, &ServoHealth)> {
        self.slots.iter().map(|s| (s.id, &s.health))
    }

    /// Health of one servo.
    pub fn servo_health(&self, id: u8) -> Option<&ServoHealth> {
        self.slots.iter().find(|s| s.id == id).map(|s| &s.health)
    }

    /// Decoder counters of the reply direction (noise dropped, checksum errors).
    pub fn decoder_stats(&self) -> super::decoder::DecoderStats {
        self.client.decoder.stats()
    }

    /// Runs one cycle: writes `goals` (one per joint, configuration order), reads states back.
    pub fn cycle(&mut self, goals: &[JointGoal]) -> Result<CycleReport, BusError> {
        if goals.len() != self.config.joints.len() {
            return Err(BusError::Goals {
                expected: self.config.joints.len(),
                got: goals.len(),
            });
        }
        self.cycle += 1;
        let start = self.client.transport.now();
        let (sent0, received0, replies0) = (
            self.client.stats.sent,
            self.client.stats.received,
            self.replies,
        );
        self.budget_end = start + Duration::from_micros(u64::from(self.config.period_us));
        self.write_goals(goals)?;
        self.plan_reads();
        self.ok.iter_mut().for_each(|ok| *ok = false);
        self.attempted.iter_mut().for_each(|a| *a = false);
        self.flushed_this_cycle = false;
        self.read_states()?;
        let (mut failures, mut read, mut deferred) = (0, 0, None);
        for k in 0..self.plan.len() {
            let i = self.plan[k];
            if !self.attempted[i] {
                deferred.get_or_insert(i);
                continue;
            }
            read += 1;
            let ok = self.ok[i];
            failures += usize::from(!ok);
            if ok {
                self.slots[i].last_ok_cycle = Some(self.cycle);
            }
            self.slots[i].health.end_cycle(ok, self.config.lost_after);
        }
        let deferred_count = self.plan.len() - read;
        if let Some(first) = deferred {
            self.resume_at = first;
        }
        let bytes_sent = self.client.stats.sent - sent0;
        let bytes_received = self.client.stats.received - received0;
        let baud = self.client.transport.baud();
        let rdt_ns = (self.replies - replies0) * 2_000 * u64::from(self.config.return_delay);
        let lower = wire_nanos((bytes_sent + bytes_received) as usize, baud) + rdt_ns;
        Ok(CycleReport {
            cycle: self.cycle,
            bytes_sent,
            bytes_received,
            lower_bound: Duration::from_nanos(lower),
            elapsed: self.client.transport.now().saturating_sub(start),
            servos_read: read,
            read_failures: failures,
            deferred: deferred_count,
        })
    }

    /// Waits on the transport's clock until the next period boundary after cycle start
    /// `started` (a convenience for loops; the runtime has its own scheduler).
    pub fn wait_for_period(&mut self, started: Duration) {
        let next = started + Duration::from_micros(u64::from(self.config.period_us));
        self.client.transport.wait_until(next);
    }

    fn write_goals(&mut self, goals: &[JointGoal]) -> Result<(), BusError> {
        for g in 0..self.write_groups.len() {
            let (layout, _) = self.write_groups[g];
            self.params.clear();
            for k in 0..self.write_groups[g].1.len() {
                let slot = &self.slots[self.write_groups[g].1[k]];
                let goal = goals[slot.joint];
                let sign = if slot.reversed { -1.0 } else { 1.0 };
                let raw_goal = slot
                    .model
                    .position_to_raw(sign * goal.position + slot.offset);
                let compliance = self.config.compliance.to_raw(slot.model, goal.compliance);
                self.params.push(slot.id);
                encode_goal(slot.model, compliance, raw_goal, &mut self.params);
            }
            self.client.tx.clear();
            Instruction::SyncWrite {
                addr: layout.write_addr,
                len: layout.write_len,
                data: &self.params,
            }
            .encode(self.config.protocol, BROADCAST_ID, &mut self.client.tx)?;
            self.client.send_tx()?;
        }
        Ok(())
    }

    /// Chooses this cycle's servos: the policy's share of the present ones plus lost servos
    /// whose (staggered) retry is due.
    fn plan_reads(&mut self) {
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
    fn fits(&self, tx_len: usize, replies: usize, data_len: usize) -> bool {
        let reply_bytes = replies * self.config.protocol.status_len(data_len);
        let worst = wire_time(tx_len + reply_bytes, self.client.transport.baud())
            + self.client.return_delay * replies as u32
            + self.client.margin;
        self.client.reply_window_start() + worst <= self.budget_end
    }

    fn read_states(&mut self) -> Result<(), BusError> {
        // Group read for the servos whose firmware supports it (one layout), except those
        // that recently did not answer at all.
        let mut group: Vec<usize> = Vec::new();
        let mut group_layout = None;
        for &i in &self.plan {
            let s = &self.slots[i];
            if s.model.supports_group_read() && !s.missing && !s.health.lost {
                let layout = Layout::of(s.model);
                if group_layout.is_none_or(|l: Layout| {
                    l.read_addr == layout.read_addr && l.read_len == layout.read_len
                }) {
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
                let first_missing = self
                    .outcomes
                    .iter()
                    .position(|o| *o == Outcome::Missing)
                    .filter(|_| anyone);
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
                let tries = if self.attempted[i] {
                    self.config.retries
                } else {
                    1 + self.config.retries
                };
                singles_budget.push((i, tries));
            }
        }
        for (i, tries) in singles_budget {
            for _ in 0..tries {
                let layout = Layout::of(self.slots[i].model);
                self.client.tx.clear();
                Instruction::Read {
                    addr: layout.read_addr,
                    len: layout.read_len,
                }
                .encode(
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
                    BulkReadEntry {
                        id,
                        addr: layout.read_addr,
                        len: layout.read_len,
                    },
                ),
                Protocol::V2 => self.params.push(id),
            }
        }
        self.client.tx.clear();
        let instruction = match self.config.protocol {
            Protocol::V1 => Instruction::BulkRead {
                params: &self.params,
            },
            Protocol::V2 => Instruction::SyncRead {
                addr: layout.read_addr,
                len: layout.read_len,
                ids: &self.params,
            },
        };
        instruction.encode(self.config.protocol, BROADCAST_ID, &mut self.client.tx)?;
        if !self.fits(
            self.client.tx.len(),
            members.len(),
            usize::from(layout.read_len),
        ) {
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
        Instruction::Read { addr: 70, len: 1 }.encode(
            self.config.protocol,
            id,
            &mut self.client.tx,
        )?;
        let was_ok = self.ok[i];
        // Reuse the exchange machinery with a one-byte data block; it must not clobber the
        // state just read, so it is decoded separately here.
        self.send_and_collect(&[i], 1, |slot, data| {
            slot.health
                .note_flags(HardwareFlags::from_hardware_error_status(data[0]));
        })?;
        self.ok[i] = was_ok;
        Ok(())
    }

    /// Sends `client.tx` and collects state replies of `data_len` bytes from `expected`.
    fn exchange(&mut self, expected: &[usize], data_len: usize) -> Result<(), BusError> {
        self.send_and_collect(expected, data_len, |slot, data| {
            slot.raw = decode_state(slot.model, data);
            slot.health.reads_ok += 1;
        })
    }

    /// The reply loop shared by state and status reads: deadline from the expected bytes,
    /// replies matched by ID, noise and strays skipped, outcomes in `self.outcomes`.
    fn send_and_collect(
        &mut self,
        expected: &[usize],
        data_len: usize,
        mut store: impl FnMut(&mut Slot, &[u8]),
    ) -> Result<(), BusError> {
        let protocol = self.config.protocol;
        self.outcomes.clear();
        self.outcomes.resize(expected.len(), Outcome::Waiting);
        self.client.send_tx()?;
        let reply_len = protocol.status_len(data_len);
        let baud = self.client.transport.baud();
        let n = expected.len() as u32;
        let window = self.client.reply_window_start();
        let deadline = window
            + wire_time(reply_len * expected.len(), baud)
            + self.client.return_delay * n
            + self.client.margin;
        // Replies follow each other back to back; once the wire has been quiet for longer
        // than one reply needs, no more are coming (a group read stopped at a silent servo,
        // or nobody heard the request), so stop waiting early.
        let quiet_limit =
            wire_time(reply_len, baud) + self.client.return_delay + self.client.margin;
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
                    .position(|(&i, o)| *o == Outcome::Waiting && self.slots[i].id == id)
                    .or_else(|| {
                        status
                            .is_none()
                            .then(|| self.outcomes.iter().position(|o| *o == Outcome::Waiting))
                            .flatten()
                    });
                let Some(k) = k else {
                    self.client.stats.stray_frames += 1;
                    continue;
                };
                remaining -= 1;
                self.replies += 1;
                let i = expected[k];
                let slot = &mut self.slots[i];
                let Some((error, len)) = status else {
                    slot.health.checksum_errors += 1;
                    self.outcomes[k] = Outcome::Failed;
                    continue;
                };
                slot.health.note_status(error);
                if let StatusError::V2(e) = error {
                    slot.alert = e.alert();
                    if !e.alert() {
                        slot.health.flags = HardwareFlags::default();
                    }
                }
                if error.rejected_instruction() || len != data_len {
                    slot.health.bad_replies += 1;
                    self.outcomes[k] = Outcome::Failed;
                    continue;
                }
                store(slot, &data[..len]);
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
            let want = (remaining * reply_len)
                .saturating_sub(self.client.decoder.pending())
                .clamp(1, self.client.rx.len());
            let got = self
                .client
                .transport
                .receive(&mut self.client.rx[..want], deadline - now)?;
            self.client.stats.received += got as u64;
            self.client.decoder.push(&self.client.rx[..got]);
            if got > 0 {
                last_activity = self.client.transport.now();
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

    /// Bus flushes sent so far (see `flush_bus`).
    pub fn flushes(&self) -> u64 {
        self.flushes
    }

    /// The state of every logical joint, in configuration order.
    pub fn joint_states(&self) -> Vec<JointState> {
        let mut out = Vec::with_capacity(self.config.joints.len());
        self.joint_states_into(&mut out);
        out
    }

    /// Like [`BusMaster::joint_states`] into a reused buffer (no allocation once sized).
    pub fn joint_states_into(&self, out: &mut Vec<JointState>) {
        out.clear();
        out.resize(
            self.config.joints.len(),
            JointState {
                age_cycles: u32::MAX,
                ..JointState::default()
            },
        );
        let mut counted = vec![0u8; self.config.joints.len()];
        for slot in &self.slots {
            let j = &mut out[slot.joint];
            j.lost_servos += u8::from(slot.health.lost);
            j.hardware = j.hardware.union(slot.health.flags);
            let Some(ok_cycle) = slot.last_ok_cycle else {
                continue;
            };
            let age = u32::try_from(self.cycle - ok_cycle).unwrap_or(u32::MAX);
            let sign = if slot.reversed { -1.0 } else { 1.0 };
            let m = slot.model;
            let position = sign * (m.position_from_raw(slot.raw.position) - slot.offset);
            let velocity = sign * m.speed_from_raw(slot.raw.speed);
            let load = sign * m.load_from_raw(slot.raw.load);
            let voltage = m.voltage_from_raw(slot.raw.voltage);
            let temperature = m.temperature_from_raw(slot.raw.temperature);
            let c = &mut counted[slot.joint];
            // Position and velocity from the freshest servo (the master on ties, as it comes
            // first); load and voltage averaged over the pair; temperature the hotter one.
            if *c == 0 || age < j.age_cycles {
                j.position = position;
                j.velocity = velocity;
                j.age_cycles = age;
            }
            let n = f64::from(*c);
            j.load = (j.load * n + load) / (n + 1.0);
            j.voltage = (j.voltage * n + voltage) / (n + 1.0);
            j.temperature = if *c == 0 {
                temperature
            } else {
                j.temperature.max(temperature)
            };
            *c += 1;
        }
    }
}
