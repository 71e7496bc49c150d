//! Start-up of the bus master: find every configured servo, check its model, and configure
//! the bus for the cycle: Status Return Level, Return Delay Time, X-series indirect addresses,
//! torque.
//!
//! The attitude sensor board, if configured, is found the same way (PING, its model number
//! checked) and given the bus's Return Delay Time; it answers no WRITE (like a servo at Status
//! Return Level 1), so its write is checked by reading it back only.
//!
//! Guarantees: a servo of the wrong model stops start-up with a message naming both models (a
//! device at the board's ID that is not the board, likewise); a servo or board that does not
//! answer is either an error (`require_all`) or starts as lost; every register written is read
//! back and compared, so a silently refused write is caught.

use std::time::Duration;

use super::bus::{BusError, BusMaster};
use super::client::ClientError;
use super::config::BusConfig;
use super::control_table::{Model, Reg, XM_INDIRECT_ADDRESS_1};
use super::imu::{IMU_MODEL_NUMBER, ImuReg};
use super::layout::XM_INDIRECT_TARGETS;
use super::packet::Protocol;
use super::transport::Transport;

/// Attempts for each start-up transaction (the bus may see noise).
const ATTEMPTS: usize = 4;

impl<T: Transport> BusMaster<T> {
    /// Connects to the servos of `config` over `transport` and configures them.
    pub fn start(transport: T, config: BusConfig) -> Result<BusMaster<T>, BusError> {
        let mut bus = BusMaster::new(transport, config)?;
        // Until configured, servos may have the factory Return Delay Time (500 µs) and the
        // adapter its latency: use generous deadlines, then the configured ones.
        let (margin, rdt) = (bus.client.margin, bus.client.return_delay);
        bus.client.margin = margin.max(Duration::from_millis(10));
        bus.client.return_delay = Duration::from_micros(510);
        let result = bus.configure_all();
        bus.client.margin = margin;
        bus.client.return_delay = rdt;
        result?;
        Ok(bus)
    }

    fn configure_all(&mut self) -> Result<(), BusError> {
        for i in 0..self.slots.len() {
            let (id, model) = (self.slots[i].id, self.slots[i].model);
            let mut result = self.configure(id, model);
            if let Err(BusError::Startup { .. }) = result {
                // Let the bus go idle past the servos' packet timeout, then try once more.
                let t = self.client.transport.now() + Duration::from_micros(u64::from(self.config.resync_idle_us));
                self.client.transport.wait_until(t);
                result = self.configure(id, model);
            }
            match result {
                Ok(()) => {}
                // Wrong models, transport failures and (with require_all) silent servos stop
                // start-up; a servo that does not get through is started as lost.
                Err(e @ BusError::Startup { .. }) if !self.config.require_all => {
                    self.missing_at_start.push(id);
                    self.startup_problems.push((id, e.to_string()));
                    let health = &mut self.slots[i].health;
                    health.lost = true;
                    health.lost_events += 1;
                    health.timeouts += 1;
                }
                Err(e) => return Err(e),
            }
        }
        self.configure_imu_board()
    }

    /// Finds and configures the sensor board, if any, with the servos' rules for a silent one.
    fn configure_imu_board(&mut self) -> Result<(), BusError> {
        let Some(id) = self.imu.as_ref().map(|b| b.id) else {
            return Ok(());
        };
        let mut result = self.configure_imu(id);
        if let Err(BusError::Startup { .. }) = result {
            let t = self.client.transport.now() + Duration::from_micros(u64::from(self.config.resync_idle_us));
            self.client.transport.wait_until(t);
            result = self.configure_imu(id);
        }
        match result {
            Ok(()) => Ok(()),
            Err(e @ BusError::Startup { .. }) if !self.config.require_all => {
                self.imu_startup_problem = Some(e.to_string());
                if let Some(board) = &mut self.imu {
                    board.health.bus.lost = true;
                    board.health.bus.lost_events += 1;
                    board.health.bus.timeouts += 1;
                }
                Ok(())
            }
            Err(e) => Err(e),
        }
    }

