//! End to end over a Linux pty: the bus master on a real `serialport` port against the
//! emulator served in real time (wire time charged), plus the port errors users meet.
//! Every wait has a deadline and the emulator thread stops when its handle drops.

use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serialport::{SerialPort, TTYPort};

use nbh_hal::dxl::emulator::{ChainConfig, PtyEmulator};
use nbh_hal::dxl::{
    BusConfig, BusMaster, Client, ClientError, JointGoal, Model, Protocol, SerialTransport, TransportError,
};

fn run(protocol: Protocol, model: Model, cycles: usize) {
    let n = 20u8;
    let emulator = PtyEmulator::spawn(&ChainConfig::uniform(protocol, model, n, 1_000_000)).expect("emulator");
    let port = SerialTransport::open(emulator.path(), 1_000_000).expect("open pty");
    let mut config = BusConfig::uniform(protocol, 1_000_000, model, 1..=n);
    // Other tests share the 2 cores: allow for scheduling delays of the emulator thread, and
    // do not cut reads short for the 12 ms period (timing is the benchmark's business).
    config.reply_margin_us = 20_000;
    config.period_us = 1_000_000;
    let mut bus = BusMaster::start(port, config).expect("start");
    assert!(bus.missing_at_start().is_empty(), "{:?}", bus.startup_problems());
    let mut failures = 0;
    let mut bytes = 0;
    for cycle in 0..cycles {
        let goals: Vec<JointGoal> = (0..n)
            .map(|i| JointGoal { position: 0.2 * ((cycle as f64) * 0.02 + f64::from(i)).sin(), compliance: 0.2 })
            .collect();
        let report = bus.cycle(&goals).expect("cycle");
        failures += report.read_failures;
        bytes += report.bytes_sent + report.bytes_received;
    }
    assert!(failures * 1000 <= cycles * usize::from(n), "{model}: {failures} failed reads in {cycles} cycles");
    for (id, h) in bus.health() {
        assert!(!h.lost && h.checksum_errors == 0, "{model} servo {id}: {h:?}");
    }
    assert!(bus.joint_states().iter().all(|s| s.age_cycles <= 1 && s.voltage > 10.0));
    assert!(bytes > (cycles * 400) as u64, "{bytes} bytes moved");
    let stats = emulator.stop().expect("emulator stops cleanly");
    assert!(stats.replies as usize >= cycles * usize::from(n));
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
