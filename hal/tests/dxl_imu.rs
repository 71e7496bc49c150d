//! The attitude sensor board on the bus, at logical time: the bus master reads what the emulated
//! board was told, every cycle, on both protocols; a board that stops answering, whose samples
//! stop, that flags a fault or saturates is counted and its newest good reading kept; anything
//! at all in place of its reply never panics and never costs a servo its read. And the emulated
//! board itself: its control table on the chain, group reads, determinism.

use std::collections::VecDeque;
use std::time::Duration;

use nbh_hal::dxl::emulator::{ChainConfig, EmulatedLink, FaultConfig, ImuBoardConfig, ServoSpec};
use nbh_hal::dxl::imu::{
    IMU_LIVE_ADDR, IMU_LIVE_LEN, ImuReg, STANDARD_GRAVITY, accel_from_raw, gyro_from_raw, imu_status,
};
use nbh_hal::dxl::packet::{BulkReadEntry, push_bulk_read};
use nbh_hal::dxl::{
    BROADCAST_ID, BusConfig, BusMaster, Client, ClientError, DecodeEvent, Decoder, ImuSample, Instruction, JointGoal,
    Model, Protocol, Status, Transport, TransportError, protocol1, protocol2,
};
use proptest::prelude::*;

const BOARD: u8 = 200;

fn chain(protocol: Protocol, model: Model, board: Option<ImuBoardConfig>) -> ChainConfig {
    ChainConfig { imu: board, ..ChainConfig::uniform(protocol, model, 4, 1_000_000) }
}

fn bus_config(protocol: Protocol, model: Model) -> BusConfig {
    BusConfig { imu_id: Some(BOARD), ..BusConfig::uniform(protocol, 1_000_000, model, 1..=4) }
}

fn start(chain: &ChainConfig, model: Model) -> BusMaster<EmulatedLink> {
    let link = EmulatedLink::new(chain).expect("chain");
    BusMaster::start(link, bus_config(chain.protocol, model)).expect("start")
}

const GOALS: [JointGoal; 4] = [JointGoal { position: 0.1, compliance: 0.2 }; 4];

/// One cycle and the wait to the next period; the report.
fn cycle<T: Transport>(bus: &mut BusMaster<T>) -> nbh_hal::dxl::CycleReport {
    let start = bus.transport().now();
    let report = bus.cycle(&GOALS).expect("cycle");
    bus.wait_for_period(start);
    report
}

#[test]
fn the_bus_master_reads_what_the_board_measures_every_cycle_on_both_protocols() {
    for (protocol, model) in [(Protocol::V1, Model::Dx117), (Protocol::V1, Model::Mx64), (Protocol::V2, Model::Xm430)] {
        let board = ImuBoardConfig { rate_deg_s: [12.5, -3.0], ..ImuBoardConfig::exact(BOARD, 10.0, -5.0) };
        let mut bus = start(&chain(protocol, model, Some(board)), model);
        assert_eq!(bus.imu_startup_problem(), None);
        // Start-up gave the board the bus's return delay.
        let on_chain = bus.transport().chain().imu_board().expect("board");
        assert_eq!(on_chain.get(ImuReg::ReturnDelayTime), 0, "{model}");
        // What the board was told, in its units: −sin 10° g = −174 mg, cos 10° sin −5° g = −86 mg.
        let (ax, ay) = (accel_from_raw(-174).0, accel_from_raw(-86).0);
        let (gx, gy) = (gyro_from_raw(1250).0, gyro_from_raw(-300).0);
        let mut counters = Vec::new();
        for n in 1..=20u64 {
            let report = cycle(&mut bus);
            assert!(report.imu_read && !report.imu_failed, "{model}: {report:?}");
            assert_eq!(report.read_failures, 0, "{model}: the servos are read as before");
            let imu = bus.imu().expect("a board");
            let reading = imu.reading.expect("a reading");
            assert_eq!(reading.accel, [ax, ay], "{model}");
            assert_eq!(reading.gyro, [gx, gy], "{model}");
            assert!((reading.accel_g()[0] + 0.174).abs() < 1e-12);
            assert!(!reading.saturated.any() && !reading.sensor_fault);
            assert_eq!((imu.age_cycles, imu.sample_cycle), (0, Some(n)));
            assert_eq!((imu.health.bus.reads_ok, imu.health.new_samples), (n, n));
            assert!(!imu.health.stale);
            counters.push(reading.counter);
        }
        // A new sample every 2 ms of logical time: 6 per 12 ms cycle.
        assert!(counters.windows(2).all(|w| w[1] == w[0].wrapping_add(6)), "{model}: {counters:?}");
    }
}

