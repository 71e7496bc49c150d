//! A robot's team-message loop under a flood of junk on loopback: the work per tick stays within
//! the read cap, every junk datagram is dropped and counted by kind, and the messages the loop
//! accepts (the only thing its behavior reads from the network) are the same as without the
//! flood. No assertion depends on wall-clock time: the flood is sent in logical ticks (120
//! datagrams per 12 ms tick, 10,000 a second of loop time); `free_running_flood_is_bounded`
//! adds a real-time flood thread and asserts only the bounds. Jitter figures come from
//! `cargo bench -p nbh-net --bench flood`.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nbh_net::team::{Counts, Receiver, TeamKey, TeamMessage};
use nbh_net::udp::Endpoint;

const TEAM: u8 = 12;
const SECRET: &[u8] = b"the team's secret, 16+ bytes";
/// Datagrams read per tick at most.
const CAP: usize = 256;
/// Junk per 12 ms tick: 10,000 per second.
const JUNK_PER_TICK: usize = 120;
const TICKS: u32 = 160;

fn loopback() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 0))
}

/// A small deterministic generator for junk.
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// The teammate's message of tick `tick`.
fn genuine(key: &TeamKey, tick: u32) -> [u8; 120] {
    let m = TeamMessage {
        team: TEAM,
        player: 2,
        sequence: tick / 8,
        time_ms: tick * 12,
        ball: [tick as f32 * 0.01, -1.0],
        ball_conf: 0.8,
        ..TeamMessage::default()
    };
    m.encode(key)
}

/// One junk datagram of kind `n % 6`: random bytes, a forged message, a replay, an oversized
/// datagram, another team's, a truncated one.
fn junk(n: usize, rng: &mut XorShift, replay: &[u8; 120], key: &TeamKey) -> Vec<u8> {
    let mut random = |len: usize| (0..len).map(|_| rng.next() as u8).collect::<Vec<u8>>();
    match n % 6 {
        0 => random(1 + n % 300),
        1 => {
            let mut forged = genuine(key, 9_999).to_vec();
            forged[100] ^= 0x55;
            forged
        }
        2 => replay.to_vec(),
        3 => random(600),
        4 => {
            let mut theirs = genuine(key, 1).to_vec();
            theirs[5] = 34;
            theirs
        }
        _ => genuine(key, 1)[..60].to_vec(),
    }
}

/// What the loop accepted (in order) and counted, and the most datagrams one tick read.
struct Run {
    accepted: Vec<(u8, u32, [f32; 2])>,
    counts: Counts,
    most_per_tick: usize,
    junk_sent: usize,
}

