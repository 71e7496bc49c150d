//! Servo states of the simulated robots, from the joint targets their programs command.
//!
//! Two modes (`--bus direct|emulated`):
//! - [`BusMode::Direct`]: each servo reaches its target within the tick (clamped to the servo's
//!   ±150° range); speed is the change per tick; load, temperature and voltage stay nominal.
//! - [`BusMode::Emulated`]: the targets go through the real bus master (`nbh_hal::dxl`) at the
//!   byte level, over an [`EmulatedLink`] to an emulated chain of DX-117 servos on Protocol 1.0 at
//!   1 Mbaud: one SYNC_WRITE of compliance and goal and 20 READs per 12 ms cycle, wire time charged
//!   at logical time. The servos respond with the emulator's first-order, compliance-shaped motion
//!   and heat up with load; the program reads back what the bus master decoded.
//!
//! Guarantees: deterministic (the emulator runs at logical time, no threads, no clock); no
//! allocation per exchange in direct mode.

use std::time::Duration;

use nbh_hal::dxl::emulator::{ChainConfig, EmulatedLink};
use nbh_hal::dxl::{BusConfig, BusMaster, JointGoal, JointState, Model, Protocol, Transport};

/// Largest servo angle either side of the centre (Dynamixel RX/DX: 150°).
const SERVO_RANGE: f64 = 2.618;
/// Reported when nothing heats the servo (direct mode), °C.
const AMBIENT: f64 = 35.0;
/// Supply voltage in direct mode, V.
const SUPPLY: f64 = 12.0;

/// How servo states are produced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BusMode {
    #[default]
    Direct,
    Emulated,
}

impl BusMode {
    pub fn parse(text: &str) -> Result<BusMode, String> {
        match text {
            "direct" => Ok(BusMode::Direct),
            "emulated" => Ok(BusMode::Emulated),
            _ => Err(format!("unknown bus mode `{text}`; use `direct` or `emulated`")),
        }
    }
}

/// One servo as the program's joint level reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoReading {
    /// rad.
    pub position: f64,
    /// rad/s.
    pub speed: f64,
    /// Signed fraction of the maximum torque.
    pub load: f64,
    /// °C.
    pub temperature: f64,
    /// V.
    pub voltage: f64,
}

enum Backend {
    Direct,
    Emulated { bus: Box<BusMaster<EmulatedLink>>, goals: Vec<JointGoal>, states: Vec<JointState> },
}

/// The servos of one robot.
pub struct ServoBank {
    backend: Backend,
    readings: Vec<ServoReading>,
    dt: f64,
}

impl ServoBank {
    /// A bank of `servos` servos (IDs 1..=servos) stepped every `dt` seconds.
    pub fn new(mode: BusMode, servos: usize, dt: f64) -> Result<ServoBank, String> {
        let n = u8::try_from(servos)
            .ok()
            .filter(|n| (1..=250).contains(n))
            .ok_or_else(|| format!("a simulated robot has 1 to 250 servos, not {servos}"))?;
        let backend = match mode {
            BusMode::Direct => Backend::Direct,
            BusMode::Emulated => {
                let baud = 1_000_000;
                let link = EmulatedLink::new(&ChainConfig::uniform(Protocol::V1, Model::Dx117, n, baud))?;
                let mut config = BusConfig::uniform(Protocol::V1, baud, Model::Dx117, 1..=n);
                config.period_us = (dt * 1e6).round() as u32;
                config.require_all = true;
                let bus = BusMaster::start(link, config).map_err(|e| format!("emulated bus: {e}"))?;
                let goals = vec![JointGoal { position: 0.0, compliance: 0.0 }; servos];
                Backend::Emulated { bus: Box::new(bus), goals, states: Vec::with_capacity(servos) }
            }
        };
        let nominal = ServoReading { temperature: AMBIENT, voltage: SUPPLY, ..ServoReading::default() };
        Ok(ServoBank { backend, readings: vec![nominal; servos], dt })
    }

    /// The states read in the last exchange (nominal before the first).
    pub fn readings(&self) -> &[ServoReading] {
        &self.readings
    }

