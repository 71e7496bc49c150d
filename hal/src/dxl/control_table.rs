//! Typed control tables of the supported servos: RX-64, DX-117, MX-28/64/106 (Protocol 1.0)
//! and XM430-W350 (Protocol 2.0).
//!
//! Guarantees: every register a model has is listed once with its address, size, access,
//! memory area (EEPROM survives power-off; RAM is re-initialised at power-up), default and
//! valid range; lookups by [`Reg`] or by address never panic. Addresses and defaults follow
//! the ROBOTIS e-manual pages of each model.

use std::fmt;

use super::packet::Protocol;

/// A servo model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    Rx64,
    Dx117,
    Mx28,
    Mx64,
    Mx106,
    Xm430,
}

/// Read-only or read-write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    R,
    Rw,
}

/// Where a register lives: EEPROM keeps its value over power cycles; on X-series it can only
/// be written while torque is off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Area {
    Eeprom,
    Ram,
}

/// Register names (the union over all models; each model has a subset).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Reg {
    ModelNumber,
    ModelInformation,
    FirmwareVersion,
    Id,
    BaudRate,
    ReturnDelayTime,
    CwAngleLimit,
    CcwAngleLimit,
    DriveMode,
    OperatingMode,
    SecondaryId,
    ProtocolType,
    HomingOffset,
    MovingThreshold,
    TemperatureLimit,
    MinVoltageLimit,
    MaxVoltageLimit,
    MaxTorque,
    PwmLimit,
    CurrentLimit,
    VelocityLimit,
    MaxPositionLimit,
    MinPositionLimit,
    StatusReturnLevel,
    AlarmLed,
    Shutdown,
    TorqueEnable,
    Led,
    CwComplianceMargin,
    CcwComplianceMargin,
    CwComplianceSlope,
    CcwComplianceSlope,
    DGain,
    IGain,
    PGain,
    Registered,
    HardwareErrorStatus,
    VelocityIGain,
    VelocityPGain,
    PositionDGain,
    PositionIGain,
    PositionPGain,
    BusWatchdog,
    GoalPwm,
    GoalCurrent,
    GoalVelocity,
    ProfileAcceleration,
    ProfileVelocity,
    GoalPosition,
    MovingSpeed,
    TorqueLimit,
    RealtimeTick,
    Moving,
    MovingStatus,
    PresentPwm,
    PresentCurrent,
    PresentVelocity,
    PresentPosition,
    VelocityTrajectory,
    PositionTrajectory,
    PresentSpeed,
    PresentLoad,
    PresentVoltage,
    PresentTemperature,
    Lock,
    Punch,
    /// Indirect Address n (1-based), X-series.
    IndirectAddress(u8),
    /// Indirect Data n (1-based), X-series.
    IndirectData(u8),
}

/// One register of a model's table (a servo's, `R` = [`Reg`]; the sensor board's,
/// [`ImuReg`](super::imu::ImuReg)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RegisterSpec<R = Reg> {
    pub reg: R,
    pub addr: u16,
    /// 1, 2 or 4 bytes, little-endian.
    pub size: u8,
    pub access: Access,
    pub area: Area,
    pub default: u32,
    pub min: u32,
    pub max: u32,
}

/// Table-row constructor: one argument per column keeps the tables readable.
#[allow(clippy::too_many_arguments)]
const fn r(
    reg: Reg,
    addr: u16,
    size: u8,
    access: Access,
    area: Area,
    default: u32,
    min: u32,
    max: u32,
) -> RegisterSpec {
    RegisterSpec { reg, addr, size, access, area, default, min, max }
}

use Access::{R, Rw};
use Area::{Eeprom as E, Ram as M};

