//! The bus master: logical-joint goals in, logical-joint states out, one cycle at a time.
//!
//! A cycle is one SYNC_WRITE of compliance and goal per register layout (one for a
//! homogeneous robot), then state read-back: BULK_READ (MX on 1.0) or SYNC_READ (X on 2.0)
//! for the servos whose firmware supports it, one READ per servo otherwise and for servos
//! that failed recently, following the [`ReadPolicy`](super::config::ReadPolicy). Failed reads are retried within the
//! cycle; a servo that stops answering is marked lost and only retried every
//! `retry_lost_every` cycles, so the others go on. Guarantees: every wait has a deadline; a
//! cycle never panics whatever arrives; the joint mapping (pairs, reversal, offsets) is
//! applied in both directions. A bus with an attitude sensor board ([`BusConfig::imu_id`]) reads
//! it in every cycle too, before the servos ([`super::imu_read`]).

use std::fmt;
use std::time::Duration;

use super::client::{Client, ClientError};
use super::config::BusConfig;
use super::control_table::Model;
use super::health::{HardwareFlags, ServoHealth};
use super::imu::IMU_MODEL_NUMBER;
use super::imu_read::ImuSlot;
use super::layout::{Layout, RawState, encode_goal};
use super::packet::{BROADCAST_ID, Instruction, PacketError};
use super::transport::{Transport, TransportError, wire_nanos};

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
    /// The sensor board was read this cycle (false without a board, while it is lost and not
    /// due for a retry, or when the period had no room left).
    pub imu_read: bool,
    /// …and gave no good reply.
    pub imu_failed: bool,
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
    /// The device at the sensor board's ID is not the board.
    NotImuBoard {
        id: u8,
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
            BusError::WrongModel { id, configured, found } => {
                let found_name = Model::from_model_number(*found).map(|m| m.name()).unwrap_or("an unknown model");
                write!(
                    f,
                    "servo {id} is {found_name} (model number {found}) but the configuration says {configured}: fix the \
                     configuration or the servo's ID"
                )
            }
            BusError::NotImuBoard { id, found } => {
                let found_name = Model::from_model_number(*found).map(|m| m.name()).unwrap_or("an unknown device");
                write!(
                    f,
                    "the device at ID {id} is {found_name} (model number {found}), not the attitude sensor board \
                     (model number {IMU_MODEL_NUMBER}): fix `imu_id` in the configuration or the board's ID"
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
pub(crate) enum Outcome {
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
    /// The sensor board, if configured; in `ok`/`attempted`/`outcomes` it is index
    /// `slots.len()` (see [`BusMaster::imu_index`]).
    pub(crate) imu: Option<ImuSlot>,
    /// Slot indices per distinct write layout, in configuration order.
    pub(crate) write_groups: Vec<(Layout, Vec<usize>)>,
    pub(crate) cycle: u64,
    pub(crate) rotate_next: usize,
    pub(crate) params: Vec<u8>,
    pub(crate) plan: Vec<usize>,
    pub(crate) outcomes: Vec<Outcome>,
    pub(crate) ok: Vec<bool>,
    /// Read (successfully or not) this cycle; planned but unattempted servos were deferred
    /// because the period was used up.
    pub(crate) attempted: Vec<bool>,
    /// Where the next cycle's plan starts (the first servo deferred last time).
    pub(crate) resume_at: usize,
    /// End of this cycle's time budget on the transport clock.
    pub(crate) budget_end: Duration,
    /// Transactions in a row that received no byte at all.
    pub(crate) silent_streak: u32,
    pub(crate) flushed_this_cycle: bool,
    pub(crate) flushes: u64,
    pub(crate) replies: u64,
    pub(crate) missing_at_start: Vec<u8>,
    pub(crate) startup_problems: Vec<(u8, String)>,
    /// Why the sensor board did not get through start-up (it starts as lost).
    pub(crate) imu_startup_problem: Option<String>,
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
        let imu = config.imu_id.map(ImuSlot::new);
        let devices = n + usize::from(imu.is_some());
        Ok(BusMaster {
            client,
            config,
            slots,
            imu,
            write_groups,
            cycle: 0,
            rotate_next: 0,
            params: Vec::with_capacity(512),
            plan: Vec::with_capacity(n),
            outcomes: Vec::with_capacity(n),
            ok: vec![false; devices],
            attempted: vec![false; devices],
            resume_at: 0,
            budget_end: Duration::ZERO,
            silent_streak: 0,
            flushed_this_cycle: false,
            flushes: 0,
            replies: 0,
            missing_at_start: Vec::new(),
            startup_problems: Vec::new(),
            imu_startup_problem: None,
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

    /// Why the sensor board failed its start-up, if it did (it starts as lost, as a servo).
    pub fn imu_startup_problem(&self) -> Option<&str> {
        self.imu_startup_problem.as_deref()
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
            return Err(BusError::Goals { expected: self.config.joints.len(), got: goals.len() });
        }
        self.cycle += 1;
        let start = self.client.transport.now();
        let (sent0, received0, replies0) = (self.client.stats.sent, self.client.stats.received, self.replies);
        self.budget_end = start + Duration::from_micros(u64::from(self.config.period_us));
        self.write_goals(goals)?;
        self.plan_reads();
        self.ok.iter_mut().for_each(|ok| *ok = false);
        self.attempted.iter_mut().for_each(|a| *a = false);
        self.flushed_this_cycle = false;
        // The board first: its reading matters every cycle, and servos that do not fit the
        // period are deferred to the next one, the board is not.
        self.read_imu()?;
        self.read_states()?;
        let (imu_read, imu_failed) = self.end_imu_cycle();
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
            imu_read,
            imu_failed,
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
                let raw_goal = slot.model.position_to_raw(sign * goal.position + slot.offset);
                let compliance = self.config.compliance.to_raw(slot.model, goal.compliance);
                self.params.push(slot.id);
                encode_goal(slot.model, compliance, raw_goal, &mut self.params);
            }
            self.client.tx.clear();
            Instruction::SyncWrite { addr: layout.write_addr, len: layout.write_len, data: &self.params }.encode(
                self.config.protocol,
                BROADCAST_ID,
                &mut self.client.tx,
            )?;
            self.client.send_tx()?;
        }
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
        out.resize(self.config.joints.len(), JointState { age_cycles: u32::MAX, ..JointState::default() });
        // The slots of one joint are consecutive (built joint by joint), so counting the servos
        // of a joint needs no table: no allocation per cycle.
        let (mut run_joint, mut counted) = (usize::MAX, 0u8);
        for slot in &self.slots {
            debug_assert!(run_joint == usize::MAX || slot.joint >= run_joint, "slots are in joint order");
            if slot.joint != run_joint {
                (run_joint, counted) = (slot.joint, 0);
            }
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
            let c = &mut counted;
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
            j.temperature = if *c == 0 { temperature } else { j.temperature.max(temperature) };
            *c += 1;
        }
    }
}
