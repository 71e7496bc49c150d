//! One emulated servo: its control table bytes with the EEPROM/RAM and access rules, indirect
//! addressing (X-series), REG_WRITE/ACTION, and a simple physical model (first-order position
//! response shaped by compliance and limited by speed, load from the tracking error,
//! temperature that rises with load, supply voltage that sags with load) with the hardware
//! error bits it raises (overheating, overload, input voltage, angle limit).
//!
//! Guarantees: no access can panic or write outside the table; a refused write changes
//! nothing; the model is a pure function of the writes and the time steps (deterministic).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::dxl::control_table::{
    Access, Area, Model, Reg, RegisterSpec, XM_INDIRECT_ADDRESS_1, XM_INDIRECT_COUNT, XM_INDIRECT_DATA_1,
    hardware_error,
};
use crate::dxl::packet::{P1Error, P2ErrorCode, Protocol};

/// Why a write or read was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccessError {
    /// Beyond the table or into no register.
    OutOfTable,
    /// The register is read-only.
    ReadOnly,
    /// EEPROM is locked (P1 Lock = 1) or torque is on (X-series EEPROM rule).
    EepromLocked,
    /// The value is outside the register's range.
    Range,
}

impl AccessError {
    /// The status ERR byte this refusal produces.
    pub fn status_byte(self, protocol: Protocol) -> u8 {
        match protocol {
            Protocol::V1 => match self {
                AccessError::OutOfTable | AccessError::ReadOnly | AccessError::Range | AccessError::EepromLocked => {
                    P1Error::RANGE
                }
            },
            Protocol::V2 => match self {
                AccessError::OutOfTable | AccessError::ReadOnly | AccessError::EepromLocked => {
                    P2ErrorCode::Access as u8
                }
                AccessError::Range => P2ErrorCode::DataRange as u8,
            },
        }
    }
}

/// Environment constants of the physical model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Physics {
    /// Supply voltage, V.
    pub supply: f64,
    /// Ambient (and power-up) temperature, °C.
    pub ambient: f64,
    /// Position time constant at the default compliance (slope 32 / default P gain), s.
    pub tau: f64,
    /// Temperature rise at full continuous load, °C.
    pub heat_at_full_load: f64,
    /// Thermal time constant, s.
    pub thermal_tau: f64,
}

impl Physics {
    /// Defaults per protocol: RX/DX on 14.8 V, X-series on 12 V.
    pub fn for_protocol(protocol: Protocol) -> Physics {
        Physics {
            supply: if protocol == Protocol::V1 { 14.8 } else { 12.0 },
            ambient: 30.0,
            tau: 0.02,
            heat_at_full_load: 60.0,
            thermal_tau: 120.0,
        }
    }
}

/// An emulated servo.
pub struct Servo {
    model: Model,
    table: Vec<u8>,
    registered: Option<(u16, Vec<u8>)>,
    /// Position in register units (continuous).
    position: f64,
    velocity: f64,
    load: f64,
    temperature: f64,
    overload_time: f64,
    angle_limit_error: bool,
    /// Error bits forced by fault injection, in P1 ERR layout (mapped for X-series).
    pub forced_errors: u8,
    physics: Physics,
}

