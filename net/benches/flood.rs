//! The period jitter of a 12 ms team-message loop (absolute deadlines, at most 256 datagrams read
//! per tick) without and with a flood of 10,000 junk datagrams a second on loopback, and the time
//! one tick's receive work takes. Prints p50 / p99 / max; asserts nothing (machine load moves the
//! figures). `cargo bench -p nbh-net --bench flood`.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nbh_net::team::{Receiver, TeamKey, TeamMessage};
use nbh_net::udp::Endpoint;

const PERIOD: Duration = Duration::from_millis(12);
const TICKS: usize = 500;
const CAP: usize = 256;

fn percentiles(mut v: Vec<f64>) -> String {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q) as usize];
    format!("p50 {:7.1} µs, p99 {:7.1} µs, max {:7.1} µs", at(0.5), at(0.99), at(1.0))
}

fn measure(flood: bool) {
    let key = TeamKey::derive(b"the team's secret, 16+ bytes", 12).unwrap();
    let mut robot = Endpoint::bind(SocketAddr::from(([127, 0, 0, 1], 0))).unwrap();
    let to = robot.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let flooder = flood.then(|| {
        let stop = Arc::clone(&stop);
        let key = key.clone();
        std::thread::spawn(move || {
            let attacker = UdpSocket::bind(SocketAddr::from(([127, 0, 0, 1], 0))).unwrap();
            let forged = TeamMessage { team: 12, player: 2, ..TeamMessage::default() }.encode(&key);
            let mut forged = forged.to_vec();
            forged[50] ^= 1;
            let start = Instant::now();
            let mut sent = 0usize;
            while !stop.load(Ordering::Relaxed) && start.elapsed() < Duration::from_secs(30) {
                let due = (start.elapsed().as_secs_f64() * 10_000.0) as usize;
                while sent < due {
                    // Half forged (the tag is computed), half random-length junk.
                    let bytes: &[u8] = if sent.is_multiple_of(2) { &forged } else { &forged[..sent % 119] };
                    let _ = attacker.send_to(bytes, to);
                    sent += 1;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            sent
        })
    });
    let mut rx = Receiver::new(12, 1, key, 1_000);
    let (mut late, mut work, mut reads) = (Vec::new(), Vec::new(), 0usize);
    let start = Instant::now();
    for tick in 1..=TICKS {
        let deadline = start + PERIOD * tick as u32;
        std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
        let woke = Instant::now();
        late.push(woke.saturating_duration_since(deadline).as_secs_f64() * 1e6);
        let d = robot.drain(CAP, |bytes, _| {
            let _ = rx.accept(bytes, tick as u32 * 12);
        });
        reads = reads.max(d.datagrams);
        work.push(woke.elapsed().as_secs_f64() * 1e6);
    }
    stop.store(true, Ordering::Relaxed);
    let sent = flooder.map(|f| f.join().unwrap()).unwrap_or(0);
    let c = rx.counts();
    println!(
        "{}: {TICKS} ticks of 12 ms, {sent} junk sent, {} dropped ({} forged), at most {reads} read in one tick",
        if flood { "flood 10,000/s" } else { "no flood      " },
        c.dropped(),
        c.unauthenticated
    );
    println!("  wake-up lateness: {}", percentiles(late));
    println!("  receive work:     {}", percentiles(work));
}

fn main() {
    // `cargo test --benches` runs benches with `--bench`-less arguments; keep that quick.
    if std::env::args().any(|a| a == "--test") {
        return;
    }
    measure(false);
    measure(true);
}
