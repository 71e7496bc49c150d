//! Dynamixel benchmarks (issue 4).
//!
//! 1. CPU time to encode and decode one full cycle for 20 servos (target < 5 µs): the
//!    SYNC_WRITE of compliance + goal, the read requests, and decoding the 20 replies into
//!    states. Three variants: RX-64 (P1, 20 READs), MX-64 (P1, BULK_READ), XM430 (P2,
//!    SYNC_READ).
//! 2. Cycle time on the emulator with wire-time charging against the wire-time lower bound
//!    computed from the cycle's bytes (10 bits per byte + return delays): at logical time
//!    (EmulatedLink) and in real time, over the in-memory pair (`serve` in a thread) and over
//!    a pty (PtyEmulator + SerialTransport). Prints bytes per cycle, the lower bound, the
//!    median cycle time and their ratio; for the memory pair also where the hand-over time
//!    goes (emulator's wake-up after the master's write, reply hand-over after its due time,
//!    master's read after the reply's arrival), and for the pty its own latency (an echo
//!    between two threads, no emulator). Every cycle is checked against its own bound (the
//!    count of shorter cycles is printed; `NBH_BENCH_DEBUG=1` prints each one), and
//!    `NBH_BENCH_RT=1` runs the real-time variants at SCHED_FIFO priority 10.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group};
use nbh_hal::dxl::emulator::{Chain, ChainConfig, EmulatedLink, PtyEmulator, serve};
use nbh_hal::dxl::layout::{Layout, decode_state, encode_goal};
use nbh_hal::dxl::packet::{BROADCAST_ID, BulkReadEntry, push_bulk_read};
use nbh_hal::dxl::transport::LatencyHistogram;
use nbh_hal::dxl::units::ComplianceMapping;
use nbh_hal::dxl::{
    BusConfig, BusMaster, DecodeEvent, Decoder, Instruction, JointGoal, Model, Protocol, SerialTransport, Status,
    Transport, protocol1, protocol2,
};

const N: u8 = 20;

/// Replies of 20 servos to the model's read block, as they arrive on the wire.
fn replies(protocol: Protocol, model: Model) -> Vec<u8> {
    let layout = Layout::of(model);
    let mut out = Vec::new();
    for id in 1..=N {
        let data: Vec<u8> = (0..layout.read_len).map(|k| (k as u8).wrapping_mul(id)).collect();
        match protocol {
            Protocol::V1 => protocol1::encode_status(id, 0, &data, &mut out),
            Protocol::V2 => protocol2::encode_status(id, 0, &data, &mut out),
        }
        .expect("status encodes");
    }
    out
}

/// Everything the master's CPU does for one cycle, minus the waiting.
struct CycleCodec {
    protocol: Protocol,
    model: Model,
    tx: Vec<u8>,
    params: Vec<u8>,
    decoder: Decoder,
    wire: Vec<u8>,
    mapping: ComplianceMapping,
}

impl CycleCodec {
    fn new(protocol: Protocol, model: Model) -> CycleCodec {
        CycleCodec {
            protocol,
            model,
            tx: Vec::with_capacity(1024),
            params: Vec::with_capacity(512),
            decoder: Decoder::new(protocol),
            wire: replies(protocol, model),
            mapping: ComplianceMapping::default(),
        }
    }

    fn run(&mut self, goals: &[f64]) -> u32 {
        let layout = Layout::of(self.model);
        self.tx.clear();
        self.params.clear();
        for (i, goal) in goals.iter().enumerate() {
            self.params.push(i as u8 + 1);
            let compliance = self.mapping.to_raw(self.model, 0.3);
            encode_goal(self.model, compliance, self.model.position_to_raw(*goal), &mut self.params);
        }
        Instruction::SyncWrite { addr: layout.write_addr, len: layout.write_len, data: &self.params }
            .encode(self.protocol, BROADCAST_ID, &mut self.tx)
            .expect("sync write");
        if self.model.supports_group_read() {
            self.params.clear();
            for id in 1..=N {
                match self.protocol {
                    Protocol::V1 => push_bulk_read(
                        Protocol::V1,
                        &mut self.params,
                        BulkReadEntry { id, addr: layout.read_addr, len: layout.read_len },
                    ),
                    Protocol::V2 => self.params.push(id),
                }
            }
            let instruction = match self.protocol {
                Protocol::V1 => Instruction::BulkRead { params: &self.params },
                Protocol::V2 => {
                    Instruction::SyncRead { addr: layout.read_addr, len: layout.read_len, ids: &self.params }
                }
            };
            instruction.encode(self.protocol, BROADCAST_ID, &mut self.tx).expect("group read");
        } else {
            for id in 1..=N {
                Instruction::Read { addr: layout.read_addr, len: layout.read_len }
                    .encode(self.protocol, id, &mut self.tx)
                    .expect("read");
            }
        }
        self.decoder.push(&self.wire);
        let mut checksum = 0u32;
        while let Some(event) = self.decoder.next_event() {
            if let DecodeEvent::Frame(frame) = event
                && let Ok(status) = Status::parse(self.protocol, &frame)
            {
                checksum = checksum.wrapping_add(decode_state(self.model, status.data).position);
            }
        }
        checksum.wrapping_add(self.tx.len() as u32)
    }
}

