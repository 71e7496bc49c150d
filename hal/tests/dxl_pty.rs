//! End to end over a Linux pty: the bus master on a real `serialport` port against the
//! emulator served in real time (wire time charged), the port errors users meet, and clients
//! that misbehave (overlong lengths, replies never read, bursts of noise).
//!
//! Every wait has a deadline and the emulator thread stops when its handle drops. The
//! deadlines are generous: these tests check what happens, not how fast (the benchmark
//! measures that), and other load on the machine can keep the emulator or the client off the
//! CPU for tens of milliseconds. A reply that comes returns at once, so a long deadline only
//! costs time when the answer is a timeout.

use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::{SerialPort, TTYPort};

use nbh_hal::dxl::emulator::{ChainConfig, PtyEmulator};
use nbh_hal::dxl::{
    BusConfig, BusMaster, Client, ClientError, Instruction, JointGoal, Model, Protocol, SerialTransport, Transport,
    TransportError,
};

/// Reply slack for these tests: far beyond any scheduling delay seen under load. With two
/// busy loops on the 2-core machine, and other builds keeping its load average at 13–17, the
/// worst reply lateness in 20 runs of this file was 194 ms (slowest bus cycle 536 ms).
const GENEROUS: Duration = Duration::from_secs(5);

fn run(protocol: Protocol, model: Model, cycles: usize) {
    let n = 20u8;
    let emulator = PtyEmulator::spawn(&ChainConfig::uniform(protocol, model, n, 1_000_000)).expect("emulator");
    let port = SerialTransport::open(emulator.path(), 1_000_000).expect("open pty");
    let mut config = BusConfig::uniform(protocol, 1_000_000, model, 1..=n);
    // Other tests and other load share the 2 cores: allow for scheduling delays of the
    // emulator thread (the old 20 ms were not always enough: 194 ms measured, see
    // `GENEROUS`), and do not cut reads short for the 12 ms period (timing is the
    // benchmark's business).
    config.reply_margin_us = 1_000_000;
    config.period_us = 5_000_000;
    let mut bus = BusMaster::start(port, config).expect("start");
    assert!(bus.missing_at_start().is_empty(), "{:?}", bus.startup_problems());
    let mut failures = 0;
    let mut bytes = 0;
    let mut slowest = Duration::ZERO;
    for cycle in 0..cycles {
        let goals: Vec<JointGoal> = (0..n)
            .map(|i| JointGoal { position: 0.2 * ((cycle as f64) * 0.02 + f64::from(i)).sin(), compliance: 0.2 })
            .collect();
        let report = bus.cycle(&goals).expect("cycle");
        failures += report.read_failures;
        bytes += report.bytes_sent + report.bytes_received;
        slowest = slowest.max(report.elapsed);
    }
    assert!(failures * 1000 <= cycles * usize::from(n), "{model}: {failures} failed reads in {cycles} cycles");
    for (id, h) in bus.health() {
        assert!(!h.lost && h.checksum_errors == 0, "{model} servo {id}: {h:?}");
    }
    assert!(bus.joint_states().iter().all(|s| s.age_cycles <= 1 && s.voltage > 10.0));
    assert!(bytes > (cycles * 400) as u64, "{bytes} bytes moved");
    let stats = emulator.stop().expect("emulator stops cleanly");
    eprintln!(
        "{model}: slowest cycle {slowest:?}, worst reply lateness {:.3} ms, {failures} failed reads",
        stats.max_late_ns as f64 * 1e-6
    );
    assert!(stats.replies as usize >= cycles * usize::from(n));
}

/// A client on the emulator's pty that waits [`GENEROUS`] for each reply.
fn client_of(emulator: &PtyEmulator, protocol: Protocol, baud: u32) -> Client<SerialTransport> {
    let mut client = Client::new(SerialTransport::open(emulator.path(), baud).expect("open pty"), protocol);
    client.margin = GENEROUS;
    client
}