/// RX-64 and DX-117 share one layout (model number differs; filled in by `Model::registers`).
const RX_TABLE: &[RegisterSpec] = &[
    r(Reg::ModelNumber, 0, 2, R, E, 64, 0, 65535),
    r(Reg::FirmwareVersion, 2, 1, R, E, 24, 0, 255),
    r(Reg::Id, 3, 1, Rw, E, 1, 0, 253),
    r(Reg::BaudRate, 4, 1, Rw, E, 34, 0, 254),
    r(Reg::ReturnDelayTime, 5, 1, Rw, E, 250, 0, 254),
    r(Reg::CwAngleLimit, 6, 2, Rw, E, 0, 0, 1023),
    r(Reg::CcwAngleLimit, 8, 2, Rw, E, 1023, 0, 1023),
    r(Reg::TemperatureLimit, 11, 1, Rw, E, 80, 0, 150),
    r(Reg::MinVoltageLimit, 12, 1, Rw, E, 60, 50, 250),
    r(Reg::MaxVoltageLimit, 13, 1, Rw, E, 190, 50, 250),
    r(Reg::MaxTorque, 14, 2, Rw, E, 1023, 0, 1023),
    r(Reg::StatusReturnLevel, 16, 1, Rw, E, 2, 0, 2),
    r(Reg::AlarmLed, 17, 1, Rw, E, 36, 0, 127),
    r(Reg::Shutdown, 18, 1, Rw, E, 36, 0, 127),
    r(Reg::TorqueEnable, 24, 1, Rw, M, 0, 0, 1),
    r(Reg::Led, 25, 1, Rw, M, 0, 0, 1),
    r(Reg::CwComplianceMargin, 26, 1, Rw, M, 1, 0, 255),
    r(Reg::CcwComplianceMargin, 27, 1, Rw, M, 1, 0, 255),
    r(Reg::CwComplianceSlope, 28, 1, Rw, M, 32, 1, 254),
    r(Reg::CcwComplianceSlope, 29, 1, Rw, M, 32, 1, 254),
    r(Reg::GoalPosition, 30, 2, Rw, M, 512, 0, 1023),
    r(Reg::MovingSpeed, 32, 2, Rw, M, 0, 0, 1023),
    r(Reg::TorqueLimit, 34, 2, Rw, M, 1023, 0, 1023),
    r(Reg::PresentPosition, 36, 2, R, M, 512, 0, 1023),
    r(Reg::PresentSpeed, 38, 2, R, M, 0, 0, 2047),
    r(Reg::PresentLoad, 40, 2, R, M, 0, 0, 2047),
    r(Reg::PresentVoltage, 42, 1, R, M, 148, 0, 255),
    r(Reg::PresentTemperature, 43, 1, R, M, 30, 0, 255),
    r(Reg::Registered, 44, 1, R, M, 0, 0, 1),
    r(Reg::Moving, 46, 1, R, M, 0, 0, 1),
    r(Reg::Lock, 47, 1, Rw, M, 0, 0, 1),
    r(Reg::Punch, 48, 2, Rw, M, 32, 0, 1023),
];

/// MX-28/64/106 with Protocol 1.0 firmware.
const MX_TABLE: &[RegisterSpec] = &[
    r(Reg::ModelNumber, 0, 2, R, E, 29, 0, 65535),
    r(Reg::FirmwareVersion, 2, 1, R, E, 36, 0, 255),
    r(Reg::Id, 3, 1, Rw, E, 1, 0, 253),
    r(Reg::BaudRate, 4, 1, Rw, E, 34, 0, 254),
    r(Reg::ReturnDelayTime, 5, 1, Rw, E, 250, 0, 254),
    r(Reg::CwAngleLimit, 6, 2, Rw, E, 0, 0, 4095),
    r(Reg::CcwAngleLimit, 8, 2, Rw, E, 4095, 0, 4095),
    r(Reg::TemperatureLimit, 11, 1, Rw, E, 80, 0, 99),
    r(Reg::MinVoltageLimit, 12, 1, Rw, E, 60, 50, 160),
    r(Reg::MaxVoltageLimit, 13, 1, Rw, E, 160, 50, 160),
    r(Reg::MaxTorque, 14, 2, Rw, E, 1023, 0, 1023),
    r(Reg::StatusReturnLevel, 16, 1, Rw, E, 2, 0, 2),
    r(Reg::AlarmLed, 17, 1, Rw, E, 36, 0, 127),
    r(Reg::Shutdown, 18, 1, Rw, E, 36, 0, 127),
    r(Reg::TorqueEnable, 24, 1, Rw, M, 0, 0, 1),
    r(Reg::Led, 25, 1, Rw, M, 0, 0, 1),
    r(Reg::DGain, 26, 1, Rw, M, 0, 0, 254),
    r(Reg::IGain, 27, 1, Rw, M, 0, 0, 254),
    r(Reg::PGain, 28, 1, Rw, M, 32, 0, 254),
    r(Reg::GoalPosition, 30, 2, Rw, M, 2048, 0, 4095),
    r(Reg::MovingSpeed, 32, 2, Rw, M, 0, 0, 1023),
    r(Reg::TorqueLimit, 34, 2, Rw, M, 1023, 0, 1023),
    r(Reg::PresentPosition, 36, 2, R, M, 2048, 0, 4095),
    r(Reg::PresentSpeed, 38, 2, R, M, 0, 0, 2047),
    r(Reg::PresentLoad, 40, 2, R, M, 0, 0, 2047),
    r(Reg::PresentVoltage, 42, 1, R, M, 120, 0, 255),
    r(Reg::PresentTemperature, 43, 1, R, M, 30, 0, 255),
    r(Reg::Registered, 44, 1, R, M, 0, 0, 1),
    r(Reg::Moving, 46, 1, R, M, 0, 0, 1),
    r(Reg::Lock, 47, 1, Rw, M, 0, 0, 1),
    r(Reg::Punch, 48, 2, Rw, M, 0, 0, 1023),
];