/// Register lookup, memoised per model: a flat table for the fixed registers (the physics reads
/// a dozen per step, for every servo, many times per bus cycle), a map for the indirect ones.
fn spec(model: Model, reg: Reg) -> RegisterSpec {
    static FLAT: OnceLock<Vec<Option<RegisterSpec>>> = OnceLock::new();
    static INDIRECT: OnceLock<BTreeMap<(Model, Reg), RegisterSpec>> = OnceLock::new();
    // A register the model lacks reads as 0 and ignores writes (size 0).
    let missing =
        RegisterSpec { reg, addr: 0, size: 0, access: Access::R, area: Area::Ram, default: 0, min: 0, max: 0 };
    let model_index = Model::ALL.iter().position(|&m| m == model).unwrap_or(0);
    match slot(reg) {
        Some(k) => {
            let flat = FLAT.get_or_init(|| {
                let mut all = vec![None; Model::ALL.len() * FIXED_REGS];
                for (mi, m) in Model::ALL.into_iter().enumerate() {
                    for s in m.registers() {
                        if let Some(k) = slot(s.reg) {
                            all[mi * FIXED_REGS + k] = Some(s);
                        }
                    }
                }
                all
            });
            flat.get(model_index * FIXED_REGS + k).copied().flatten().unwrap_or(missing)
        }
        None => {
            let tables = INDIRECT.get_or_init(|| {
                Model::ALL.into_iter().flat_map(|m| m.registers().map(move |s| ((m, s.reg), s))).collect()
            });
            tables.get(&(model, reg)).copied().unwrap_or(missing)
        }
    }
}

/// Registers without a parameter.
const FIXED_REGS: usize = 66;

/// The index of a register without a parameter (`None` for the indirect ones).
fn slot(reg: Reg) -> Option<usize> {
    match reg {
        Reg::ModelNumber => Some(0),
        Reg::ModelInformation => Some(1),
        Reg::FirmwareVersion => Some(2),
        Reg::Id => Some(3),
        Reg::BaudRate => Some(4),
        Reg::ReturnDelayTime => Some(5),
        Reg::CwAngleLimit => Some(6),
        Reg::CcwAngleLimit => Some(7),
        Reg::DriveMode => Some(8),
        Reg::OperatingMode => Some(9),
        Reg::SecondaryId => Some(10),
        Reg::ProtocolType => Some(11),
        Reg::HomingOffset => Some(12),
        Reg::MovingThreshold => Some(13),
        Reg::TemperatureLimit => Some(14),
        Reg::MinVoltageLimit => Some(15),
        Reg::MaxVoltageLimit => Some(16),
        Reg::MaxTorque => Some(17),
        Reg::PwmLimit => Some(18),
        Reg::CurrentLimit => Some(19),
        Reg::VelocityLimit => Some(20),
        Reg::MaxPositionLimit => Some(21),
        Reg::MinPositionLimit => Some(22),
        Reg::StatusReturnLevel => Some(23),
        Reg::AlarmLed => Some(24),
        Reg::Shutdown => Some(25),
        Reg::TorqueEnable => Some(26),
        Reg::Led => Some(27),
        Reg::CwComplianceMargin => Some(28),
        Reg::CcwComplianceMargin => Some(29),
        Reg::CwComplianceSlope => Some(30),
        Reg::CcwComplianceSlope => Some(31),
        Reg::DGain => Some(32),
        Reg::IGain => Some(33),
        Reg::PGain => Some(34),
        Reg::Registered => Some(35),
        Reg::HardwareErrorStatus => Some(36),
        Reg::VelocityIGain => Some(37),
        Reg::VelocityPGain => Some(38),
        Reg::PositionDGain => Some(39),
        Reg::PositionIGain => Some(40),
        Reg::PositionPGain => Some(41),
        Reg::BusWatchdog => Some(42),
        Reg::GoalPwm => Some(43),
        Reg::GoalCurrent => Some(44),
        Reg::GoalVelocity => Some(45),
        Reg::ProfileAcceleration => Some(46),
        Reg::ProfileVelocity => Some(47),
        Reg::GoalPosition => Some(48),
        Reg::MovingSpeed => Some(49),
        Reg::TorqueLimit => Some(50),
        Reg::RealtimeTick => Some(51),
        Reg::Moving => Some(52),
        Reg::MovingStatus => Some(53),
        Reg::PresentPwm => Some(54),
        Reg::PresentCurrent => Some(55),
        Reg::PresentVelocity => Some(56),
        Reg::PresentPosition => Some(57),
        Reg::VelocityTrajectory => Some(58),
        Reg::PositionTrajectory => Some(59),
        Reg::PresentSpeed => Some(60),
        Reg::PresentLoad => Some(61),
        Reg::PresentVoltage => Some(62),
        Reg::PresentTemperature => Some(63),
        Reg::Lock => Some(64),
        Reg::Punch => Some(65),
        Reg::IndirectAddress(_) | Reg::IndirectData(_) => None,
    }
}

