//! The attitude sensor board on the servo bus: the NimbRo 2007 trunk's dual-axis accelerometer
//! (ADXL203, ±1.5 g) and two gyroscopes (ADXRS300, ±300 °/s), digitised by the bus's
//! microcontroller and read back with the servo states every cycle.
//!
//! The paper's board has no published register map, so [`IMU_TABLE`] is nbh's own
//! (docs/dxl.md): laid out like a Dynamixel control table (identity and bus settings in EEPROM
//! at 0–6, the live sample in RAM at 8–18) and spoken in the bus's protocol. This module is the
//! one implementation of that layout and of its units: the bus master decodes replies with
//! [`ImuSample::decode`] and the emulator encodes its samples with [`ImuSample::encode`]; both
//! convert with [`accel_from_raw`] / [`accel_to_raw`] and [`gyro_from_raw`] / [`gyro_to_raw`].
//!
//! Units: accelerations are signed 16-bit mg (1 mg per LSB, ±1500 = ±1.5 g), angular rates
//! signed 16-bit centidegrees per second (0.01 °/s per LSB, ±30000 = ±300 °/s). Axes are the
//! hal's trunk frame (`body/attitude.rs`): accelerometer x forward, y left, measuring the
//! specific force (a robot pitched forward by p and rolled by r reads a_x = −g·sin p,
//! a_y = g·cos p·sin r; z, the axis gravity is on when upright, is not measured); gyro x the roll
//! rate, y the pitch rate.
//!
//! Guarantees: decoding never panics on any bytes (a block of the wrong length is `None`); a
//! raw value at or beyond a sensor's range converts to the range's end and is flagged saturated,
//! never silently wrong; encoding clamps to the range and flags it (NaN gives 0, flagged).

use super::control_table::{Access, Area, RegisterSpec};

/// Model Number of the board (ours: no ROBOTIS model uses it).
pub const IMU_MODEL_NUMBER: u16 = 20300;
/// Firmware Version the emulated board reports.
pub const IMU_FIRMWARE_VERSION: u8 = 1;
/// ID of a board out of the box.
pub const IMU_DEFAULT_ID: u8 = 200;
/// The highest ID the board takes (the highest servo ID of Protocol 2.0, so one board
/// configuration works on either protocol).
pub const IMU_MAX_ID: u8 = 252;
/// Standard gravity, m/s² per g: mg to m/s² and back.
pub const STANDARD_GRAVITY: f64 = 9.806_65;
/// The accelerometer's range (ADXL203: ±1.5 g), in mg = raw units.
pub const ACCEL_RANGE_MG: i16 = 1_500;
/// The gyroscopes' range (ADXRS300: ±300 °/s), in 0.01 °/s = raw units.
pub const GYRO_RANGE_CENTIDEG_S: i16 = 30_000;

/// Register names of the board.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ImuReg {
    ModelNumber,
    FirmwareVersion,
    Id,
    BaudRate,
    ReturnDelayTime,
    /// Milliseconds between two samples (the firmware's, read-only).
    SamplePeriod,
    /// Acceleration along trunk x (forward), signed mg.
    AccelX,
    /// Acceleration along trunk y (left), signed mg.
    AccelY,
    /// Roll rate, signed 0.01 °/s.
    GyroX,
    /// Pitch rate, signed 0.01 °/s.
    GyroY,
    /// Samples taken since power-up, wrapping at 65536: a new value means a new sample.
    SampleCounter,
    /// [`imu_status`] bits of the sample.
    SensorStatus,
}

/// One register of the board's table: the servos' register type with the board's names (the
/// signed readings are read-only, so their `min`/`max` bound only raw register values).
pub type ImuRegister = RegisterSpec<ImuReg>;

const fn r(reg: ImuReg, addr: u16, size: u8, access: Access, area: Area, default: u32, max: u32) -> ImuRegister {
    ImuRegister { reg, addr, size, access, area, default, min: 0, max }
}

use Access::{R, Rw};
use Area::{Eeprom as E, Ram as M};

/// The board's control table, in address order. The Baud Rate register uses the encoding of the
/// bus's servos (`protocol_baud_of_register`); Return Delay Time is in 2 µs units, as on the
/// servos (factory 250 = 500 µs; the bus master writes its own at start-up).
pub const IMU_TABLE: [ImuRegister; 12] = [
    r(ImuReg::ModelNumber, 0, 2, R, E, IMU_MODEL_NUMBER as u32, 65_535),
    r(ImuReg::FirmwareVersion, 2, 1, R, E, IMU_FIRMWARE_VERSION as u32, 255),
    r(ImuReg::Id, 3, 1, Rw, E, IMU_DEFAULT_ID as u32, IMU_MAX_ID as u32),
    r(ImuReg::BaudRate, 4, 1, Rw, E, 1, 254),
    r(ImuReg::ReturnDelayTime, 5, 1, Rw, E, 250, 254),
    r(ImuReg::SamplePeriod, 6, 1, R, E, 2, 255),
    r(ImuReg::AccelX, 8, 2, R, M, 0, 65_535),
    r(ImuReg::AccelY, 10, 2, R, M, 0, 65_535),
    r(ImuReg::GyroX, 12, 2, R, M, 0, 65_535),
    r(ImuReg::GyroY, 14, 2, R, M, 0, 65_535),
    r(ImuReg::SampleCounter, 16, 2, R, M, 0, 65_535),
    r(ImuReg::SensorStatus, 18, 1, R, M, 0, 255),
];