/// XM430-W350 (Protocol 2.0), indirect addresses/data 1–28 included.
const XM_TABLE: &[RegisterSpec] = &[
    r(Reg::ModelNumber, 0, 2, R, E, 1020, 0, 65535),
    r(Reg::ModelInformation, 2, 4, R, E, 0, 0, u32::MAX),
    r(Reg::FirmwareVersion, 6, 1, R, E, 45, 0, 255),
    r(Reg::Id, 7, 1, Rw, E, 1, 0, 252),
    r(Reg::BaudRate, 8, 1, Rw, E, 1, 0, 7),
    r(Reg::ReturnDelayTime, 9, 1, Rw, E, 250, 0, 254),
    r(Reg::DriveMode, 10, 1, Rw, E, 0, 0, 13),
    r(Reg::OperatingMode, 11, 1, Rw, E, 3, 0, 16),
    r(Reg::SecondaryId, 12, 1, Rw, E, 255, 0, 255),
    r(Reg::ProtocolType, 13, 1, Rw, E, 2, 1, 2),
    r(Reg::HomingOffset, 20, 4, Rw, E, 0, 0, u32::MAX),
    r(Reg::MovingThreshold, 24, 4, Rw, E, 10, 0, 1023),
    r(Reg::TemperatureLimit, 31, 1, Rw, E, 80, 0, 100),
    r(Reg::MaxVoltageLimit, 32, 2, Rw, E, 160, 95, 160),
    r(Reg::MinVoltageLimit, 34, 2, Rw, E, 95, 95, 160),
    r(Reg::PwmLimit, 36, 2, Rw, E, 885, 0, 885),
    r(Reg::CurrentLimit, 38, 2, Rw, E, 1193, 0, 1193),
    r(Reg::VelocityLimit, 44, 4, Rw, E, 200, 0, 1023),
    r(Reg::MaxPositionLimit, 48, 4, Rw, E, 4095, 0, 4095),
    r(Reg::MinPositionLimit, 52, 4, Rw, E, 0, 0, 4095),
    r(Reg::Shutdown, 63, 1, Rw, E, 52, 0, 255),
    r(Reg::TorqueEnable, 64, 1, Rw, M, 0, 0, 1),
    r(Reg::Led, 65, 1, Rw, M, 0, 0, 1),
    r(Reg::StatusReturnLevel, 68, 1, Rw, M, 2, 0, 2),
    r(Reg::Registered, 69, 1, R, M, 0, 0, 1),
    r(Reg::HardwareErrorStatus, 70, 1, R, M, 0, 0, 255),
    r(Reg::VelocityIGain, 76, 2, Rw, M, 1920, 0, 16383),
    r(Reg::VelocityPGain, 78, 2, Rw, M, 100, 0, 16383),
    r(Reg::PositionDGain, 80, 2, Rw, M, 0, 0, 16383),
    r(Reg::PositionIGain, 82, 2, Rw, M, 0, 0, 16383),
    r(Reg::PositionPGain, 84, 2, Rw, M, 800, 0, 16383),
    r(Reg::BusWatchdog, 98, 1, Rw, M, 0, 0, 127),
    r(Reg::GoalPwm, 100, 2, Rw, M, 885, 0, 65535),
    r(Reg::GoalCurrent, 102, 2, Rw, M, 0, 0, 65535),
    r(Reg::GoalVelocity, 104, 4, Rw, M, 0, 0, u32::MAX),
    r(Reg::ProfileAcceleration, 108, 4, Rw, M, 0, 0, 32767),
    r(Reg::ProfileVelocity, 112, 4, Rw, M, 0, 0, 32767),
    r(Reg::GoalPosition, 116, 4, Rw, M, 2048, 0, 4095),
    r(Reg::RealtimeTick, 120, 2, R, M, 0, 0, 32767),
    r(Reg::Moving, 122, 1, R, M, 0, 0, 1),
    r(Reg::MovingStatus, 123, 1, R, M, 0, 0, 255),
    r(Reg::PresentPwm, 124, 2, R, M, 0, 0, 65535),
    r(Reg::PresentCurrent, 126, 2, R, M, 0, 0, 65535),
    r(Reg::PresentVelocity, 128, 4, R, M, 0, 0, u32::MAX),
    r(Reg::PresentPosition, 132, 4, R, M, 2048, 0, u32::MAX),
    r(Reg::VelocityTrajectory, 136, 4, R, M, 0, 0, u32::MAX),
    r(Reg::PositionTrajectory, 140, 4, R, M, 0, 0, u32::MAX),
    r(Reg::PresentVoltage, 144, 2, R, M, 120, 0, 65535),
    r(Reg::PresentTemperature, 146, 1, R, M, 30, 0, 255),
];