impl Servo {
    /// A servo at power-up with factory defaults, then `id`, `baud_register` and the given
    /// overrides (all applied to EEPROM, as if configured earlier).
    pub fn new(model: Model, id: u8, baud_register: u8, physics: Physics) -> Servo {
        let mut servo = Servo {
            model,
            table: vec![0; model.table_len()],
            registered: None,
            position: 0.0,
            velocity: 0.0,
            load: 0.0,
            temperature: physics.ambient,
            overload_time: 0.0,
            angle_limit_error: false,
            forced_errors: 0,
            physics,
        };
        servo.factory_reset(0xFF);
        servo.set(Reg::Id, u32::from(id));
        servo.set(Reg::BaudRate, u32::from(baud_register));
        servo.position = f64::from(model.position_scale().centre);
        servo.power_up();
        servo
    }

    pub fn model(&self) -> Model {
        self.model
    }

    pub fn id(&self) -> u8 {
        self.get(Reg::Id) as u8
    }

    /// Value of a register (0 if the model lacks it).
    pub fn get(&self, reg: Reg) -> u32 {
        let s = spec(self.model, reg);
        let at = usize::from(s.addr);
        (0..usize::from(s.size))
            .fold(0u32, |acc, i| acc | u32::from(self.table.get(at + i).copied().unwrap_or(0)) << (8 * i))
    }

    /// Sets a register without any access check (emulator-internal and for tests).
    pub fn set(&mut self, reg: Reg, value: u32) {
        let s = spec(self.model, reg);
        let at = usize::from(s.addr);
        for i in 0..usize::from(s.size) {
            if let Some(slot) = self.table.get_mut(at + i) {
                *slot = (value >> (8 * i)) as u8;
            }
        }
    }

    /// Restores factory defaults. `mode` as P2: 0xFF everything, 0x01 all but ID, 0x02 all
    /// but ID and baud.
    pub fn factory_reset(&mut self, mode: u8) {
        let (id, baud) = (self.get(Reg::Id), self.get(Reg::BaudRate));
        for s in self.model.registers() {
            let at = usize::from(s.addr);
            for i in 0..usize::from(s.size) {
                if let Some(slot) = self.table.get_mut(at + i) {
                    *slot = (s.default >> (8 * i)) as u8;
                }
            }
        }
        if mode == 0x01 || mode == 0x02 {
            self.set(Reg::Id, id);
        }
        if mode == 0x02 {
            self.set(Reg::BaudRate, baud);
        }
    }

    /// Power-up / reboot: RAM back to defaults (EEPROM kept), goal = present position.
    pub fn power_up(&mut self) {
        for s in self.model.registers().filter(|s| s.area == Area::Ram) {
            let at = usize::from(s.addr);
            for i in 0..usize::from(s.size) {
                if let Some(slot) = self.table.get_mut(at + i) {
                    *slot = (s.default >> (8 * i)) as u8;
                }
            }
        }
        if self.model.protocol() == Protocol::V1 {
            let max_torque = self.get(Reg::MaxTorque);
            self.set(Reg::TorqueLimit, max_torque);
        }
        self.registered = None;
        self.set(Reg::GoalPosition, self.position.round().max(0.0) as u32);
        self.refresh_present();
    }

    /// Maps an access of `len` bytes at `addr` to table addresses (indirect data resolved).
    fn resolve(&self, addr: u16, len: usize) -> Result<Vec<usize>, AccessError> {
        let end = usize::from(addr) + len;
        if len == 0 || end > self.table.len() {
            return Err(AccessError::OutOfTable);
        }
        let first_data = usize::from(XM_INDIRECT_DATA_1);
        Ok((usize::from(addr)..end)
            .map(|a| {
                if self.model == Model::Xm430 && a >= first_data && a < first_data + usize::from(XM_INDIRECT_COUNT) {
                    let slot = usize::from(XM_INDIRECT_ADDRESS_1) + 2 * (a - first_data);
                    usize::from(u16::from_le_bytes([self.table[slot], self.table[slot + 1]]))
                } else {
                    a
                }
            })
            .collect())
    }

