//! The simulated team network: byte messages broadcast to teammates with seeded latency, jitter
//! and loss, like UDP on the field's WLAN.
//!
//! Guarantees: deterministic for a seed (its own random stream, queue ordered by delivery tick,
//! then send order); a message is delivered at most once to each teammate, never to its sender
//! or to the other team, and never before `latency` has passed; messages that are too large or
//! that find the queue full are refused with an error and counted, never silently lost.
//!
//! The network carries bytes: the simulated robots send the team messages of `nbh_net` (the
//! same codec, HMAC tag included, that robots send over UDP), signed with keys derived from
//! [`SIM_TEAM_SECRET`].

use std::collections::BTreeMap;
use std::fmt;

use crate::config::NetworkConfig;
use crate::rng::Rng;

/// The secret the simulated robots derive their team keys from (`nbh_net::team::TeamKey::derive`
/// with the team number). Public by design: a simulation has nothing to protect, and robots take
/// their secret from their own config.
pub const SIM_TEAM_SECRET: &[u8] = b"nbh simulated team network";

/// A delivered message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Message {
    /// Sending robot (world index).
    pub from: usize,
    /// Tick at which it was sent.
    pub sent: u64,
    pub bytes: Vec<u8>,
}

/// Counters of what the network did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NetworkStats {
    /// Copies queued for delivery (one per teammate).
    pub queued: u64,
    /// Copies lost on the way (the configured loss).
    pub lost: u64,
    /// Copies handed to receivers.
    pub delivered: u64,
    /// Sends refused (too large, queue full, unknown sender).
    pub refused: u64,
}

/// Why a send was refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SendError {
    TooLarge { len: usize, max: usize },
    QueueFull { capacity: usize },
    UnknownRobot { robot: usize, robots: usize },
}

impl fmt::Display for SendError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SendError::TooLarge { len, max } => {
                write!(f, "team message of {len} bytes exceeds the limit of {max} (network.max_message)")
            }
            SendError::QueueFull { capacity } => write!(
                f,
                "team network queue is full ({capacity} messages in flight; send less often or raise network.capacity)"
            ),
            SendError::UnknownRobot { robot, robots } => {
                write!(f, "robot {robot} sent a team message, but the network has robots 0..{robots}")
            }
        }
    }
}

impl std::error::Error for SendError {}

/// The network of one match.
#[derive(Clone, Debug, PartialEq)]
pub struct SimNetwork {
    config: NetworkConfig,
    dt: f64,
    /// Team of each robot (0 home, 1 away).
    teams: Vec<u8>,
    rng: Rng,
    seq: u64,
    /// (receiver, delivery tick, sequence) → message.
    queue: BTreeMap<(usize, u64, u64), Message>,
    stats: NetworkStats,
    /// Bit i: robot i's messages never arrive (a team variant without its team level).
    silenced: u32,
}

impl SimNetwork {
    /// A network for `home` + `away` robots (world indices: home first), base period `dt`.
    pub fn new(config: &NetworkConfig, dt: f64, seed: u64, home: usize, away: usize) -> SimNetwork {
        let mut teams = vec![0u8; home];
        teams.resize(home + away, 1);
        SimNetwork {
            config: config.clone(),
            dt,
            teams,
            rng: Rng::stream(seed, 3),
            seq: 0,
            queue: BTreeMap::new(),
            stats: NetworkStats::default(),
            silenced: 0,
        }
    }

    /// From now on every copy robot `robot` sends is lost (counted in `lost`), as if its radio
    /// were off: its teammates decide without it. The random draws are made as before, so the
    /// other robots' network is unchanged. False for an unknown robot.
    pub fn silence(&mut self, robot: usize) -> bool {
        let known = robot < self.teams.len() && robot < 32;
        if known {
            self.silenced |= 1 << robot;
        }
        known
    }

    /// Broadcasts `bytes` from robot `from` at tick `now` to its teammates.
    pub fn send(&mut self, from: usize, now: u64, bytes: &[u8]) -> Result<(), SendError> {
        let refused = |s: &mut Self, e| {
            s.stats.refused += 1;
            Err(e)
        };
        let Some(&team) = self.teams.get(from) else {
            return refused(self, SendError::UnknownRobot { robot: from, robots: self.teams.len() });
        };
        if bytes.len() > self.config.max_message {
            return refused(self, SendError::TooLarge { len: bytes.len(), max: self.config.max_message });
        }
        let mates = self.teams.iter().enumerate().filter(|&(i, &t)| t == team && i != from).count();
        if self.queue.len() + mates > self.config.capacity {
            return refused(self, SendError::QueueFull { capacity: self.config.capacity });
        }
        for to in 0..self.teams.len() {
            if to == from || self.teams[to] != team {
                continue;
            }
            // Draw both numbers for every copy, so the stream does not depend on the outcome.
            let lost = self.rng.chance(self.config.loss) || self.silenced & (1 << from) != 0;
            let delay = self.config.latency + self.config.jitter * self.rng.uniform();
            if lost {
                self.stats.lost += 1;
                continue;
            }
            let at = now.saturating_add(((delay / self.dt).ceil().max(0.0) as u64).max(1));
            self.seq += 1;
            self.queue.insert((to, at, self.seq), Message { from, sent: now, bytes: bytes.to_vec() });
            self.stats.queued += 1;
        }
        Ok(())
    }

