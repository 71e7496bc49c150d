//! The emulated bus segment: N servos (and optionally the attitude sensor board,
//! [`super::imu_board`]) on one wire, as a pure state machine at logical time.
//!
//! Bytes go in with [`Chain::receive`] together with the time their last byte arrived; the
//! chain answers with [`Reply`]s that say when each reply starts on the wire (after the
//! servo's Return Delay Time, and for group reads after the previous servo's reply, as real
//! firmware does). Nothing here sleeps or reads a clock: [`super::EmulatedLink`] drives it at
//! logical time, [`super::serve()`] in real time. Guarantees: any byte sequence is handled
//! without panicking; the outcome depends only on the configuration, the seed and the
//! traffic.

use crate::dxl::control_table::{Model, Reg, protocol_register_of_baud, register_of_baud};
use crate::dxl::decoder::{DecodeEvent, Decoder};
use crate::dxl::imu::{IMU_MODEL_NUMBER, ImuReg};
use crate::dxl::packet::{
    BROADCAST_ID, Instruction, P1Error, P2ErrorCode, Protocol, bulk_read_entries, bulk_write_entries,
    sync_write_entries,
};
use crate::dxl::transport::{LatencyHistogram, wire_nanos};
use crate::dxl::{protocol1, protocol2};

use super::faults::{FaultConfig, Rng, corrupt};
use super::imu_board::{ImuBoard, ImuBoardConfig};
use super::servo::{Physics, Servo};

/// One servo of the chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ServoSpec {
    pub id: u8,
    pub model: Model,
}

/// Everything that defines an emulated chain.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChainConfig {
    pub protocol: Protocol,
    /// Line rate the servos are configured for (bit/s).
    pub baud: u32,
    pub servos: Vec<ServoSpec>,
    /// Initial Return Delay Time register (2 µs units); `None` = factory default (250).
    pub return_delay: Option<u8>,
    /// A gap longer than this between two bytes makes the servos drop a partial packet
    /// (the Protocol 1.0 e-manual says 100 ms). Until then a packet whose LEN byte was
    /// corrupted swallows the bytes after it, as on a real bus.
    #[serde(default = "default_packet_timeout_us")]
    pub packet_timeout_us: u64,
    pub faults: FaultConfig,
    /// The attitude sensor board on the chain, if any.
    #[serde(default)]
    pub imu: Option<ImuBoardConfig>,
}

impl ChainConfig {
    /// `n` servos of `model` with IDs 1..=n at `baud`, no faults.
    pub fn uniform(protocol: Protocol, model: Model, n: u8, baud: u32) -> ChainConfig {
        ChainConfig {
            protocol,
            baud,
            servos: (1..=n).map(|id| ServoSpec { id, model }).collect(),
            return_delay: None,
            packet_timeout_us: default_packet_timeout_us(),
            faults: FaultConfig::default(),
            imu: None,
        }
    }

    /// Checks the configuration; the error says what to change.
    pub fn validate(&self) -> Result<(), String> {
        if self.servos.is_empty() {
            return Err("the chain has no servos: give at least one (--servos N)".into());
        }
        let mut seen = std::collections::BTreeSet::new();
        for s in &self.servos {
            s.model.check_protocol(self.protocol)?;
            if s.id > self.protocol.max_servo_id() {
                return Err(format!(
                    "servo ID {} is above {} (the highest on Protocol {})",
                    s.id,
                    self.protocol.max_servo_id(),
                    self.protocol
                ));
            }
            if !seen.insert(s.id) {
                return Err(format!("servo ID {} appears twice", s.id));
            }
            if register_of_baud(s.model, self.baud).is_none() {
                return Err(format!("{} cannot run at {} baud: use e.g. 57600 or 1000000", s.model, self.baud));
            }
        }
        if let Some(board) = &self.imu {
            board.validate()?;
            if seen.contains(&board.id) {
                return Err(format!(
                    "the sensor board's ID {} is also a servo's: give it a free one (e.g. {})",
                    board.id,
                    crate::dxl::imu::IMU_DEFAULT_ID
                ));
            }
            if protocol_register_of_baud(self.protocol, self.baud).is_none() {
                return Err(format!(
                    "the sensor board cannot run at {} baud on Protocol {}: use e.g. 57600 or 1000000",
                    self.baud, self.protocol
                ));
            }
        }
        Ok(())
    }
}

fn default_packet_timeout_us() -> u64 {
    100_000
}