    /// Reads `len` bytes at `addr` into `out`.
    pub fn read(&self, addr: u16, len: u16, out: &mut Vec<u8>) -> Result<(), AccessError> {
        let end = usize::from(addr) + usize::from(len);
        if len == 0 || end > self.table.len() {
            return Err(AccessError::OutOfTable);
        }
        let start = out.len();
        for a in usize::from(addr)..end {
            match self.target_of(a).and_then(|t| self.table.get(t)) {
                Some(&b) => out.push(b),
                None => {
                    out.truncate(start);
                    return Err(AccessError::OutOfTable);
                }
            }
        }
        Ok(())
    }

    /// The table address that address `a` reaches (X-series indirect data maps elsewhere).
    fn target_of(&self, a: usize) -> Option<usize> {
        let first_data = usize::from(XM_INDIRECT_DATA_1);
        if self.model == Model::Xm430 && a >= first_data && a < first_data + usize::from(XM_INDIRECT_COUNT) {
            let slot = usize::from(XM_INDIRECT_ADDRESS_1) + 2 * (a - first_data);
            Some(usize::from(u16::from_le_bytes([*self.table.get(slot)?, *self.table.get(slot + 1)?])))
        } else {
            Some(a)
        }
    }

    /// Checks a write without applying it.
    pub fn check_write(&self, addr: u16, data: &[u8]) -> Result<(), AccessError> {
        let targets = self.resolve(addr, data.len())?;
        if targets.iter().any(|&t| t >= self.table.len()) {
            return Err(AccessError::OutOfTable);
        }
        // The table as it would be after the write, read byte by byte (no copy of the table:
        // this runs for every servo on every SYNC_WRITE).
        let after = |a: usize| match targets.iter().rposition(|&t| t == a) {
            Some(k) => data[k],
            None => self.table.get(a).copied().unwrap_or(0),
        };
        let torque_on = self.get(Reg::TorqueEnable) != 0;
        let locked = self.model.protocol() == Protocol::V1 && self.get(Reg::Lock) != 0;
        for s in self.model.registers() {
            let span = usize::from(s.addr)..usize::from(s.addr) + usize::from(s.size);
            if !targets.iter().any(|t| span.contains(t)) {
                continue;
            }
            if s.access == Access::R {
                return Err(AccessError::ReadOnly);
            }
            if s.area == Area::Eeprom && (locked || (self.model == Model::Xm430 && torque_on)) {
                return Err(AccessError::EepromLocked);
            }
            if matches!(s.reg, Reg::IndirectAddress(_)) && torque_on {
                return Err(AccessError::EepromLocked);
            }
            let value = span.clone().rev().fold(0u32, |acc, a| acc << 8 | u32::from(after(a)));
            if value < s.min || value > s.max {
                return Err(AccessError::Range);
            }
        }
        Ok(())
    }

    /// Applies a write after [`Servo::check_write`]; returns the check's error otherwise.
    pub fn write(&mut self, addr: u16, data: &[u8]) -> Result<(), AccessError> {
        self.check_write(addr, data)?;
        let targets = self.resolve(addr, data.len())?;
        let goal = spec(self.model, Reg::GoalPosition);
        let goal_span = usize::from(goal.addr)..usize::from(goal.addr) + usize::from(goal.size);
        let mut goal_written = false;
        for (&t, &b) in targets.iter().zip(data) {
            self.table[t] = b;
            goal_written |= goal_span.contains(&t);
        }
        if goal_written {
            self.apply_angle_limits();
        }
        Ok(())
    }