/// The emulator's pty opened as a raw port whose writes may wait long for room.
fn raw_port(emulator: &PtyEmulator, baud: u32) -> TTYPort {
    serialport::new(emulator.path(), baud).timeout(Duration::from_secs(30)).open_native().expect("open pty")
}

#[test]
fn a_length_beyond_the_longest_packet_is_resynchronised_at_once() {
    for (protocol, model, header) in [
        // With the ping's first FF as its LEN, this announces 255 > 250.
        (Protocol::V1, Model::Rx64, vec![0xFF, 0xFF, 0x07]),
        // LEN 600: more than the XM430's 512-byte receive buffer.
        (Protocol::V2, Model::Xm430, vec![0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x58, 0x02]),
    ] {
        let emulator = PtyEmulator::spawn(&ChainConfig::uniform(protocol, model, 1, 1_000_000)).expect("emulator");
        let mut client = client_of(&emulator, protocol, 1_000_000);
        client.transport_mut().send(&header).expect("send the bad header");
        // The ping right behind it is answered: nothing else is sent, so no packet timeout
        // (100 ms of quiet, then more bytes) can be what resynchronised the servos.
        let data_len = if protocol == Protocol::V2 { 3 } else { 0 };
        let status = client.transact(1, &Instruction::Ping, true, data_len).expect("ping answered");
        assert_eq!(status.map(|s| s.id), Some(1), "{model}");
        let stats = emulator.stop().expect("emulator stops cleanly");
        assert_eq!(stats.noise_bytes, header.len() as u64, "{model}: the header is dropped, nothing else");
        assert_eq!(stats.instructions, 1);
    }
}

#[test]
fn a_client_that_does_not_read_its_replies_loses_them_but_not_the_emulator() {
    let mut config = ChainConfig::uniform(Protocol::V1, Model::Rx64, 2, 2_000_000);
    config.return_delay = Some(0);
    // The flood reaches the emulator in pty-sized pieces, and a piece can end inside a ping. On
    // a loaded machine the writer can sleep for more than the servos' 100 ms packet timeout
    // between two pieces, and the servos then rightly drop the partial ping (one request in
    // 43,692 went unheard so). This test is about unread replies, not about gaps: a timeout
    // of a minute keeps every ping whole however long the writer sleeps.
    config.packet_timeout_us = 60_000_000;
    let emulator = PtyEmulator::spawn(&config).expect("emulator");
    // 256 KB of pings to servo 1, none of the replies read. A pty holds some tens of KB each
    // way (20 KB measured), so when the write returns the emulator has read and answered at
    // least 190 KB of them: far more replies than the pty can hold for us.
    let mut ping = Vec::new();
    Instruction::Ping.encode(Protocol::V1, 1, &mut ping).expect("ping");
    let pings = 256 * 1024 / ping.len();
    let flood: Vec<u8> = ping.iter().copied().cycle().take(pings * ping.len()).collect();
    let mut port = raw_port(&emulator, 2_000_000);
    port.write_all(&flood).expect("write the flood");
    // Now read: the emulator is alive and answers (after the rest of the flood's replies).
    let mut client = Client::new(SerialTransport::from_port(port, emulator.path().into(), 2_000_000), Protocol::V1);
    client.margin = GENEROUS;
    let info = client.ping(2).expect("servo 2 answers after the flood");
    assert_eq!(info.model_number, 64);
    let stats = emulator.stop().expect("the emulator was still serving");
    assert_eq!(stats.instructions as usize, pings + 2, "every request was heard");
    assert!(stats.unsent_replies > 1000, "{} replies could not be written", stats.unsent_replies);
    assert_eq!(stats.replies as usize, pings + 2);
}