/// First Indirect Address register on X-series; 28 of them, 2 bytes each.
pub const XM_INDIRECT_ADDRESS_1: u16 = 168;
/// First Indirect Data register on X-series; 28 of them, 1 byte each.
pub const XM_INDIRECT_DATA_1: u16 = 224;
/// Number of indirect address/data pairs emulated (the first bank).
pub const XM_INDIRECT_COUNT: u8 = 28;

/// See [`Model::receive_buffer_len`].
pub const XM430_RECEIVE_BUFFER_LEN: usize = 512;

impl Model {
    /// All models, in a fixed order.
    pub const ALL: [Model; 6] = [Model::Rx64, Model::Dx117, Model::Mx28, Model::Mx64, Model::Mx106, Model::Xm430];

    /// The protocol this model's firmware speaks.
    pub fn protocol(self) -> Protocol {
        match self {
            Model::Xm430 => Protocol::V2,
            _ => Protocol::V1,
        }
    }

    /// `Ok` if this model's firmware speaks `protocol`; otherwise the message that says so.
    pub fn check_protocol(self, protocol: Protocol) -> Result<(), String> {
        if self.protocol() == protocol {
            return Ok(());
        }
        Err(format!(
            "{self} speaks Protocol {}, not Protocol {protocol}: pick a matching --model or --protocol",
            self.protocol()
        ))
    }

    /// Longest instruction packet (header to checksum) the firmware takes; a header that
    /// announces more is noise to it. Protocol 1.0: the protocol's limit (LEN ≤ 250, see
    /// [`super::protocol1::MAX_LEN`]). XM430: ROBOTIS publishes no figure (only that the
    /// buffer is "way larger than 255", DynamixelSDK issue #458); we take 512 bytes, which
    /// holds the longest packet the emulated table needs (a WRITE of all 252 bytes with
    /// worst-case stuffing: 348) and a SYNC_WRITE of 6 bytes to 70 servos (504).
    pub fn receive_buffer_len(self) -> usize {
        match self {
            Model::Xm430 => XM430_RECEIVE_BUFFER_LEN,
            _ => self.protocol().max_packet_len(),
        }
    }

    /// Value of the Model Number register.
    pub fn model_number(self) -> u16 {
        match self {
            Model::Rx64 => 64,
            Model::Dx117 => 117,
            Model::Mx28 => 29,
            Model::Mx64 => 310,
            Model::Mx106 => 320,
            Model::Xm430 => 1020,
        }
    }

    /// The model with this Model Number, if supported.
    pub fn from_model_number(number: u16) -> Option<Model> {
        Model::ALL.into_iter().find(|m| m.model_number() == number)
    }