    /// Stores a REG_WRITE for the next ACTION.
    pub fn reg_write(&mut self, addr: u16, data: &[u8]) -> Result<(), AccessError> {
        self.check_write(addr, data)?;
        self.registered = Some((addr, data.to_vec()));
        self.set(Reg::Registered, 1);
        Ok(())
    }

    /// Executes a stored REG_WRITE (ACTION).
    pub fn action(&mut self) {
        if let Some((addr, data)) = self.registered.take() {
            // Checked when registered; a refusal now (state changed since) leaves it unapplied.
            let _ = self.write(addr, &data);
        }
        self.set(Reg::Registered, 0);
    }

    fn apply_angle_limits(&mut self) {
        let (lo, hi) = match self.model.protocol() {
            Protocol::V1 => (self.get(Reg::CwAngleLimit), self.get(Reg::CcwAngleLimit)),
            Protocol::V2 => (self.get(Reg::MinPositionLimit), self.get(Reg::MaxPositionLimit)),
        };
        let goal = self.get(Reg::GoalPosition);
        self.angle_limit_error = goal < lo || goal > hi;
        if self.angle_limit_error && lo <= hi {
            self.set(Reg::GoalPosition, goal.clamp(lo, hi));
        }
    }

    /// Current hardware error conditions, in P1 ERR layout.
    pub fn hardware_errors_p1(&self) -> u8 {
        let mut bits = self.forced_errors;
        if self.temperature > f64::from(self.get(Reg::TemperatureLimit)) {
            bits |= P1Error::OVERHEATING;
        }
        let volts = self.voltage();
        let (lo, hi) =
            (f64::from(self.get(Reg::MinVoltageLimit)) / 10.0, f64::from(self.get(Reg::MaxVoltageLimit)) / 10.0);
        if volts < lo || volts > hi {
            bits |= P1Error::INPUT_VOLTAGE;
        }
        if self.overload_time > 0.5 {
            bits |= P1Error::OVERLOAD;
        }
        if self.angle_limit_error && self.model.protocol() == Protocol::V1 {
            bits |= P1Error::ANGLE_LIMIT;
        }
        bits
    }

    /// The ERR byte for a status packet, with `instruction_error` (already in the protocol's
    /// layout) merged in.
    pub fn status_error(&self, instruction_error: u8) -> u8 {
        match self.model.protocol() {
            Protocol::V1 => self.hardware_errors_p1() | instruction_error,
            Protocol::V2 => {
                let alert = if self.get(Reg::HardwareErrorStatus) != 0 { 0x80 } else { 0 };
                alert | instruction_error
            }
        }
    }

    fn voltage(&self) -> f64 {
        self.physics.supply - 0.8 * self.load.abs()
    }

    /// Time constant of the position loop for the current compliance registers; `None` when
    /// the servo exerts no torque.
    fn time_constant(&self) -> Option<f64> {
        if self.get(Reg::TorqueEnable) == 0 {
            return None;
        }
        match self.model {
            Model::Rx64 | Model::Dx117 => {
                Some(self.physics.tau * f64::from(self.get(Reg::CwComplianceSlope).max(1)) / 32.0)
            }
            Model::Mx28 | Model::Mx64 | Model::Mx106 => {
                let p = self.get(Reg::PGain);
                (p > 0).then(|| self.physics.tau * 32.0 / f64::from(p))
            }
            Model::Xm430 => {
                let p = self.get(Reg::PositionPGain);
                (p > 0).then(|| self.physics.tau * 800.0 / f64::from(p))
            }
        }
    }

    /// Advances the physical model by `dt` seconds and updates the present registers.
    pub fn step(&mut self, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        self.advance(dt);
        self.publish();
    }

    /// The present registers and the error shutdown from the model's state (after
    /// [`Servo::advance`]; a chain publishes once after several sub-steps).
    pub(crate) fn publish(&mut self) {
        self.refresh_present();
        self.apply_shutdown();
    }