/// A reply to put on the wire, starting at `start_ns` (logical chain time).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reply {
    pub start_ns: u64,
    pub bytes: Vec<u8>,
}

/// Counters of what the chain saw and did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChainStats {
    pub instructions: u64,
    pub replies: u64,
    pub dropped_replies: u64,
    pub corrupted_bytes: u64,
    pub bad_packets: u64,
    /// Real-time serving only: replies handed over more than 100 µs after their due time
    /// (the host could not keep up), and the worst lateness.
    pub late_replies: u64,
    pub max_late_ns: u64,
    /// Real-time serving only: replies the transport would not take because the client is
    /// not reading (its input buffer is full). They are dropped, as a servo's bytes go out on
    /// a wire nobody listens to, and serving goes on.
    pub unsent_replies: u64,
    /// Received bytes that were not part of a good instruction packet (noise, bad packets,
    /// abandoned partial packets, headers announcing more than the servos' buffer).
    pub noise_bytes: u64,
    /// Real-time serving only: how late each reply was handed over after its due time.
    pub lateness: LatencyHistogram,
}

/// The chain.
pub struct Chain {
    protocol: Protocol,
    baud: u32,
    servos: Vec<Servo>,
    imu: Option<ImuBoard>,
    /// The Baud Rate register value that gives the chain's baud on the board.
    imu_baud_register: Option<u8>,
    decoder: Decoder,
    faults: FaultConfig,
    rng: Rng,
    time_ns: u64,
    /// Time up to which the servos' physics has been stepped (at most one
    /// [`MIN_PHYSICS_STEP_NS`] behind `time_ns`).
    physics_ns: u64,
    stats: ChainStats,
    scratch: Vec<u8>,
    packet_timeout_ns: u64,
    last_byte_ns: u64,
    /// The Baud Rate register value that gives the chain's baud, per model (in `Model::ALL`
    /// order): a servo listens only while its register holds it.
    baud_registers: [Option<u8>; 6],
}

/// Physics sub-step: keeps the first-order response accurate over long idle gaps.
const PHYSICS_STEP_NS: u64 = 2_000_000;
/// Shortest physics step.
const MIN_PHYSICS_STEP_NS: u64 = 2_000_000;

impl Chain {
    /// Builds the chain; the configuration must be valid ([`ChainConfig::validate`]).
    pub fn new(config: &ChainConfig) -> Result<Chain, String> {
        config.validate()?;
        let physics = Physics::for_protocol(config.protocol);
        let servos = config
            .servos
            .iter()
            .map(|s| {
                let baud_reg = register_of_baud(s.model, config.baud).unwrap_or(1);
                let mut servo = Servo::new(s.model, s.id, baud_reg, physics);
                if let Some(rdt) = config.return_delay {
                    servo.set(Reg::ReturnDelayTime, u32::from(rdt));
                }
                servo.forced_errors = config.faults.error_bits.get(&s.id).copied().unwrap_or(0);
                servo
            })
            .collect();
        let imu_baud_register = protocol_register_of_baud(config.protocol, config.baud);
        let imu = config.imu.as_ref().map(|c| {
            let mut board = ImuBoard::new(c, config.protocol, imu_baud_register.unwrap_or(1));
            if let Some(rdt) = config.return_delay {
                board.set(ImuReg::ReturnDelayTime, u32::from(rdt));
            }
            if config.faults.stale.contains(&c.id) {
                board.set_frozen(true, 0);
            }
            board
        });
        Ok(Chain {
            protocol: config.protocol,
            baud: config.baud,
            servos,
            imu,
            imu_baud_register,
            // Every servo hears every byte: the smallest receive buffer decides what is noise.
            decoder: Decoder::new(config.protocol)
                .firmware_mode()
                .with_max_packet_len(config.servos.iter().map(|s| s.model.receive_buffer_len()).min().unwrap_or(0)),
            faults: config.faults.clone(),
            rng: Rng::new(config.faults.seed),
            time_ns: 0,
            physics_ns: 0,
            stats: ChainStats::default(),
            scratch: Vec::with_capacity(64),
            packet_timeout_ns: config.packet_timeout_us.saturating_mul(1_000),
            last_byte_ns: 0,
            baud_registers: Model::ALL.map(|m| register_of_baud(m, config.baud)),
        })
    }

    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    pub fn baud(&self) -> u32 {
        self.baud
    }

    pub fn stats(&self) -> ChainStats {
        ChainStats { noise_bytes: self.decoder.stats().dropped_bytes, ..self.stats }
    }