#[test]
fn a_megabyte_of_noise_does_not_delay_the_next_request() {
    let emulator =
        PtyEmulator::spawn(&ChainConfig::uniform(Protocol::V1, Model::Rx64, 1, 1_000_000)).expect("emulator");
    // No 0xFF: the noise cannot start a header, so the servos drop it as it comes.
    let noise: Vec<u8> = (0..1usize << 20).map(|i| (i % 251) as u8).collect();
    let mut port = raw_port(&emulator, 1_000_000);
    port.write_all(&noise).expect("write the noise");
    let mut client = Client::new(SerialTransport::from_port(port, emulator.path().into(), 1_000_000), Protocol::V1);
    client.margin = GENEROUS;
    let start = Instant::now();
    client.transact(1, &Instruction::Ping, true, 0).expect("ping answered");
    let took = start.elapsed();
    // On a wire, 1 MB takes 10.5 s at 1 Mbaud; charged back to back, the noise delayed this
    // ping by 9.6 s. Now what is left of it in the pty is dropped as fast as it is read and
    // the wire runs at most one packet ahead: milliseconds. 1 s is 10× below the old delay.
    eprintln!("the ping after 1 MB of noise took {took:?}");
    assert!(took < Duration::from_secs(1), "the ping took {took:?}");
    let stats = emulator.stop().expect("emulator stops cleanly");
    assert_eq!(stats.noise_bytes, 1 << 20);
}

#[test]
fn bus_master_drives_20_rx64_over_a_pty_for_1000_cycles() {
    run(Protocol::V1, Model::Rx64, 1000);
}

#[test]
fn bus_master_drives_20_xm430_over_a_pty() {
    run(Protocol::V2, Model::Xm430, 200);
}

#[test]
fn a_second_open_of_the_same_port_is_reported_busy() {
    let emulator =
        PtyEmulator::spawn(&ChainConfig::uniform(Protocol::V1, Model::Rx64, 1, 1_000_000)).expect("emulator");
    let _first = SerialTransport::open(emulator.path(), 1_000_000).expect("first open");
    match SerialTransport::open(emulator.path(), 1_000_000) {
        Err(e @ TransportError::Busy { .. }) => assert!(e.to_string().contains("busy")),
        Err(other) => panic!("expected Busy, got {other}"),
        Ok(_) => panic!("a second open succeeded"),
    }
}

#[test]
fn a_port_that_answers_garbage_says_so() {
    // Something that is not a Dynamixel bus (or one at another baud): every request gets
    // bytes back that are no packets.
    let (mut device, client_end) = TTYPort::pair().expect("pty pair");
    let path = client_end.name().expect("pty path");
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let babbler = std::thread::spawn(move || {
        let mut buf = [0u8; 64];
        device.set_timeout(Duration::from_millis(5)).expect("timeout");
        while !flag.load(Ordering::Relaxed) {
            if let Ok(n) = device.read(&mut buf)
                && n > 0
            {
                let _ = device.write_all(&[0x13, 0x37, 0x55, 0xAA, 0x00, 0x42, 0x99, 0x01]);
            }
        }
    });
    let port = SerialTransport::open(&path, 57_600).expect("open");
    let mut client = Client::new(port, Protocol::V2);
    // Long enough for the babbler to answer under load; the outcome is a timeout anyway.
    client.margin = Duration::from_millis(500);
    let result = client.ping(1);
    stop.store(true, Ordering::Relaxed);
    babbler.join().expect("babbler thread");
    match result {
        Err(e @ ClientError::Timeout { garbage, .. }) => {
            let text = e.to_string();
            assert!(garbage > 0, "{text}");
            assert!(text.contains("not Protocol 2.0 packets") && text.contains("57600"), "{text}");
        }
        other => panic!("expected a timeout with garbage, got {other:?}"),
    }
    drop(client_end);
}

#[test]
fn a_missing_port_is_reported_with_a_hint() {
    let err = SerialTransport::open("/dev/ttyUSB-nbh-missing", 1_000_000).err().map(|e| e.to_string());
    assert!(err.is_some_and(|e| e.contains("does not exist") && e.contains("ls /dev/ttyUSB*")));
}