    /// Name as ROBOTIS writes it.
    pub fn name(self) -> &'static str {
        match self {
            Model::Rx64 => "RX-64",
            Model::Dx117 => "DX-117",
            Model::Mx28 => "MX-28",
            Model::Mx64 => "MX-64",
            Model::Mx106 => "MX-106",
            Model::Xm430 => "XM430-W350",
        }
    }

    /// Parses the CLI spelling: rx64, dx117, mx28, mx64, mx106, xm430.
    pub fn parse(text: &str) -> Result<Model, String> {
        let t = text.trim().to_ascii_lowercase().replace(['-', '_'], "");
        Ok(match t.as_str() {
            "rx64" => Model::Rx64,
            "dx117" => Model::Dx117,
            "mx28" => Model::Mx28,
            "mx64" => Model::Mx64,
            "mx106" => Model::Mx106,
            "xm430" | "xm430w350" => Model::Xm430,
            _ => {
                return Err(format!("unknown servo model `{text}`: use rx64, dx117, mx28, mx64, mx106 or xm430"));
            }
        })
    }

    /// True for MX and X firmware, which answer BULK_READ (P1) / SYNC_READ (P2). RX/DX-class
    /// firmware is read one servo at a time (see the reference: BULK_READ is MX-only).
    pub fn supports_group_read(self) -> bool {
        !matches!(self, Model::Rx64 | Model::Dx117)
    }

    fn base_table(self) -> &'static [RegisterSpec] {
        match self {
            Model::Rx64 | Model::Dx117 => RX_TABLE,
            Model::Mx28 | Model::Mx64 | Model::Mx106 => MX_TABLE,
            Model::Xm430 => XM_TABLE,
        }
    }

    /// Bytes of control table the emulator keeps (highest address + size).
    pub fn table_len(self) -> usize {
        match self {
            Model::Xm430 => usize::from(XM_INDIRECT_DATA_1) + usize::from(XM_INDIRECT_COUNT),
            _ => 50,
        }
    }

    /// All registers of this model in address order (indirect registers included).
    pub fn registers(self) -> impl Iterator<Item = RegisterSpec> {
        let number = u32::from(self.model_number());
        let base = self.base_table().iter().map(move |spec| {
            let mut spec = *spec;
            if spec.reg == Reg::ModelNumber {
                spec.default = number;
            }
            spec
        });
        let indirect = (self == Model::Xm430).then_some(()).into_iter().flat_map(|_| {
            let addresses = (1..=XM_INDIRECT_COUNT).map(|n| {
                let data = u32::from(XM_INDIRECT_DATA_1) + u32::from(n) - 1;
                r(Reg::IndirectAddress(n), XM_INDIRECT_ADDRESS_1 + 2 * (u16::from(n) - 1), 2, Rw, M, data, 64, 661)
            });
            let data = (1..=XM_INDIRECT_COUNT)
                .map(|n| r(Reg::IndirectData(n), XM_INDIRECT_DATA_1 + u16::from(n) - 1, 1, Rw, M, 0, 0, 255));
            addresses.chain(data)
        });
        base.chain(indirect)
    }

    /// The spec of `reg`, if this model has it.
    pub fn register(self, reg: Reg) -> Option<RegisterSpec> {
        self.registers().find(|spec| spec.reg == reg)
    }

    /// The register that starts at `addr`, if any.
    pub fn register_at(self, addr: u16) -> Option<RegisterSpec> {
        self.registers().find(|spec| spec.addr == addr)
    }

    /// The register that contains byte `addr` (start or inside).
    pub fn register_containing(self, addr: u16) -> Option<RegisterSpec> {
        self.registers().find(|spec| spec.addr <= addr && addr < spec.addr + u16::from(spec.size))
    }

    /// Parses a register name as printed by `nbh dxl` (e.g. `present_position`).
    pub fn register_by_name(self, name: &str) -> Option<RegisterSpec> {
        let wanted = name.trim().to_ascii_lowercase().replace(['-', '_', ' '], "");
        self.registers().find(|spec| reg_name(spec.reg).replace('_', "") == wanted)
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// snake_case name of a register, as the CLI prints and accepts it.
pub fn reg_name(reg: Reg) -> String {
    match reg {
        Reg::IndirectAddress(n) => format!("indirect_address_{n}"),
        Reg::IndirectData(n) => format!("indirect_data_{n}"),
        other => {
            let debug = format!("{other:?}");
            let mut out = String::with_capacity(debug.len() + 4);
            for (i, c) in debug.chars().enumerate() {
                if c.is_ascii_uppercase() && i > 0 {
                    out.push('_');
                }
                out.push(c.to_ascii_lowercase());
            }
            out
        }
    }
}

/// Bits of the X-series Hardware Error Status register (addr 70).
pub mod hardware_error {
    pub const INPUT_VOLTAGE: u8 = 1 << 0;
    pub const OVERHEATING: u8 = 1 << 2;
    pub const MOTOR_ENCODER: u8 = 1 << 3;
    pub const ELECTRICAL_SHOCK: u8 = 1 << 4;
    pub const OVERLOAD: u8 = 1 << 5;
}

/// Baud rate in bit/s for a Baud Rate register value of `model`, if the value is defined.
pub fn baud_of_register(model: Model, value: u8) -> Option<u32> {
    protocol_baud_of_register(model.protocol(), value)
}

/// Baud rate in bit/s for a Baud Rate register value in the encoding of the devices of
/// `protocol` (Protocol 1.0: 2 000 000 / (value + 1); Protocol 2.0: the X-series codes 0–7).
/// The attitude sensor board ([`super::imu`]) uses its bus's encoding.
pub fn protocol_baud_of_register(protocol: Protocol, value: u8) -> Option<u32> {
    match protocol {
        Protocol::V1 => Some(2_000_000 / (u32::from(value) + 1)),
        Protocol::V2 => match value {
            0 => Some(9_600),
            1 => Some(57_600),
            2 => Some(115_200),
            3 => Some(1_000_000),
            4 => Some(2_000_000),
            5 => Some(3_000_000),
            6 => Some(4_000_000),
            7 => Some(4_500_000),
            _ => None,
        },
    }
}

/// The Baud Rate register value that gives `baud` on `model` (within 3 %), if any.
pub fn register_of_baud(model: Model, baud: u32) -> Option<u8> {
    protocol_register_of_baud(model.protocol(), baud)
}

/// The Baud Rate register value that gives `baud` (within 3 %) in `protocol`'s encoding, if any.
pub fn protocol_register_of_baud(protocol: Protocol, baud: u32) -> Option<u8> {
    (0..=254u8)
        .filter_map(|v| protocol_baud_of_register(protocol, v).map(|b| (b.abs_diff(baud), v)))
        .filter(|&(diff, _)| u64::from(diff) * 100 <= u64::from(baud) * 3)
        .min()
        .map(|(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_have_no_overlapping_registers() {
        for model in Model::ALL {
            let regs: Vec<_> = model.registers().collect();
            for pair in regs.windows(2) {
                assert!(
                    pair[0].addr + u16::from(pair[0].size) <= pair[1].addr,
                    "{model}: {:?} overlaps {:?}",
                    pair[0],
                    pair[1]
                );
            }
            let last = regs.last().map(|s| usize::from(s.addr) + usize::from(s.size)).unwrap_or(0);
            assert!(last <= model.table_len(), "{model}: table_len too small");
        }
    }

    #[test]
    fn reference_addresses() {
        assert_eq!(Model::Rx64.register(Reg::PresentPosition).map(|s| s.addr), Some(36));
        assert_eq!(Model::Dx117.register(Reg::ModelNumber).map(|s| s.default), Some(117));
        assert_eq!(Model::Xm430.register(Reg::GoalPosition).map(|s| (s.addr, s.size)), Some((116, 4)));
        assert_eq!(Model::Xm430.register(Reg::StatusReturnLevel).map(|s| s.addr), Some(68));
        assert_eq!(Model::Xm430.register_by_name("present_temperature").map(|s| s.addr), Some(146));
        assert_eq!(Model::Xm430.register(Reg::IndirectAddress(2)).map(|s| (s.addr, s.default)), Some((170, 225)));
    }

    #[test]
    fn baud_registers() {
        assert_eq!(register_of_baud(Model::Rx64, 1_000_000), Some(1));
        assert_eq!(register_of_baud(Model::Rx64, 57_600), Some(34));
        assert_eq!(register_of_baud(Model::Xm430, 1_000_000), Some(3));
    }
}