    /// Longest instruction packet the chain takes (header to checksum): a header announcing
    /// more is dropped as noise at once.
    pub fn max_packet_len(&self) -> usize {
        self.decoder.max_packet_len()
    }

    /// Logical time the physics has reached.
    pub fn time_ns(&self) -> u64 {
        self.time_ns
    }

    /// The servos in chain order.
    pub fn servos(&self) -> &[Servo] {
        &self.servos
    }

    /// The sensor board, if the chain has one.
    pub fn imu_board(&self) -> Option<&ImuBoard> {
        self.imu.as_ref()
    }

    /// The sensor board, for changing its state in a test.
    pub fn imu_board_mut(&mut self) -> Option<&mut ImuBoard> {
        self.imu.as_mut()
    }

    /// Stops the board's sampling at the current logical time (its counter and values stand
    /// still, it still answers), or resumes it.
    pub fn set_imu_frozen(&mut self, frozen: bool) {
        let t = self.time_ns;
        if let Some(board) = &mut self.imu {
            board.set_frozen(frozen, t);
        }
    }

    /// The servo with `id`, for inspection or for changing its state in a test.
    pub fn servo_mut(&mut self, id: u8) -> Option<&mut Servo> {
        self.servos.iter_mut().find(|s| s.id() == id)
    }

    /// Makes a servo silent (or talkative again) at run time.
    pub fn set_silent(&mut self, id: u8, silent: bool) {
        self.faults.silent.retain(|&s| s != id);
        if silent {
            self.faults.silent.push(id);
        }
    }

    /// Records that a reply went out `late_ns` after its due time (real-time serving).
    pub fn note_lateness(&mut self, late_ns: u64) {
        if late_ns > 100_000 {
            self.stats.late_replies += 1;
        }
        self.stats.max_late_ns = self.stats.max_late_ns.max(late_ns);
        self.stats.lateness.record(late_ns);
    }

    /// Records that the transport would not take a reply (real-time serving): the client is
    /// not reading.
    pub fn note_unsent_reply(&mut self) {
        self.stats.unsent_replies += 1;
    }

    /// Advances the physics of every servo to `t_ns` (never backwards).
    pub fn advance_to(&mut self, t_ns: u64) {
        self.time_ns = self.time_ns.max(t_ns);
        // The physics lags by less than two milliseconds (a servo's present registers are that old,
        // as a real servo's internal sampling makes them): stepping it on every byte would cost
        // more than the rest of the bus.
        let mut stepped = false;
        while self.time_ns - self.physics_ns >= MIN_PHYSICS_STEP_NS {
            let dt = (self.time_ns - self.physics_ns).min(PHYSICS_STEP_NS);
            for servo in &mut self.servos {
                servo.advance(dt as f64 * 1e-9);
            }
            self.physics_ns += dt;
            stepped = true;
        }
        if stepped {
            for servo in &mut self.servos {
                servo.publish();
            }
        }
    }

    /// Corrupts bytes going out onto the wire according to the fault configuration.
    pub fn corrupt_outgoing(&mut self, bytes: &mut [u8]) {
        let hits = corrupt(bytes, self.faults.corrupt_byte_rate, &mut self.rng);
        self.stats.corrupted_bytes += hits as u64;
    }

    /// Feeds bytes whose last byte arrived at `end_ns`; returns the replies they cause, in
    /// wire order, each with its start time.
    pub fn receive(&mut self, bytes: &[u8], end_ns: u64) -> Vec<Reply> {
        self.advance_to(end_ns);
        let first_byte_ns = end_ns.saturating_sub(wire_nanos(bytes.len(), self.baud));
        if first_byte_ns.saturating_sub(self.last_byte_ns) > self.packet_timeout_ns {
            self.decoder.clear();
        }
        self.last_byte_ns = end_ns;
        let mut incoming = bytes.to_vec();
        let hits = corrupt(&mut incoming, self.faults.corrupt_byte_rate, &mut self.rng);
        self.stats.corrupted_bytes += hits as u64;
        self.decoder.push(&incoming);
        let mut replies = Vec::new();
        let mut wire_free = end_ns;
        loop {
            let (id, code, params) = match self.decoder.next_event() {
                None => break,
                Some(DecodeEvent::BadChecksum { .. }) => {
                    // Real servos drop a packet whose checksum fails; so do we.
                    self.stats.bad_packets += 1;
                    continue;
                }
                Some(DecodeEvent::Frame(f)) => (f.id, f.code, f.params.to_vec()),
            };
            let frame = crate::dxl::packet::Frame { id, code, params: &params };
            match Instruction::parse(self.protocol, &frame) {
                Ok(instruction) => {
                    self.stats.instructions += 1;
                    self.execute(id, &instruction, &mut wire_free, &mut replies);
                }
                Err(_) => {
                    self.stats.bad_packets += 1;
                    let error = match self.protocol {
                        Protocol::V1 => P1Error::INSTRUCTION,
                        Protocol::V2 => P2ErrorCode::Instruction as u8,
                    };
                    if let Some(index) = self.index_of(id) {
                        self.reply(index, error, None, &mut wire_free, &mut replies);
                    } else if self.imu_listens(id) {
                        self.imu_reply(error, None, &mut wire_free, &mut replies);
                    }
                }
            }
        }
        replies
    }