/// Bytes of the board's table (highest address + size).
pub const IMU_TABLE_LEN: usize = 19;
/// The live block the bus master reads each cycle: accel x/y, gyro x/y, counter, status.
pub const IMU_LIVE_ADDR: u16 = 8;
/// Its length in bytes.
pub const IMU_LIVE_LEN: u16 = 11;

/// Bits of the Sensor Status register.
pub mod imu_status {
    /// The accelerometer's x output was at its rail (±1.5 g): the true value may be beyond.
    pub const ACCEL_X_SATURATED: u8 = 1 << 0;
    pub const ACCEL_Y_SATURATED: u8 = 1 << 1;
    /// A gyro output was at its rail (±300 °/s).
    pub const GYRO_X_SATURATED: u8 = 1 << 2;
    pub const GYRO_Y_SATURATED: u8 = 1 << 3;
    /// The sensors failed their self-test or the ADC reference is out of range: the sample's
    /// values mean nothing.
    pub const SENSOR_FAULT: u8 = 1 << 4;
}

impl ImuReg {
    /// This register's row of [`IMU_TABLE`].
    pub fn spec(self) -> ImuRegister {
        // Every name has exactly one row (checked by a test); the fallback is never taken.
        IMU_TABLE.iter().copied().find(|s| s.reg == self).unwrap_or(IMU_TABLE[0])
    }

    /// snake_case name, as `nbh dxl` prints registers.
    pub fn name(self) -> &'static str {
        match self {
            ImuReg::ModelNumber => "model_number",
            ImuReg::FirmwareVersion => "firmware_version",
            ImuReg::Id => "id",
            ImuReg::BaudRate => "baud_rate",
            ImuReg::ReturnDelayTime => "return_delay_time",
            ImuReg::SamplePeriod => "sample_period",
            ImuReg::AccelX => "accel_x",
            ImuReg::AccelY => "accel_y",
            ImuReg::GyroX => "gyro_x",
            ImuReg::GyroY => "gyro_y",
            ImuReg::SampleCounter => "sample_counter",
            ImuReg::SensorStatus => "sensor_status",
        }
    }
}

/// The register that contains byte `addr` (start or inside), if any.
pub fn imu_register_containing(addr: u16) -> Option<ImuRegister> {
    IMU_TABLE.iter().copied().find(|s| s.addr <= addr && addr < s.addr + u16::from(s.size))
}

/// One sample as the board's live registers hold it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImuSample {
    /// x, y in mg.
    pub accel: [i16; 2],
    /// x (roll rate), y (pitch rate) in 0.01 °/s.
    pub gyro: [i16; 2],
    pub counter: u16,
    /// [`imu_status`] bits.
    pub status: u8,
}

/// Offset of `reg` inside the live block.
fn live_offset(reg: ImuReg) -> usize {
    usize::from(reg.spec().addr - IMU_LIVE_ADDR)
}

impl ImuSample {
    /// The live block's bytes (addresses [`IMU_LIVE_ADDR`] ..+ [`IMU_LIVE_LEN`]).
    pub fn encode(&self) -> [u8; IMU_LIVE_LEN as usize] {
        let mut out = [0u8; IMU_LIVE_LEN as usize];
        let mut put = |reg: ImuReg, bytes: &[u8]| {
            let at = live_offset(reg);
            out[at..at + bytes.len()].copy_from_slice(bytes);
        };
        put(ImuReg::AccelX, &self.accel[0].to_le_bytes());
        put(ImuReg::AccelY, &self.accel[1].to_le_bytes());
        put(ImuReg::GyroX, &self.gyro[0].to_le_bytes());
        put(ImuReg::GyroY, &self.gyro[1].to_le_bytes());
        put(ImuReg::SampleCounter, &self.counter.to_le_bytes());
        put(ImuReg::SensorStatus, &[self.status]);
        out
    }