fn codec(c: &mut Criterion) {
    let goals: Vec<f64> = (0..N).map(|i| 0.05 * f64::from(i) - 0.5).collect();
    for (name, protocol, model) in [
        ("codec_cycle_20_rx64_p1_reads", Protocol::V1, Model::Rx64),
        ("codec_cycle_20_mx64_p1_bulk_read", Protocol::V1, Model::Mx64),
        ("codec_cycle_20_xm430_p2_sync_read", Protocol::V2, Model::Xm430),
    ] {
        let mut cycle = CycleCodec::new(protocol, model);
        c.bench_function(name, |b| b.iter(|| black_box(cycle.run(black_box(&goals)))));
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn goals(cycle: usize) -> Vec<JointGoal> {
    (0..N)
        .map(|i| JointGoal { position: 0.2 * ((cycle as f64) * 0.02 + f64::from(i)).sin(), compliance: 0.2 })
        .collect()
}

/// Runs `cycles` cycles and prints bytes, lower bound, median elapsed and the ratio.
fn measure<T: Transport>(label: &str, bus: &mut BusMaster<T>, cycles: usize, wait: bool) {
    let (mut elapsed, mut bounds, mut bytes) = (Vec::new(), Vec::new(), Vec::new());
    // A cycle shorter than its own wire time would mean the charging is broken.
    let (mut short, mut min_slack_us) = (0usize, f64::INFINITY);
    for cycle in 0..cycles {
        let start = bus.transport().now();
        let report = bus.cycle(&goals(cycle)).expect("cycle");
        let slack_us = (report.elapsed.as_secs_f64() - report.lower_bound.as_secs_f64()) * 1e6;
        short += usize::from(slack_us < 0.0);
        if slack_us < 0.0 && std::env::var("NBH_BENCH_DEBUG").is_ok() {
            println!("    short cycle: {report:?}");
        }
        min_slack_us = min_slack_us.min(slack_us);
        elapsed.push(report.elapsed.as_secs_f64() * 1e3);
        bounds.push(report.lower_bound.as_secs_f64() * 1e3);
        bytes.push((report.bytes_sent + report.bytes_received) as f64);
        if wait {
            bus.wait_for_period(start);
        }
    }
    let (e, b) = (median(elapsed), median(bounds));
    let (timeouts, checksum, bad): (u64, u64, u64) = bus
        .health()
        .fold((0, 0, 0), |acc, (_, h)| (acc.0 + h.timeouts, acc.1 + h.checksum_errors, acc.2 + h.bad_replies));
    println!(
        "  health: {timeouts} timeouts, {checksum} checksum errors, {bad} bad replies, {} flushes, decoder {:?}",
        bus.flushes(),
        bus.decoder_stats()
    );
    println!("  cycles shorter than their own lower bound: {short} of {cycles} (least slack {min_slack_us:.1} µs)");
    println!(
        "{label}: {:.0} bytes/cycle, wire-time lower bound {b:.3} ms, median cycle {e:.3} ms, ratio {:.3}",
        median(bytes),
        e / b
    );
}

/// The pty's own latency, without emulator or bus master: a thread echoes a 14-byte reply to
/// every 8-byte request, either at once or (`paced`) when a READ's reply would be due (220 µs
/// after it saw the request, spinning as the emulator does); the master reads blocking or
/// (`master_polls`) with zero-timeout polls. Timestamps on one clock split each round trip
/// into the request's hand-over (master's write returned → echo's read returned) and the
/// reply's (echo about to write → master's read returned). Returns the three medians in µs.
fn pty_echo(paced: bool, master_polls: bool) -> (f64, f64, f64) {
    use std::io::{Read, Write};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::time::Instant;

    use serialport::{SerialPort, TTYPort};
    let (mut device, client_end) = TTYPort::pair().expect("pty pair");
    let path = client_end.name().expect("path");
    let epoch = Instant::now();
    let ns = move || epoch.elapsed().as_nanos() as u64;
    let stop = Arc::new(AtomicBool::new(false));
    let stamps = Arc::new([AtomicU64::new(0), AtomicU64::new(0)]);
    let (flag, echo_stamps) = (Arc::clone(&stop), Arc::clone(&stamps));
    let echo = std::thread::spawn(move || {
        let mut buf = [0u8; 64];
        let _ = device.set_timeout(Duration::from_millis(5));
        while !flag.load(Ordering::Relaxed) {
            if let Ok(n) = device.read(&mut buf)
                && n > 0
            {
                let seen = ns();
                if paced {
                    while ns() < seen + 220_000 {
                        std::hint::spin_loop();
                    }
                }
                echo_stamps[0].store(seen, Ordering::Relaxed);
                echo_stamps[1].store(ns(), Ordering::Relaxed);
                let _ = device.write_all(&[0u8; 14]);
            }
        }
    });
    let mut port = SerialTransport::open(&path, 1_000_000).expect("open");
    let (mut rtts, mut requests, mut replies) = (Vec::new(), Vec::new(), Vec::new());
    let mut buf = [0u8; 14];
    for k in 0..600 {
        let start = ns();
        port.send(&[0u8; 8]).expect("send");
        let written = ns();
        let mut got = 0;
        while got < 14 {
            let timeout = if master_polls { Duration::ZERO } else { Duration::from_millis(50) };
            got += port.receive(&mut buf[got..], timeout).expect("receive");
        }
        let returned = ns();
        // Let the echo thread store its stamps and go back to its read.
        std::thread::sleep(Duration::from_micros(200));
        if k >= 100 {
            rtts.push((returned - start) as f64 / 1e3);
            requests.push(stamps[0].load(Ordering::Relaxed).saturating_sub(written) as f64 / 1e3);
            replies.push(returned.saturating_sub(stamps[1].load(Ordering::Relaxed)) as f64 / 1e3);
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = echo.join();
    drop(client_end);
    (median(rtts), median(requests), median(replies))
}

/// Prints [`pty_echo`] for its variants: what every transaction over a pty pays on top of
/// the bus.
fn pty_latency() {
    println!("pty echo (8 bytes out, 14 back, two threads, no emulator; medians of 500):");
    for (paced, polls, what) in [
        (false, false, "echo at once, master blocks"),
        (true, false, "echo paced 220 µs (as the emulator), master blocks"),
        (true, true, "echo paced 220 µs, master polls"),
    ] {
        let (rtt, request, reply) = pty_echo(paced, polls);
        println!("  {what}: round trip {rtt:.0} µs, request hand-over {request:.0} µs, reply hand-over {reply:.0} µs");
        if paced && !polls {
            // What the pty adds to the 20 READ round trips of an RX-64 cycle (the SYNC_WRITE's
            // request hand-over comes on top): the part no change to our code can remove.
            let extra_ms = 20.0 * (rtt - 220.0).max(0.0) / 1e3;
            println!(
                "  → the pty alone adds about 20 × {:.0} µs = {extra_ms:.2} ms to an RX-64 cycle (ratio ≥ {:.3})",
                (rtt - 220.0).max(0.0),
                1.0 + extra_ms / 5.88
            );
        }
    }
}

/// With `NBH_BENCH_RT=1` the calling thread (and every thread it spawns meanwhile, which
/// inherit the policy) runs at SCHED_FIFO priority 10, as a robot's bus thread would: on a
/// shared machine, other processes otherwise preempt the master or the emulator for whole
/// time slices (milliseconds), which no wire could cause. `false` switches back. Returns
/// whether the policy was applied (it needs CAP_SYS_NICE).
fn realtime_priority(on: bool) -> bool {
    let (policy, priority) = if on { (libc::SCHED_FIFO, 10) } else { (libc::SCHED_OTHER, 0) };
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: sched_setscheduler reads the parameter struct only during the call; pid 0 is
    // the calling thread.
    unsafe { libc::sched_setscheduler(0, policy, &param) == 0 }
}

fn wire_time(c: &mut Criterion) {
    println!("\n== cycle time vs wire-time lower bound (20 servos, 1 Mbaud, return delay 0) ==");
    let rt = std::env::var("NBH_BENCH_RT").is_ok_and(|v| v == "1");
    if rt {
        let applied = realtime_priority(true);
        println!(
            "real-time variants at SCHED_FIFO 10 (NBH_BENCH_RT=1): {}",
            if applied { "applied" } else { "refused" }
        );
    } else {
        println!("default scheduling (NBH_BENCH_RT=1 runs the real-time variants at SCHED_FIFO 10)");
    }
    pty_latency();
    for (label, protocol, model) in [
        ("RX-64 P1 (SYNC_WRITE 26-31 + 20 READ)", Protocol::V1, Model::Rx64),
        ("MX-64 P1 (SYNC_WRITE + BULK_READ)", Protocol::V1, Model::Mx64),
        ("XM430 P2 (SYNC_WRITE + SYNC_READ)", Protocol::V2, Model::Xm430),
    ] {
        let config = BusConfig::uniform(protocol, 1_000_000, model, 1..=N);
        let link = EmulatedLink::new(&ChainConfig::uniform(protocol, model, N, 1_000_000)).expect("chain");
        let mut bus = BusMaster::start(link, config.clone()).expect("start");
        measure(&format!("logical time, {label}"), &mut bus, 200, true);

        // Real time over the in-memory half-duplex pair: the emulator thread charges wire time
        // as on the pty, without the kernel's pty hand-over per transaction.
        {
            let (master_end, servo_end) = nbh_hal::dxl::transport::memory_pair(1_000_000);
            let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
            let flag = std::sync::Arc::clone(&stop);
            let mut chain = Chain::new(&ChainConfig::uniform(protocol, model, N, 1_000_000)).expect("chain");
            let server = std::thread::spawn(move || {
                let mut servo_end = servo_end;
                let served = serve(&mut servo_end, &mut chain, &flag);
                (served, servo_end.hand_over_stats(), chain.stats())
            });
            let mut bus = BusMaster::start(master_end, config.clone()).expect("start on the memory pair");
            measure(&format!("memory pair real time, {label}"), &mut bus, 300, false);
            let master_side = bus.transport().hand_over_stats();
            // Stop the emulator before its peer goes away (it would end with Disconnected).
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            let (served, emulator_side, chain_stats) = server.join().expect("emulator thread");
            drop(bus);
            served.expect("served without error");
            let us = |h: &LatencyHistogram, q: f64| h.quantile_ns(q) as f64 / 1e3;
            for (what, h) in [
                ("emulator sees the master's bytes after their write", &emulator_side.late),
                ("emulator hands a reply over after its due time", &chain_stats.lateness),
                ("master's read returns after the reply's arrival", &master_side.late),
            ] {
                println!(
                    "  {what}: median ≤ {:.0} µs, p90 ≤ {:.0} µs, mean {:.1} µs, max {:.0} µs ({} samples)",
                    us(h, 0.5),
                    us(h, 0.9),
                    h.mean_ns() as f64 / 1e3,
                    h.max_ns as f64 / 1e3,
                    h.count
                );
            }
        }

        let emulator = PtyEmulator::spawn(&ChainConfig::uniform(protocol, model, N, 1_000_000)).expect("pty emulator");
        let port = SerialTransport::open(emulator.path(), 1_000_000).expect("open pty");
        let mut bus = BusMaster::start(port, config).expect("start on pty");
        measure(&format!("pty real time, {label}"), &mut bus, 300, false);
        if model == Model::Rx64 {
            let mut cycle = 0usize;
            c.bench_function("pty_cycle_20_rx64_p1", |b| {
                b.iter(|| {
                    cycle += 1;
                    black_box(bus.cycle(&goals(cycle)).expect("cycle"))
                })
            });
        }
        drop(bus);
        let stats = emulator.stop().expect("emulator stops");
        println!(
            "  pty emulator: {} replies, {} late by > 100 µs, lateness median ≤ {:.0} µs, p90 ≤ {:.0} µs, mean {:.1} µs, \
             worst {:.0} µs",
            stats.replies,
            stats.late_replies,
            stats.lateness.median_ns() as f64 / 1e3,
            stats.lateness.quantile_ns(0.9) as f64 / 1e3,
            stats.lateness.mean_ns() as f64 / 1e3,
            stats.max_late_ns as f64 / 1e3
        );
    }
    if rt {
        realtime_priority(false);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = codec, wire_time
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