    /// Advances the physical model by `dt` seconds without touching the registers.
    pub(crate) fn advance(&mut self, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        let scale = self.model.position_scale();
        let goal = f64::from(self.get(Reg::GoalPosition));
        let error = goal - self.position;
        let margin = match self.model {
            Model::Rx64 | Model::Dx117 => f64::from(self.get(Reg::CwComplianceMargin)),
            _ => 0.0,
        };
        let before = self.position;
        match self.time_constant() {
            Some(tau) if error.abs() > margin => {
                let speed_limit = match self.model.protocol() {
                    Protocol::V1 => self.model.moving_speed_limit(self.get(Reg::MovingSpeed)),
                    Protocol::V2 => self.model.no_load_speed(),
                } / scale.rad_per_unit;
                let step = error * (1.0 - (-dt / tau).exp());
                self.position += step.clamp(-speed_limit * dt, speed_limit * dt);
                // Load follows the tracking error and the stiffness: half a radian of error at
                // the default stiffness is full load.
                self.load = (error * scale.rad_per_unit / 0.5 * (self.physics.tau / tau)).clamp(-1.0, 1.0);
            }
            _ => self.load = 0.0,
        }
        self.velocity = (self.position - before) / dt;
        let torque_limit = match self.model.protocol() {
            Protocol::V1 => f64::from(self.get(Reg::TorqueLimit)) / 1023.0,
            Protocol::V2 => 1.0,
        };
        if self.load.abs() >= torque_limit.min(0.999) {
            self.overload_time += dt;
        } else {
            self.overload_time = 0.0;
        }
        let heat = self.physics.heat_at_full_load * self.load * self.load;
        let relax = 1.0 - (-dt / self.physics.thermal_tau).exp();
        self.temperature += (self.physics.ambient + heat - self.temperature) * relax;
    }

    /// Writes the present-state registers from the model.
    fn refresh_present(&mut self) {
        let m = self.model;
        let rad_s = self.velocity * m.position_scale().rad_per_unit;
        self.set(Reg::PresentPosition, self.position.round().max(0.0) as u32);
        self.set(Reg::PresentSpeed, m.speed_to_raw(rad_s));
        self.set(Reg::PresentVelocity, m.speed_to_raw(rad_s));
        self.set(Reg::PresentLoad, m.load_to_raw(self.load));
        self.set(Reg::PresentCurrent, m.load_to_raw(self.load));
        self.set(Reg::PresentVoltage, m.voltage_to_raw(self.voltage()));
        self.set(Reg::PresentTemperature, self.temperature.round().clamp(0.0, 255.0) as u32);
        let moving = self.velocity.abs() > 1.0;
        self.set(Reg::Moving, u32::from(moving));
        if m == Model::Xm430 {
            let p1 = self.hardware_errors_p1();
            let mut hw = 0u8;
            if p1 & P1Error::INPUT_VOLTAGE != 0 {
                hw |= hardware_error::INPUT_VOLTAGE;
            }
            if p1 & P1Error::OVERHEATING != 0 {
                hw |= hardware_error::OVERHEATING;
            }
            if p1 & P1Error::OVERLOAD != 0 {
                hw |= hardware_error::OVERLOAD;
            }
            self.set(Reg::HardwareErrorStatus, u32::from(hw));
        }
    }

    /// Torque off when an error in the Shutdown mask is present.
    fn apply_shutdown(&mut self) {
        let mask = self.get(Reg::Shutdown) as u8;
        let active = match self.model.protocol() {
            Protocol::V1 => self.hardware_errors_p1() & !P1Error::ANGLE_LIMIT,
            Protocol::V2 => self.get(Reg::HardwareErrorStatus) as u8,
        };
        if active & mask != 0 && self.forced_errors == 0 {
            self.set(Reg::TorqueEnable, 0);
        }
    }

    /// Continuous position in radians from centre (for tests and the simulator).
    pub fn position_rad(&self) -> f64 {
        (self.position - f64::from(self.model.position_scale().centre)) * self.model.position_scale().rad_per_unit
    }

    /// Temperature of the model, °C.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }
}