    /// The next message for robot `to` that has arrived by tick `now`, oldest first.
    pub fn receive(&mut self, to: usize, now: u64) -> Option<Message> {
        let key = *self.queue.range((to, 0, 0)..=(to, now, u64::MAX)).next()?.0;
        self.stats.delivered += 1;
        self.queue.remove(&key)
    }

    /// Messages in flight.
    pub fn in_flight(&self) -> usize {
        self.queue.len()
    }

    /// What happened so far.
    pub fn stats(&self) -> NetworkStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net(loss: f64, seed: u64) -> SimNetwork {
        let config = NetworkConfig { latency: 0.05, jitter: 0.0, loss, max_message: 16, capacity: 8 };
        SimNetwork::new(&config, 0.01, seed, 2, 2)
    }

    #[test]
    fn delivers_to_teammates_only_after_the_latency() {
        let mut n = net(0.0, 1);
        n.send(0, 10, b"hi").unwrap();
        assert_eq!(n.receive(1, 14), None, "too early");
        assert_eq!(n.receive(2, 100), None, "other team");
        assert_eq!(n.receive(0, 100), None, "sender");
        let m = n.receive(1, 15).unwrap();
        assert_eq!((m.from, m.sent, m.bytes.as_slice()), (0, 10, &b"hi"[..]));
        assert_eq!(n.receive(1, 100), None, "at most once");
        assert_eq!(n.stats().delivered, 1);
    }

    #[test]
    fn refuses_and_counts_oversized_and_overflowing_sends() {
        let mut n = net(0.0, 1);
        assert_eq!(n.send(0, 0, &[0; 17]), Err(SendError::TooLarge { len: 17, max: 16 }));
        assert_eq!(n.send(9, 0, b"x"), Err(SendError::UnknownRobot { robot: 9, robots: 4 }));
        for _ in 0..8 {
            n.send(0, 0, b"x").unwrap();
        }
        assert_eq!(n.send(0, 0, b"x"), Err(SendError::QueueFull { capacity: 8 }));
        assert_eq!(n.stats().refused, 3);
    }

    #[test]
    fn loss_is_seeded_and_about_the_configured_rate() {
        let run = |seed| {
            let mut n = net(0.3, seed);
            let mut got = Vec::new();
            for t in 0..1000 {
                n.send(2, t, &[t as u8]).unwrap();
                while let Some(m) = n.receive(3, t) {
                    got.push(m.bytes[0]);
                }
            }
            (got, n.stats())
        };
        let (a, stats) = run(5);
        assert_eq!(run(5).0, a);
        assert_ne!(run(6).0, a);
        let rate = stats.lost as f64 / 1000.0;
        assert!((rate - 0.3).abs() < 0.05, "{rate}");
    }

    #[test]
    fn a_silenced_robot_reaches_nobody_and_the_others_are_unchanged() {
        let run = |silence: bool| {
            let config = NetworkConfig { latency: 0.05, jitter: 0.0, loss: 0.0, max_message: 16, capacity: 64 };
            let mut n = SimNetwork::new(&config, 0.01, 7, 2, 2);
            if silence {
                assert!(n.silence(2));
            }
            let mut got = [0, 0];
            for t in 0..50 {
                n.send(2, t, b"a").unwrap();
                n.send(3, t, b"b").unwrap();
                while let Some(m) = n.receive(2, t) {
                    got[0] += usize::from(m.from == 3);
                }
                while let Some(m) = n.receive(3, t) {
                    got[1] += usize::from(m.from == 2);
                }
            }
            for t in 50..100 {
                while let Some(m) = n.receive(2, t) {
                    got[0] += usize::from(m.from == 3);
                }
                while let Some(m) = n.receive(3, t) {
                    got[1] += usize::from(m.from == 2);
                }
            }
            got
        };
        assert_eq!(run(false), [50, 50]);
        assert_eq!(run(true), [50, 0], "robot 2's messages never arrive; robot 3's still do");
        assert!(!net(0.0, 1).silence(4));
    }
}