fn run_loop(flood: bool) -> Run {
    let key = TeamKey::derive(SECRET, TEAM).unwrap();
    let mut robot = Endpoint::bind(loopback()).unwrap();
    let to = robot.local_addr().unwrap();
    let mate = UdpSocket::bind(loopback()).unwrap();
    let attacker = UdpSocket::bind(loopback()).unwrap();
    let mut rx = Receiver::new(TEAM, 1, key.clone(), 1_000);
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let first = genuine(&key, 0);
    let mut run = Run { accepted: Vec::new(), counts: Counts::default(), most_per_tick: 0, junk_sent: 0 };
    for tick in 0..TICKS + 4 {
        if tick < TICKS {
            if tick % 8 == 0 {
                mate.send_to(&genuine(&key, tick), to).unwrap();
            }
            if flood {
                for n in 0..JUNK_PER_TICK {
                    attacker.send_to(&junk(n + tick as usize, &mut rng, &first, &key), to).unwrap();
                    run.junk_sent += 1;
                }
            }
        }
        let now_ms = tick * 12;
        let drained = robot.drain(CAP, |bytes, _| {
            if let Ok(a) = rx.accept(bytes, now_ms) {
                run.accepted.push((a.message.player, a.message.sequence, a.message.ball));
            }
        });
        run.most_per_tick = run.most_per_tick.max(drained.datagrams);
        if tick >= TICKS {
            // The last ticks only drain what is still queued.
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    run.counts = rx.counts();
    run
}

#[test]
fn a_flood_changes_nothing_the_behavior_reads_and_every_junk_datagram_is_counted() {
    let calm = run_loop(false);
    let flooded = run_loop(true);
    assert_eq!(calm.accepted.len(), (TICKS / 8) as usize, "every genuine message, once");
    assert_eq!(flooded.accepted, calm.accepted, "the same messages, in the same order");
    assert!(flooded.most_per_tick <= CAP);
    let c = flooded.counts;
    assert_eq!(c.accepted, u64::from(TICKS / 8));
    assert_eq!(c.dropped(), flooded.junk_sent as u64, "every junk datagram dropped and counted: {c:?}");
    let per_kind = flooded.junk_sent as u64 / 6;
    assert_eq!(c.oversized, per_kind);
    assert_eq!(c.unauthenticated, per_kind);
    assert_eq!(c.replayed, per_kind);
    assert_eq!(c.wrong_team, per_kind);
    // Random bytes and truncated messages are malformed.
    assert_eq!(c.malformed, 2 * per_kind);
    assert_eq!((calm.counts.dropped(), calm.most_per_tick), (0, 1));
}

#[test]
fn one_call_reads_at_most_its_cap() {
    let mut robot = Endpoint::bind(loopback()).unwrap();
    let to = robot.local_addr().unwrap();
    let attacker = UdpSocket::bind(loopback()).unwrap();
    for _ in 0..100 {
        attacker.send_to(b"junk", to).unwrap();
    }
    let (mut seen, mut capped) = (0, 0);
    let deadline = Instant::now() + Duration::from_secs(10);
    while seen < 100 && Instant::now() < deadline {
        let d = robot.drain(32, |_, _| {});
        assert!(d.datagrams <= 32, "{d:?}");
        seen += d.datagrams;
        capped += usize::from(d.capped);
    }
    assert_eq!(seen, 100);
    assert!(capped >= 3, "100 queued datagrams take at least 4 calls of 32");
    // An oversized datagram is reported as just over the limit, never as its full length.
    attacker.send_to(&[0u8; 5000], to).unwrap();
    let mut len = 0;
    for _ in 0..100 {
        if robot.drain(1, |b, _| len = b.len()).datagrams == 1 {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(len, nbh_net::team::MAX_DATAGRAM + 1);
}

#[test]
fn free_running_flood_is_bounded() {
    let key = TeamKey::derive(SECRET, TEAM).unwrap();
    let mut robot = Endpoint::bind(loopback()).unwrap();
    let to = robot.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let flooder = {
        let stop = Arc::clone(&stop);
        let key = key.clone();
        std::thread::spawn(move || {
            let attacker = UdpSocket::bind(loopback()).unwrap();
            let mut rng = XorShift(7);
            let replay = genuine(&key, 0);
            let start = Instant::now();
            let mut sent = 0usize;
            // 10,000 a second, for at most 2 s.
            while !stop.load(Ordering::Relaxed) && start.elapsed() < Duration::from_secs(2) {
                let due = (start.elapsed().as_secs_f64() * 10_000.0) as usize;
                while sent < due {
                    let _ = attacker.send_to(&junk(sent, &mut rng, &replay, &key), to);
                    sent += 1;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            sent
        })
    };
    let mut rx = Receiver::new(TEAM, 1, key, 1_000);
    let mut most = 0;
    for tick in 0..80u32 {
        let d = robot.drain(CAP, |bytes, _| {
            let _ = rx.accept(bytes, tick * 12);
        });
        most = most.max(d.datagrams + d.errors);
        std::thread::sleep(Duration::from_millis(12));
    }
    stop.store(true, Ordering::Relaxed);
    let sent = flooder.join().unwrap();
    assert!(most <= CAP);
    let c = rx.counts();
    // The captured message is new to this robot once; every later copy is a replay.
    assert!(c.accepted <= 1, "{c:?}");
    assert!(c.dropped() > 0 && c.dropped() <= sent as u64, "{c:?}, {sent} sent");
}