#[test]
fn a_board_that_stops_answering_is_counted_and_its_last_reading_kept() {
    let mut bus = start(&chain(Protocol::V1, Model::Rx64, Some(ImuBoardConfig::default())), Model::Rx64);
    for _ in 0..10 {
        cycle(&mut bus);
    }
    let before = bus.imu().expect("board");
    bus.transport_mut().chain_mut().set_silent(BOARD, true);
    let mut read = 0;
    for n in 1..=60u32 {
        let report = cycle(&mut bus);
        assert_eq!(report.read_failures, 0, "the servos go on");
        read += usize::from(report.imu_read);
        assert_eq!(report.imu_failed, report.imu_read);
        let imu = bus.imu().expect("board");
        assert_eq!(imu.reading, before.reading, "the newest good reading stays");
        assert_eq!(imu.age_cycles, n, "and ages");
    }
    let health = bus.imu().expect("board").health.bus;
    assert!(health.lost && health.lost_events == 1, "{health:?}");
    // Five cycles of two attempts each, then one attempt per retry every 25 cycles.
    assert_eq!(read, 5 + 2, "{health:?}");
    assert_eq!(health.timeouts, 10 + 2 * 2);
    bus.transport_mut().chain_mut().set_silent(BOARD, false);
    for _ in 0..25 {
        cycle(&mut bus);
    }
    let imu = bus.imu().expect("board");
    assert!(!imu.health.bus.lost && imu.health.bus.recoveries == 1, "{:?}", imu.health);
    assert_eq!(imu.age_cycles, 0);
}

#[test]
fn a_board_that_never_answers_starts_lost_or_stops_a_strict_start() {
    let mut faults = FaultConfig::parse("silent=200").expect("faults");
    faults.seed = 3;
    let config = ChainConfig { faults, ..chain(Protocol::V2, Model::Xm430, Some(ImuBoardConfig::default())) };
    let mut bus = start(&config, Model::Xm430);
    assert!(bus.imu_startup_problem().is_some_and(|p| p.contains("200")), "{:?}", bus.imu_startup_problem());
    assert!(bus.missing_at_start().is_empty(), "the servos all answered");
    for _ in 0..30 {
        let report = cycle(&mut bus);
        assert_eq!(report.read_failures, 0);
    }
    let imu = bus.imu().expect("board");
    assert_eq!((imu.reading, imu.age_cycles), (None, u32::MAX));
    assert!(imu.health.bus.lost);
    let strict = BusConfig { require_all: true, ..bus_config(Protocol::V2, Model::Xm430) };
    let err = BusMaster::start(EmulatedLink::new(&config).expect("chain"), strict).err().map(|e| e.to_string());
    assert!(err.is_some_and(|e| e.contains("servo 200 did not answer")), "strict start-up");
}

#[test]
fn a_servo_at_the_boards_id_stops_start_up_with_both_names() {
    let mut config = chain(Protocol::V1, Model::Rx64, None);
    config.servos.push(ServoSpec { id: BOARD, model: Model::Rx64 });
    let err = BusMaster::start(EmulatedLink::new(&config).expect("chain"), bus_config(Protocol::V1, Model::Rx64))
        .err()
        .map(|e| e.to_string())
        .expect("refused");
    assert!(err.contains("ID 200 is RX-64") && err.contains("not the attitude sensor board"), "{err}");
}