    fn configure_imu(&mut self, id: u8) -> Result<(), BusError> {
        let info = self.retry(id, |b| b.client.ping(id))?;
        if info.model_number != IMU_MODEL_NUMBER {
            return Err(BusError::NotImuBoard { id, found: info.model_number });
        }
        let rdt = ImuReg::ReturnDelayTime.spec().addr;
        self.write_checked(id, rdt, &[self.config.return_delay], false)
    }

    /// Retries a client operation a few times (start-up must survive a corrupted byte).
    fn retry<R>(&mut self, id: u8, mut op: impl FnMut(&mut Self) -> Result<R, ClientError>) -> Result<R, BusError> {
        let mut last = None;
        for _ in 0..ATTEMPTS {
            match op(self) {
                Ok(r) => return Ok(r),
                Err(ClientError::Transport(e)) => return Err(BusError::Transport(e)),
                Err(e) => {
                    if let ClientError::Timeout { garbage: 0, .. } = e {
                        // Total silence: maybe a phantom frame (corrupted LEN) holds the bus.
                        self.client.flush_bus()?;
                    }
                    last = Some(e);
                }
            }
        }
        Err(BusError::Startup {
            id,
            error: last.unwrap_or(ClientError::BadReply { id, what: "no attempt made".into() }),
        })
    }

    fn reg(model: Model, reg: Reg) -> Result<(u16, u16), BusError> {
        model
            .register(reg)
            .map(|s| (s.addr, u16::from(s.size)))
            .ok_or_else(|| BusError::Config(format!("{model} has no {reg:?} register")))
    }

    fn configure(&mut self, id: u8, model: Model) -> Result<(), BusError> {
        let info = self.retry(id, |b| b.client.ping(id))?;
        if info.model_number != model.model_number() {
            return Err(BusError::WrongModel { id, configured: model, found: info.model_number });
        }
        let (srl_addr, _) = Self::reg(model, Reg::StatusReturnLevel)?;
        let (rdt_addr, _) = Self::reg(model, Reg::ReturnDelayTime)?;
        let (torque_addr, _) = Self::reg(model, Reg::TorqueEnable)?;
        // Status Return Level first: after it we know which writes are answered. A servo at
        // level 0 answers no READ, so a missing answer means "write it blind".
        let current = match self.retry(id, |b| b.client.read(id, srl_addr, 1)) {
            Ok(v) => v[0],
            Err(BusError::Startup { error: ClientError::Timeout { .. }, .. }) => 0,
            Err(e) => return Err(e),
        };
        let wanted = self.config.status_return_level;
        if current != wanted {
            self.write_checked(id, srl_addr, &[wanted], current == 2)?;
        }
        let answered = wanted == 2;
        if model.protocol() == Protocol::V2 {
            // X-series EEPROM (Return Delay Time) and indirect addresses need torque off.
            self.write_checked(id, torque_addr, &[0], answered)?;
        }
        self.write_checked(id, rdt_addr, &[self.config.return_delay], answered)?;
        if model == Model::Xm430 {
            let mut bytes = Vec::with_capacity(2 * XM_INDIRECT_TARGETS.len());
            for target in XM_INDIRECT_TARGETS {
                bytes.extend_from_slice(&target.to_le_bytes());
            }
            self.write_checked(id, XM_INDIRECT_ADDRESS_1, &bytes, answered)?;
        }
        if self.config.enable_torque {
            self.write_checked(id, torque_addr, &[1], answered)?;
        }
        Ok(())
    }

    /// Writes and reads back; a mismatch means the servo refused the value.
    fn write_checked(&mut self, id: u8, addr: u16, data: &[u8], answered: bool) -> Result<(), BusError> {
        self.retry(id, |b| {
            // A missing WRITE reply is not fatal (firmware differs on whether a write that
            // changes the Status Return Level is answered); the read-back decides.
            match b.client.write(id, addr, data, answered) {
                Ok(_) | Err(ClientError::Timeout { .. }) => {}
                Err(e) => return Err(e),
            }
            let back = b.client.read(id, addr, data.len() as u16)?;
            if back != data {
                return Err(ClientError::BadReply {
                    id,
                    what: format!(
                        "wrote {data:02X?} at address {addr}, read back {back:02X?} (the servo refused the value)"
                    ),
                });
            }
            Ok(())
        })
    }
}