    fn index_of(&self, id: u8) -> Option<usize> {
        self.servos.iter().position(|s| s.id() == id && self.listens(s))
    }

    /// True if the sensor board has ID `id` and hears the bus (its baud register matches).
    fn imu_listens(&self, id: u8) -> bool {
        self.imu.as_ref().is_some_and(|b| b.id() == id && self.imu_baud_register == Some(b.get(ImuReg::BaudRate) as u8))
    }

    /// A servo whose baud register no longer matches the bus cannot hear it.
    fn listens(&self, servo: &Servo) -> bool {
        let model = Model::ALL.iter().position(|&m| m == servo.model()).unwrap_or(0);
        self.baud_registers[model] == Some(servo.get(Reg::BaudRate) as u8)
    }

    fn srl(&self, index: usize) -> u32 {
        self.servos[index].get(Reg::StatusReturnLevel)
    }

    /// Queues a reply from servo `index` unless it is silent or the reply is dropped. `data`
    /// is `Some((addr, len))` for read replies. Returns whether a reply went out.
    fn reply(
        &mut self,
        index: usize,
        instruction_error: u8,
        data: Option<(u16, u16)>,
        wire_free: &mut u64,
        replies: &mut Vec<Reply>,
    ) -> bool {
        let servo = &self.servos[index];
        let id = servo.id();
        if self.faults.silent.contains(&id) {
            return false;
        }
        self.scratch.clear();
        let mut error = instruction_error;
        if let Some((addr, len)) = data
            && let Err(e) = servo.read(addr, len, &mut self.scratch)
        {
            self.scratch.clear();
            error |= e.status_byte(self.protocol);
        }
        let error = servo.status_error(error);
        let rdt_ns = u64::from(servo.get(Reg::ReturnDelayTime)) * 2_000;
        self.put_on_wire(id, error, rdt_ns, wire_free, replies)
    }

    /// Queues a reply from the sensor board (see [`Chain::reply`]); its live registers are
    /// refreshed to the chain's time first.
    fn imu_reply(
        &mut self,
        instruction_error: u8,
        data: Option<(u16, u16)>,
        wire_free: &mut u64,
        replies: &mut Vec<Reply>,
    ) -> bool {
        let (protocol, t) = (self.protocol, self.time_ns);
        let Some(board) = &mut self.imu else {
            return false;
        };
        let id = board.id();
        if self.faults.silent.contains(&id) {
            return false;
        }
        board.refresh(t);
        self.scratch.clear();
        let mut error = instruction_error;
        if let Some((addr, len)) = data
            && let Err(e) = board.read(addr, len, &mut self.scratch)
        {
            self.scratch.clear();
            error |= e.status_byte(protocol);
        }
        let rdt_ns = u64::from(board.get(ImuReg::ReturnDelayTime)) * 2_000;
        self.put_on_wire(id, error, rdt_ns, wire_free, replies)
    }

    /// Encodes a status of `id` with `self.scratch` as data and queues it after `rdt_ns`,
    /// unless the fault injection drops it (bytes corrupted at its rate). Returns whether a
    /// reply went out.
    fn put_on_wire(&mut self, id: u8, error: u8, rdt_ns: u64, wire_free: &mut u64, replies: &mut Vec<Reply>) -> bool {
        let mut bytes = Vec::with_capacity(self.protocol.status_len(self.scratch.len()));
        let encoded = match self.protocol {
            Protocol::V1 => protocol1::encode_status(id, error, &self.scratch, &mut bytes),
            Protocol::V2 => protocol2::encode_status(id, error, &self.scratch, &mut bytes),
        };
        if encoded.is_err() {
            return false;
        }
        if self.rng.chance(self.faults.drop_reply_rate) {
            self.stats.dropped_replies += 1;
            return false;
        }
        self.corrupt_outgoing(&mut bytes);
        let start_ns = *wire_free + rdt_ns;
        *wire_free = start_ns + wire_nanos(bytes.len(), self.baud);
        self.stats.replies += 1;
        replies.push(Reply { start_ns, bytes });
        true
    }