#[test]
fn a_stale_sample_counter_is_a_fault_that_clears_when_samples_resume() {
    let mut bus = start(&chain(Protocol::V1, Model::Mx28, Some(ImuBoardConfig::default())), Model::Mx28);
    for _ in 0..3 {
        cycle(&mut bus);
    }
    bus.transport_mut().chain_mut().set_imu_frozen(true);
    let frozen_from = bus.cycles();
    let mut became_stale = None;
    for _ in 0..12 {
        assert!(!cycle(&mut bus).imu_failed, "a stale board still answers");
        let imu = bus.imu().expect("board");
        if imu.health.stale && became_stale.is_none() {
            became_stale = Some(bus.cycles());
        }
    }
    // The first cycle after freezing reads the last new sample (taken before the freeze's time
    // or at it), then five cycles of the same counter make it stale.
    let stale_at = became_stale.expect("stale") - frozen_from;
    assert!((5..=6).contains(&stale_at), "stale after {stale_at} cycles");
    let imu = bus.imu().expect("board");
    assert_eq!(imu.health.stale_events, 1);
    assert!(imu.age_cycles >= 11, "the frozen sample ages: {}", imu.age_cycles);
    bus.transport_mut().chain_mut().set_imu_frozen(false);
    cycle(&mut bus);
    let imu = bus.imu().expect("board");
    assert!(!imu.health.stale && imu.age_cycles == 0);

    // Stale from power-up (`--faults stale=200`).
    let faults = FaultConfig::parse("stale=200").expect("faults");
    let config = ChainConfig { faults, ..chain(Protocol::V2, Model::Xm430, Some(ImuBoardConfig::default())) };
    let mut bus = start(&config, Model::Xm430);
    for _ in 0..6 {
        cycle(&mut bus);
    }
    let imu = bus.imu().expect("board");
    assert!(imu.health.stale && imu.health.new_samples == 1, "{:?}", imu.health);
}

#[test]
fn faulty_samples_are_not_used_and_saturation_is_flagged() {
    let board = ImuBoardConfig { rate_deg_s: [400.0, 0.0], ..ImuBoardConfig::exact(BOARD, 0.0, 0.0) };
    let mut bus = start(&chain(Protocol::V1, Model::Rx64, Some(board)), Model::Rx64);
    cycle(&mut bus);
    let imu = bus.imu().expect("board");
    let reading = imu.reading.expect("reading");
    assert!(reading.saturated.gyro[0] && !reading.saturated.gyro[1] && !reading.saturated.accel[0]);
    assert!((reading.gyro[0] - 300f64.to_radians()).abs() < 1e-12, "clamped to the range, not wrapped");
    assert_eq!(reading.accel, [0.0, 0.0], "upright: no gravity on x and y");
    assert_eq!(imu.health.saturated_samples, 1);
    let kept = imu.reading;
    bus.transport_mut().chain_mut().imu_board_mut().expect("board").set_sensor_fault(true);
    for _ in 0..4 {
        assert!(!cycle(&mut bus).imu_failed);
    }
    let imu = bus.imu().expect("board");
    assert_eq!((imu.reading, imu.age_cycles, imu.health.sensor_faults), (kept, 4, 4));
    assert!(!imu.health.stale, "the counter goes on");
}

/// An emulated link whose board reply to each READ of its live block is replaced by `garbage`
/// while `garbling`; everything else is the emulator's.
struct Garbling {
    link: EmulatedLink,
    protocol: Protocol,
    garbage: Vec<u8>,
    garbling: bool,
    /// Garbage waiting to be read, from this logical time.
    pending: VecDeque<u8>,
    pending_at: Duration,
}

impl Garbling {
    fn is_board_read(&self, bytes: &[u8]) -> bool {
        let mut decoder = Decoder::new(self.protocol);
        decoder.push(bytes);
        let Some(DecodeEvent::Frame(frame)) = decoder.next_event() else { return false };
        frame.id == BOARD
            && Instruction::parse(self.protocol, &frame)
                .is_ok_and(|i| i == Instruction::Read { addr: IMU_LIVE_ADDR, len: IMU_LIVE_LEN })
    }
}