    /// Decodes a live block; `None` unless `data` is exactly [`IMU_LIVE_LEN`] bytes.
    pub fn decode(data: &[u8]) -> Option<ImuSample> {
        if data.len() != usize::from(IMU_LIVE_LEN) {
            return None;
        }
        let word = |reg: ImuReg| {
            let at = live_offset(reg);
            [data[at], data[at + 1]]
        };
        Some(ImuSample {
            accel: [i16::from_le_bytes(word(ImuReg::AccelX)), i16::from_le_bytes(word(ImuReg::AccelY))],
            gyro: [i16::from_le_bytes(word(ImuReg::GyroX)), i16::from_le_bytes(word(ImuReg::GyroY))],
            counter: u16::from_le_bytes(word(ImuReg::SampleCounter)),
            status: data[live_offset(ImuReg::SensorStatus)],
        })
    }

    /// The sample in SI units, with saturation from the board's bits and from the values.
    pub fn reading(&self) -> ImuReading {
        let (ax, sax) = accel_from_raw(self.accel[0]);
        let (ay, say) = accel_from_raw(self.accel[1]);
        let (gx, sgx) = gyro_from_raw(self.gyro[0]);
        let (gy, sgy) = gyro_from_raw(self.gyro[1]);
        let bit = |b: u8| self.status & b != 0;
        ImuReading {
            accel: [ax, ay],
            gyro: [gx, gy],
            saturated: Saturation {
                accel: [sax || bit(imu_status::ACCEL_X_SATURATED), say || bit(imu_status::ACCEL_Y_SATURATED)],
                gyro: [sgx || bit(imu_status::GYRO_X_SATURATED), sgy || bit(imu_status::GYRO_Y_SATURATED)],
            },
            sensor_fault: bit(imu_status::SENSOR_FAULT),
            counter: self.counter,
        }
    }
}

/// Which axes of a reading were at their sensor's range (the true value may be beyond).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    pub accel: [bool; 2],
    pub gyro: [bool; 2],
}

impl Saturation {
    pub fn any(self) -> bool {
        self.accel.iter().chain(&self.gyro).any(|&s| s)
    }
}

/// One sample in SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuReading {
    /// Specific force along trunk x (forward) and y (left), m/s²; within ±1.5 g.
    pub accel: [f64; 2],
    /// Roll rate and pitch rate, rad/s; within ±300 °/s.
    pub gyro: [f64; 2],
    pub saturated: Saturation,
    /// The board flagged the sample as meaningless ([`imu_status::SENSOR_FAULT`]).
    pub sensor_fault: bool,
    pub counter: u16,
}

impl ImuReading {
    /// The accelerations in g (the unit of `nbh_runtime::robot::Imu` and the attitude filter).
    pub fn accel_g(&self) -> [f64; 2] {
        self.accel.map(|a| a / STANDARD_GRAVITY)
    }
}

/// A raw accelerometer value (mg) to m/s², clamped to ±1.5 g; `true` if it was at or beyond
/// the range.
pub fn accel_from_raw(raw: i16) -> (f64, bool) {
    let saturated = raw.unsigned_abs() >= ACCEL_RANGE_MG.unsigned_abs();
    let mg = raw.clamp(-ACCEL_RANGE_MG, ACCEL_RANGE_MG);
    (f64::from(mg) * 1e-3 * STANDARD_GRAVITY, saturated)
}

/// m/s² to the raw accelerometer value (mg, rounded), clamped to ±1.5 g; `true` if clamped
/// (at or beyond the range) or NaN (which gives 0).
pub fn accel_to_raw(m_s2: f64) -> (i16, bool) {
    to_raw(m_s2 / STANDARD_GRAVITY * 1e3, ACCEL_RANGE_MG)
}

/// A raw gyro value (0.01 °/s) to rad/s, clamped to ±300 °/s; `true` if it was at or beyond
/// the range.
pub fn gyro_from_raw(raw: i16) -> (f64, bool) {
    let saturated = raw.unsigned_abs() >= GYRO_RANGE_CENTIDEG_S.unsigned_abs();
    let centideg = raw.clamp(-GYRO_RANGE_CENTIDEG_S, GYRO_RANGE_CENTIDEG_S);
    ((f64::from(centideg) * 0.01).to_radians(), saturated)
}

/// rad/s to the raw gyro value (0.01 °/s, rounded), clamped to ±300 °/s; `true` if clamped or
/// NaN (which gives 0).
pub fn gyro_to_raw(rad_s: f64) -> (i16, bool) {
    to_raw(rad_s.to_degrees() * 100.0, GYRO_RANGE_CENTIDEG_S)
}