    /// Runs one instruction addressed to `id`.
    fn execute(&mut self, id: u8, instruction: &Instruction<'_>, wire_free: &mut u64, replies: &mut Vec<Reply>) {
        let p = self.protocol;
        let broadcast = id == BROADCAST_ID;
        let targets: Vec<usize> = if broadcast {
            (0..self.servos.len()).filter(|&i| self.listens(&self.servos[i])).collect()
        } else {
            self.index_of(id).into_iter().collect()
        };
        match *instruction {
            Instruction::Ping => {
                for &i in &targets {
                    match p {
                        // P2 answers a broadcast PING too, servo after servo.
                        Protocol::V2 => self.ping_reply_v2(i, wire_free, replies),
                        Protocol::V1 if !broadcast => {
                            self.reply(i, 0, None, wire_free, replies);
                        }
                        Protocol::V1 => {}
                    }
                }
            }
            Instruction::Read { addr, len } => {
                for &i in targets.iter().filter(|_| !broadcast) {
                    if self.srl(i) >= 1 {
                        self.reply(i, 0, Some((addr, len)), wire_free, replies);
                    }
                }
            }
            Instruction::Write { addr, data } | Instruction::RegWrite { addr, data } => {
                let register = matches!(instruction, Instruction::RegWrite { .. });
                for &i in &targets {
                    // The level in force when the packet arrived decides the reply, also when
                    // the packet changes the level itself.
                    let level = self.srl(i);
                    let servo = &mut self.servos[i];
                    let result = if register { servo.reg_write(addr, data) } else { servo.write(addr, data) };
                    let error = result.err().map(|e| e.status_byte(p)).unwrap_or(0);
                    if !broadcast && level >= 2 {
                        self.reply(i, error, None, wire_free, replies);
                    }
                }
            }
            Instruction::Action => {
                for &i in &targets {
                    self.servos[i].action();
                    if !broadcast && self.srl(i) >= 2 {
                        self.reply(i, 0, None, wire_free, replies);
                    }
                }
            }
            Instruction::FactoryReset { mode } => {
                for &i in &targets {
                    if !broadcast && self.srl(i) >= 2 {
                        self.reply(i, 0, None, wire_free, replies);
                    }
                    self.servos[i].factory_reset(mode);
                    self.servos[i].power_up();
                }
            }
            Instruction::Reboot => {
                for &i in &targets {
                    if !broadcast && self.srl(i) >= 2 {
                        self.reply(i, 0, None, wire_free, replies);
                    }
                    self.servos[i].power_up();
                }
            }
            Instruction::Clear { .. } => {
                for &i in &targets {
                    if !broadcast && self.srl(i) >= 2 {
                        self.reply(i, 0, None, wire_free, replies);
                    }
                }
            }
            Instruction::SyncWrite { addr, len, data } => {
                for (sid, bytes) in sync_write_entries(len, data) {
                    if let Some(i) = self.index_of(sid) {
                        // SYNC_WRITE has no reply, so a refused write is silently ignored.
                        let _ = self.servos[i].write(addr, bytes);
                    }
                }
            }
            Instruction::SyncRead { addr, len, ids } => {
                let ids = ids.to_vec();
                self.group_read(ids.iter().map(|&sid| (sid, addr, len)), wire_free, replies);
            }
            Instruction::BulkRead { params } => {
                let entries: Vec<_> = bulk_read_entries(p, params).map(|e| (e.id, e.addr, e.len)).collect();
                self.group_read(entries.into_iter(), wire_free, replies);
            }
            Instruction::BulkWrite { params } => {
                for (sid, addr, bytes) in bulk_write_entries(params) {
                    if let Some(i) = self.index_of(sid) {
                        let _ = self.servos[i].write(addr, bytes);
                    }
                }
            }
        }
        self.execute_imu(id, instruction, wire_free, replies);
    }