impl Transport for Garbling {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        if !(self.garbling && self.is_board_read(bytes)) {
            return self.link.send(bytes);
        }
        let end = self.link.now() + nbh_hal::dxl::transport::wire_time(bytes.len(), self.link.baud());
        self.link.wait_until(end);
        self.pending = self.garbage.iter().copied().collect();
        self.pending_at = end;
        Ok(())
    }
    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        if !self.pending.is_empty() && self.pending_at <= self.link.now() + timeout {
            self.link.wait_until(self.pending_at);
            let n = buf.len().min(self.pending.len());
            for b in buf.iter_mut().take(n) {
                *b = self.pending.pop_front().unwrap_or(0);
            }
            return Ok(n);
        }
        self.link.receive(buf, timeout)
    }
    fn discard_input(&mut self) -> Result<(), TransportError> {
        self.pending.clear();
        self.link.discard_input()
    }
    fn baud(&self) -> u32 {
        self.link.baud()
    }
    fn now(&self) -> Duration {
        self.link.now()
    }
    fn wait_until(&mut self, t: Duration) {
        self.link.wait_until(t)
    }
    fn send_at(&mut self, bytes: &[u8], at: Duration) -> Result<(), TransportError> {
        self.wait_until(at);
        self.send(bytes)
    }
    fn describe(&self) -> String {
        "garbling link".into()
    }
}

/// What to put in place of the board's reply.
#[derive(Clone, Debug)]
enum Garbage {
    /// Any bytes.
    Bytes(Vec<u8>),
    /// A good status of the board with these 11 data bytes (any values).
    Valid(Vec<u8>),
    /// A good status of the board with a data block of the wrong length.
    WrongLength(Vec<u8>),
    /// A good status with any error byte.
    Error(u8),
    /// A good status from another ID.
    OtherId(u8),
    /// A good status with one byte changed (position, XOR mask).
    Flipped(usize, u8),
    /// A good status cut short after this many bytes.
    Truncated(usize),
}

fn status(protocol: Protocol, id: u8, error: u8, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    match protocol {
        Protocol::V1 => protocol1::encode_status(id, error, data, &mut out),
        Protocol::V2 => protocol2::encode_status(id, error, data, &mut out),
    }
    .expect("status encodes");
    out
}