fn to_raw(units: f64, range: i16) -> (i16, bool) {
    if units.is_nan() {
        return (0, true);
    }
    let limit = f64::from(range);
    let rounded = units.round();
    if rounded.abs() >= limit {
        return (if rounded < 0.0 { -range } else { range }, true);
    }
    (rounded as i16, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_address_order_without_overlaps_and_the_live_block_is_contiguous() {
        for pair in IMU_TABLE.windows(2) {
            assert!(pair[0].addr + u16::from(pair[0].size) <= pair[1].addr, "{pair:?}");
        }
        let last = IMU_TABLE[IMU_TABLE.len() - 1];
        assert_eq!(usize::from(last.addr) + usize::from(last.size), IMU_TABLE_LEN);
        let live: Vec<_> = IMU_TABLE.iter().filter(|s| s.area == Area::Ram).collect();
        assert_eq!(live[0].addr, IMU_LIVE_ADDR);
        assert_eq!(live.iter().map(|s| u16::from(s.size)).sum::<u16>(), IMU_LIVE_LEN);
        for pair in live.windows(2) {
            assert_eq!(pair[0].addr + u16::from(pair[0].size), pair[1].addr);
        }
        // Every name has its own row.
        for spec in IMU_TABLE {
            assert_eq!(spec.reg.spec(), spec);
        }
        assert_eq!(ImuReg::ModelNumber.spec().default, 20_300);
        assert_eq!(imu_register_containing(17).map(|s| s.reg), Some(ImuReg::SampleCounter));
        assert_eq!(imu_register_containing(7), None);
    }

    #[test]
    fn a_sample_round_trips_through_its_bytes() {
        let sample = ImuSample { accel: [-174, 1500], gyro: [-30000, 123], counter: 65535, status: 0x12 };
        let bytes = sample.encode();
        assert_eq!(bytes[..2], (-174i16).to_le_bytes());
        assert_eq!(bytes[8..10], [0xFF, 0xFF]);
        assert_eq!(bytes[10], 0x12);
        assert_eq!(ImuSample::decode(&bytes), Some(sample));
        assert_eq!(ImuSample::decode(&bytes[..10]), None);
        assert_eq!(ImuSample::decode(&[0; 12]), None);
    }

    #[test]
    fn conversions_round_trip_within_half_a_step() {
        for g in [-1.4, -0.17, 0.0, 0.001, 0.5, 1.49] {
            let (raw, saturated) = accel_to_raw(g * STANDARD_GRAVITY);
            assert!(!saturated, "{g} g");
            let (back, saturated) = accel_from_raw(raw);
            assert!(!saturated);
            assert!((back / STANDARD_GRAVITY - g).abs() <= 0.5e-3 + 1e-12, "{g} g → {raw} → {back}");
        }
        for deg_s in [-299.0, -12.345, 0.0, 0.004, 250.0] {
            let (raw, saturated) = gyro_to_raw(f64::to_radians(deg_s));
            assert!(!saturated);
            let (back, _) = gyro_from_raw(raw);
            assert!((back.to_degrees() - deg_s).abs() <= 0.005 + 1e-9, "{deg_s} °/s → {raw} → {back}");
        }
        assert_eq!(accel_to_raw(-0.1736 * STANDARD_GRAVITY), (-174, false));
        assert_eq!(gyro_to_raw(1f64.to_radians()), (100, false));
    }

    #[test]
    fn readings_at_or_beyond_the_range_are_clamped_and_flagged() {
        // Beyond the range on the master's side: clamped to it, flagged.
        assert_eq!(accel_from_raw(1_600), (1.5 * STANDARD_GRAVITY, true));
        assert_eq!(accel_from_raw(i16::MIN), (-1.5 * STANDARD_GRAVITY, true));
        assert!(accel_from_raw(1_500).1);
        assert!(!accel_from_raw(1_499).1);
        let (rate, saturated) = gyro_from_raw(i16::MAX);
        assert!(saturated && (rate - 300f64.to_radians()).abs() < 1e-12);
        assert!(!gyro_from_raw(-29_999).1);
        // On the board's side: clamped, flagged; NaN is 0, flagged.
        assert_eq!(accel_to_raw(2.0 * STANDARD_GRAVITY), (1_500, true));
        assert_eq!(accel_to_raw(-9.0 * STANDARD_GRAVITY), (-1_500, true));
        assert_eq!(gyro_to_raw(400f64.to_radians()), (30_000, true));
        assert_eq!(gyro_to_raw(f64::NAN), (0, true));
        assert_eq!(accel_to_raw(f64::INFINITY), (1_500, true));
        // The board's bits count as well as the values.
        let sample = ImuSample { accel: [0, 1_500], gyro: [0, 0], counter: 1, status: imu_status::GYRO_X_SATURATED };
        let reading = sample.reading();
        assert_eq!(reading.saturated, Saturation { accel: [false, true], gyro: [true, false] });
        assert!(reading.saturated.any() && !reading.sensor_fault);
        assert!(ImuSample { status: imu_status::SENSOR_FAULT, ..sample }.reading().sensor_fault);
        assert!((reading.accel_g()[1] - 1.5).abs() < 1e-12);
    }
}