    /// One bus cycle: sends `goals` (rad) with `stiffness` (1 = stiff … 0 = limp, as the
    /// programs command it) and reads every servo back. Missing entries hold their last value;
    /// non-finite ones are replaced by 0.
    pub fn exchange(&mut self, goals: &[f64], stiffness: &[f64]) -> Result<&[ServoReading], String> {
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        match &mut self.backend {
            Backend::Direct => {
                for (i, r) in self.readings.iter_mut().enumerate() {
                    let Some(&goal) = goals.get(i) else { continue };
                    let position = finite(goal).clamp(-SERVO_RANGE, SERVO_RANGE);
                    r.speed = (position - r.position) / self.dt;
                    r.position = position;
                }
            }
            Backend::Emulated { bus, goals: g, states } => {
                for (i, goal) in g.iter_mut().enumerate() {
                    if let Some(&p) = goals.get(i) {
                        goal.position = finite(p).clamp(-SERVO_RANGE, SERVO_RANGE);
                    }
                    if let Some(&s) = stiffness.get(i) {
                        goal.compliance = 1.0 - finite(s).clamp(0.0, 1.0);
                    }
                }
                let started = bus.transport().now();
                bus.cycle(g).map_err(|e| format!("emulated bus: {e}"))?;
                // The rest of the period passes on the bus's logical clock (the servos move on).
                bus.wait_for_period(started);
                bus.joint_states_into(states);
                for (r, s) in self.readings.iter_mut().zip(states.iter()) {
                    if s.age_cycles == u32::MAX {
                        continue;
                    }
                    *r = ServoReading {
                        position: s.position,
                        speed: s.velocity,
                        load: s.load,
                        temperature: s.temperature,
                        voltage: s.voltage,
                    };
                }
            }
        }
        Ok(&self.readings)
    }

    /// Bytes on the emulated wire so far (sent, received); zero in direct mode.
    pub fn wire_bytes(&self) -> (u64, u64) {
        match &self.backend {
            Backend::Direct => (0, 0),
            Backend::Emulated { bus, .. } => {
                let s = bus.transport().stats();
                (s.sent, s.replied)
            }
        }
    }

    /// Logical time of the emulated bus (zero in direct mode).
    pub fn bus_time(&self) -> Duration {
        match &self.backend {
            Backend::Direct => Duration::ZERO,
            Backend::Emulated { bus, .. } => bus.transport().now(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_servos_reach_their_targets_within_range() {
        let mut bank = ServoBank::new(BusMode::Direct, 3, 0.012).expect("bank");
        let r = bank.exchange(&[0.5, 9.0, f64::NAN], &[1.0; 3]).expect("exchange").to_vec();
        assert_eq!(r[0].position, 0.5);
        assert!((r[0].speed - 0.5 / 0.012).abs() < 1e-9);
        assert_eq!(r[1].position, SERVO_RANGE);
        assert_eq!(r[2].position, 0.0);
        assert_eq!(r[0].temperature, AMBIENT);
    }

    #[test]
    fn emulated_servos_move_toward_their_targets_through_the_bus() {
        let mut bank = ServoBank::new(BusMode::Emulated, 20, 0.012).expect("bank");
        let goals = [0.4; 20];
        let mut last = 0.0;
        for _ in 0..100 {
            last = bank.exchange(&goals, &[1.0; 20]).expect("exchange")[7].position;
        }
        // DX-117 positions are quantised to 300°/1024.
        assert!((last - 0.4).abs() < 0.02, "servo 8 at {last}");
        let (sent, received) = bank.wire_bytes();
        assert!(sent > 100 * 20 && received > 100 * 20 * 6, "{sent} {received}");
        // 100 periods of 12 ms passed on the bus's own clock.
        assert!(bank.bus_time() >= Duration::from_millis(1200));
    }

    #[test]
    fn emulated_and_direct_agree_on_a_held_pose() {
        let mut direct = ServoBank::new(BusMode::Direct, 4, 0.012).expect("bank");
        let mut emulated = ServoBank::new(BusMode::Emulated, 4, 0.012).expect("bank");
        let goals = [-0.3, 0.0, 0.2, 1.0];
        for _ in 0..150 {
            direct.exchange(&goals, &[1.0; 4]).expect("direct");
            emulated.exchange(&goals, &[1.0; 4]).expect("emulated");
        }
        for (d, e) in direct.readings().iter().zip(emulated.readings()) {
            assert!((d.position - e.position).abs() < 0.02, "{d:?} vs {e:?}");
        }
    }
}