fn garbage() -> impl Strategy<Value = Garbage> {
    let bytes = |n| proptest::collection::vec(prop_oneof![Just(0xFFu8), Just(0xFD), Just(0x00), any::<u8>()], 0..n);
    prop_oneof![
        bytes(120).prop_map(Garbage::Bytes),
        proptest::collection::vec(any::<u8>(), 11).prop_map(Garbage::Valid),
        proptest::collection::vec(any::<u8>(), 0..30)
            .prop_filter("not 11", |d| d.len() != 11)
            .prop_map(Garbage::WrongLength),
        (1u8..=255).prop_map(Garbage::Error),
        (0u8..=252).prop_filter("not the board", |&id| id != BOARD).prop_map(Garbage::OtherId),
        (0usize..30, 1u8..=255).prop_map(|(at, mask)| Garbage::Flipped(at, mask)),
        (0usize..22).prop_map(Garbage::Truncated),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn any_bytes_in_place_of_the_boards_reply_never_panic_and_are_counted(
        v2 in any::<bool>(),
        case in garbage(),
    ) {
        let (protocol, model) = if v2 { (Protocol::V2, Model::Xm430) } else { (Protocol::V1, Model::Rx64) };
        let good = ImuSample { accel: [12, -34], gyro: [56, -78], counter: 9, status: 0 }.encode();
        let reply = status(protocol, BOARD, 0, &good);
        let bytes = match &case {
            Garbage::Bytes(b) => b.clone(),
            Garbage::Valid(d) => status(protocol, BOARD, 0, d),
            Garbage::WrongLength(d) => status(protocol, BOARD, 0, d),
            Garbage::Error(e) => status(protocol, BOARD, *e, &good),
            Garbage::OtherId(id) => status(protocol, *id, 0, &good),
            Garbage::Flipped(at, mask) => {
                let mut r = reply.clone();
                let at = at % r.len();
                r[at] ^= mask;
                r
            }
            Garbage::Truncated(n) => reply[..(*n).min(reply.len() - 1)].to_vec(),
        };
        let config = chain(protocol, model, Some(ImuBoardConfig::default()));
        let link = Garbling {
            link: EmulatedLink::new(&config).expect("chain"),
            protocol,
            garbage: bytes,
            garbling: false,
            pending: VecDeque::new(),
            pending_at: Duration::ZERO,
        };
        let mut bus = BusMaster::start(link, bus_config(protocol, model)).expect("start");
        for _ in 0..2 {
            cycle(&mut bus);
        }
        let before = bus.imu().expect("board");
        let failures = |h: &nbh_hal::dxl::ImuHealth| h.bus.timeouts + h.bus.checksum_errors + h.bus.bad_replies;
        bus.transport_mut().garbling = true;
        let report = cycle(&mut bus);
        prop_assert_eq!(report.read_failures, 0, "the servos are read as before");
        let after = bus.imu().expect("board");
        // An error byte that refuses the instruction (P1 instruction, checksum, range bits; a P2
        // error code) makes the reply unusable; P1 hardware bits and the P2 alert bit do not.
        let refused = |bytes: &[u8]| {
            let mut decoder = Decoder::new(protocol);
            decoder.push(bytes);
            match decoder.next_event() {
                Some(DecodeEvent::Frame(f)) => Status::parse(protocol, &f).map_or(true, |s| s.error.rejected_instruction()),
                _ => true,
            }
        };
        let accepted = match &case {
            Garbage::Valid(_) => true,
            Garbage::Error(e) => !refused(&status(protocol, BOARD, *e, &good)),
            _ => false,
        };
        if accepted {
            prop_assert!(!report.imu_failed);
            let data = match &case { Garbage::Valid(d) => d.clone(), _ => good.to_vec() };
            let sample = ImuSample::decode(&data).expect("11 bytes");
            let reading = after.reading.expect("reading");
            if sample.counter != before.reading.expect("reading").counter && sample.status & imu_status::SENSOR_FAULT == 0 {
                prop_assert_eq!(reading, sample.reading());
                // Whatever the values, within the sensors' ranges.
                for a in reading.accel {
                    prop_assert!(a.abs() <= 1.5 * STANDARD_GRAVITY);
                }
                for g in reading.gyro {
                    prop_assert!(g.abs() <= 300f64.to_radians() + 1e-12);
                }
            } else {
                prop_assert_eq!(reading, before.reading.expect("reading"));
            }
        } else {
            prop_assert!(report.imu_failed, "{:?}", case);
            prop_assert_eq!(after.reading, before.reading, "the newest good reading stays");
            prop_assert_eq!(after.age_cycles, 1);
            prop_assert!(failures(&after.health) > failures(&before.health), "{:?}", after.health);
        }
        // And the board is read normally again.
        bus.transport_mut().garbling = false;
        prop_assert!(!cycle(&mut bus).imu_failed);
    }

    #[test]
    fn decoding_any_block_never_panics(data in proptest::collection::vec(any::<u8>(), 0..40)) {
        match ImuSample::decode(&data) {
            Some(sample) => {
                prop_assert_eq!(data.len(), 11);
                prop_assert_eq!(sample.encode().to_vec(), data);
                let reading = sample.reading();
                prop_assert!(reading.accel.iter().chain(&reading.gyro).all(|x| x.is_finite()));
            }
            None => prop_assert_ne!(data.len(), 11),
        }
    }
}

/// A client on a chain of `n` servos and the board.
fn client_with_board(protocol: Protocol, model: Model, board: ImuBoardConfig) -> Client<EmulatedLink> {
    let config = ChainConfig { imu: Some(board), ..ChainConfig::uniform(protocol, model, 2, 1_000_000) };
    let mut c = Client::new(EmulatedLink::new(&config).expect("chain"), protocol);
    c.margin = Duration::from_millis(2);
    c
}

#[test]
fn the_emulated_board_answers_its_control_table_on_the_chain() {
    for (protocol, model, baud_register) in [(Protocol::V1, Model::Rx64, 1), (Protocol::V2, Model::Xm430, 3)] {
        let mut c = client_with_board(protocol, model, ImuBoardConfig::exact(BOARD, -30.0, 0.0));
        let info = c.ping(BOARD).expect("ping");
        assert_eq!((info.model_number, info.firmware), (20_300, 1), "{protocol}");
        let table = c.read(BOARD, 0, 19).expect("the whole table");
        assert_eq!(table[..7], [0x4C, 0x4F, 1, BOARD, baud_register, 250, 2], "{protocol}: EEPROM");
        // −sin(−30°) g = +500 mg, and the sample counter of logical time at 2 ms per sample.
        let live = ImuSample::decode(&table[8..]).expect("live block");
        assert_eq!((live.accel, live.gyro, live.status), ([500, 0], [0, 0], 0));
        let t = c.transport().now().as_nanos() as u64;
        assert!(u64::from(live.counter) <= t / 2_000_000 && t / 2_000_000 - u64::from(live.counter) <= 1);
        // Writes are taken (range-checked) but never answered.
        assert!(c.write(BOARD, 5, &[7], false).is_ok());
        assert_eq!(c.read(BOARD, 5, 1).expect("rdt"), vec![7]);
        assert!(c.write(BOARD, 5, &[0], true).is_err(), "{protocol}: a WRITE is not answered");
        c.write(BOARD, 10, &[1, 2], false).expect("sent");
        assert_eq!(c.read(BOARD, 0, 2).expect("model"), vec![0x4C, 0x4F], "read-only kept");
        // A read beyond the table is refused, with the servos' error bits.
        assert!(matches!(c.read(BOARD, 18, 2), Err(ClientError::Refused { .. })), "{protocol}");
        // A board switched to another baud rate no longer hears the bus.
        c.write(BOARD, 4, &[if protocol == Protocol::V1 { 34 } else { 1 }], false).expect("sent");
        assert!(matches!(c.ping(BOARD), Err(ClientError::Timeout { .. })), "{protocol}");
        assert!(c.ping(1).is_ok(), "the servos go on");
    }
}

#[test]
fn the_board_answers_group_reads_and_a_broadcast_ping_after_the_servos() {
    // Protocol 1.0 BULK_READ over MX servos and the board, each its own block.
    let mut c = client_with_board(Protocol::V1, Model::Mx64, ImuBoardConfig::exact(BOARD, 0.0, 90.0));
    let mut params = Vec::new();
    for (id, addr, len) in [(1, 36, 8), (BOARD, IMU_LIVE_ADDR, IMU_LIVE_LEN), (2, 36, 8)] {
        push_bulk_read(Protocol::V1, &mut params, BulkReadEntry { id, addr, len });
    }
    let mut tx = Vec::new();
    Instruction::BulkRead { params: &params }.encode(Protocol::V1, BROADCAST_ID, &mut tx).expect("bulk read");
    let link = c.transport_mut();
    link.send(&tx).expect("send");
    let mut buf = [0u8; 128];
    let n = link.receive(&mut buf, Duration::from_millis(10)).expect("receive");
    assert_eq!(n, 14 + 17 + 14, "three replies in list order");
    assert_eq!([buf[2], buf[16], buf[33]], [1, BOARD, 2]);
    // Rolled 90° right: a_y = +1 g.
    let sample = ImuSample::decode(&buf[14 + 5..14 + 16]).expect("board block");
    assert_eq!(sample.accel, [0, 1000]);
    // Protocol 2.0: the broadcast PING is answered by the servos, then the board.
    let mut c = client_with_board(Protocol::V2, Model::Xm430, ImuBoardConfig::default());
    let mut tx = Vec::new();
    Instruction::Ping.encode(Protocol::V2, BROADCAST_ID, &mut tx).expect("ping");
    let link = c.transport_mut();
    link.send(&tx).expect("send");
    let n = link.receive(&mut buf, Duration::from_millis(10)).expect("receive");
    assert_eq!(n, 42);
    assert_eq!([buf[4], buf[18], buf[32]], [1, 2, BOARD]);
    assert_eq!(u16::from_le_bytes([buf[28 + 9], buf[28 + 10]]), 20_300, "its model number");
}

#[test]
fn the_same_traffic_gives_the_same_samples() {
    let run = || {
        let mut bus = start(&chain(Protocol::V2, Model::Xm430, Some(ImuBoardConfig::default())), Model::Xm430);
        (0..30)
            .map(|_| {
                cycle(&mut bus);
                bus.imu().and_then(|i| i.reading).expect("reading")
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    // Seeded noise: the samples differ from each other, around the upright 0 g.
    assert!(a.windows(2).any(|w| w[0].accel != w[1].accel));
    assert!(a.iter().all(|r| r.accel_g().iter().all(|g| g.abs() < 0.02)), "{a:?}");
}