    /// The sensor board's part of an instruction addressed to `id` (after the servos', so a
    /// broadcast PING is answered by the board last). It answers PING and READ (alone or in a
    /// group read, see [`Chain::group_read`]) and never a WRITE, like a servo at Status Return
    /// Level 1; it takes WRITE, SYNC_WRITE and BULK_WRITE entries for its ID, and FACTORY_RESET.
    fn execute_imu(&mut self, id: u8, instruction: &Instruction<'_>, wire_free: &mut u64, replies: &mut Vec<Reply>) {
        let Some(board_id) = self.imu.as_ref().map(ImuBoard::id) else {
            return;
        };
        if !self.imu_listens(board_id) {
            return;
        }
        let broadcast = id == BROADCAST_ID;
        let addressed = broadcast || id == board_id;
        match *instruction {
            Instruction::Ping if addressed => match self.protocol {
                Protocol::V2 => self.imu_ping_reply_v2(wire_free, replies),
                Protocol::V1 if !broadcast => {
                    self.imu_reply(0, None, wire_free, replies);
                }
                Protocol::V1 => {}
            },
            Instruction::Read { addr, len } if addressed && !broadcast => {
                self.imu_reply(0, Some((addr, len)), wire_free, replies);
            }
            Instruction::Write { addr, data } if addressed => self.imu_write(addr, data),
            Instruction::FactoryReset { mode } if addressed => {
                if let Some(board) = &mut self.imu {
                    board.factory_reset(mode);
                }
            }
            Instruction::SyncWrite { addr, len, data } => {
                for (_, bytes) in sync_write_entries(len, data).filter(|(sid, _)| *sid == board_id) {
                    self.imu_write(addr, bytes);
                }
            }
            Instruction::BulkWrite { params } => {
                for (_, addr, bytes) in bulk_write_entries(params).filter(|(sid, _, _)| *sid == board_id) {
                    self.imu_write(addr, bytes);
                }
            }
            _ => {}
        }
    }

    /// A write to the board: unanswered, and a refused one changes nothing.
    fn imu_write(&mut self, addr: u16, data: &[u8]) {
        if let Some(board) = &mut self.imu {
            let _ = board.write(addr, data);
        }
    }

    /// The board's Protocol 2.0 PING reply: model number and firmware version.
    fn imu_ping_reply_v2(&mut self, wire_free: &mut u64, replies: &mut Vec<Reply>) {
        let Some(board) = &self.imu else {
            return;
        };
        let id = board.id();
        if self.faults.silent.contains(&id) {
            return;
        }
        let [m0, m1] = IMU_MODEL_NUMBER.to_le_bytes();
        let firmware = board.get(ImuReg::FirmwareVersion) as u8;
        let rdt_ns = u64::from(board.get(ImuReg::ReturnDelayTime)) * 2_000;
        self.scratch.clear();
        self.scratch.extend_from_slice(&[m0, m1, firmware]);
        self.put_on_wire(id, 0, rdt_ns, wire_free, replies);
    }

    /// Group reads: each listed servo answers after the previous one's reply; a missing reply
    /// (absent, silent or dropped servo) stops the servos after it, as they wait for it.
    fn group_read(
        &mut self,
        entries: impl Iterator<Item = (u8, u16, u16)>,
        wire_free: &mut u64,
        replies: &mut Vec<Reply>,
    ) {
        for (sid, addr, len) in entries {
            // The sensor board's firmware answers group reads too.
            if self.imu_listens(sid) {
                if !self.imu_reply(0, Some((addr, len)), wire_free, replies) {
                    return;
                }
                continue;
            }
            let Some(i) = self.index_of(sid) else { return };
            // RX/DX-generation firmware has no BULK_READ (reference §1): it stays silent,
            // and so do the servos listed after it.
            if !self.servos[i].model().supports_group_read()
                || self.srl(i) < 1
                || !self.reply(i, 0, Some((addr, len)), wire_free, replies)
            {
                return;
            }
        }
    }

    fn ping_reply_v2(&mut self, index: usize, wire_free: &mut u64, replies: &mut Vec<Reply>) {
        // PING is answered whatever the status return level. Model number at 0 (2 bytes) and
        // firmware version at 6 are not contiguous: read them via a synthetic buffer.
        let servo = &self.servos[index];
        let model = servo.get(Reg::ModelNumber) as u16;
        let firmware = servo.get(Reg::FirmwareVersion) as u8;
        let id = servo.id();
        if self.faults.silent.contains(&id) {
            return;
        }
        let error = servo.status_error(0);
        let rdt_ns = u64::from(servo.get(Reg::ReturnDelayTime)) * 2_000;
        let [m0, m1] = model.to_le_bytes();
        self.scratch.clear();
        self.scratch.extend_from_slice(&[m0, m1, firmware]);
        self.put_on_wire(id, error, rdt_ns, wire_free, replies);
    }
}
