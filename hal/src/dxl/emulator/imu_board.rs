//! The emulated attitude sensor board: the control table of [`crate::dxl::imu`] (the same code
//! the bus master decodes with) and a model of a robot standing still with a constant tilt.
//!
//! The model: the accelerometer measures the specific force of gravity on the trunk's x and y
//! axes (a trunk pitched forward by p and rolled by r reads a_x = −g·sin p, a_y = g·cos p·sin r;
//! upright both are 0 g: z, the axis gravity is on, is not measured), the gyros a constant
//! bias plus an optional constant rate (a test knob: it drives them into saturation); each with
//! white Gaussian noise. Sample k is taken at k × the sample period of the chain's logical time;
//! the Sample Counter is k (wrapping at 65536).
//!
//! Guarantees: sample k is a pure function of the configuration and k (its noise comes from a
//! generator seeded with the seed and k), so readings are deterministic whatever the order and
//! timing of the reads; no access panics or writes outside the table; a refused write changes
//! nothing.

use serde::{Deserialize, Serialize};

use crate::dxl::control_table::{Access, Area, protocol_baud_of_register};
use crate::dxl::imu::{
    IMU_LIVE_ADDR, IMU_MAX_ID, IMU_TABLE, IMU_TABLE_LEN, ImuReg, ImuSample, STANDARD_GRAVITY, accel_to_raw,
    gyro_to_raw, imu_register_containing, imu_status,
};
use crate::dxl::packet::Protocol;

use super::faults::Rng;
use super::servo::AccessError;

/// What the emulated board measures, and how it is set up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ImuBoardConfig {
    /// Its ID on the chain, 0 to 252.
    pub id: u8,
    /// Constant pitch of the trunk, degrees (positive leans forward), −90 to 90.
    pub pitch_deg: f64,
    /// Constant roll of the trunk, degrees (positive leans right), −90 to 90.
    pub roll_deg: f64,
    /// A constant turning rate (roll, pitch) the gyros measure on top of their bias, °/s,
    /// −1000 to 1000 (beyond ±300 the gyros saturate).
    pub rate_deg_s: [f64; 2],
    /// The gyros' bias (roll, pitch), °/s, −10 to 10.
    pub gyro_bias_deg_s: [f64; 2],
    /// Standard deviation of the accelerometer's white noise, mg, 0 to 100.
    pub accel_noise_mg: f64,
    /// Standard deviation of the gyros' white noise, °/s, 0 to 50.
    pub gyro_noise_deg_s: f64,
    /// Milliseconds between two samples, 1 to 100.
    pub sample_period_ms: u8,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for ImuBoardConfig {
    /// The ADXL203's noise over a 50 Hz bandwidth is about 1 mg, the ADXRS300's about 0.5 °/s
    /// over 40 Hz; biases of a fraction of a degree per second are typical after calibration.
    fn default() -> Self {
        ImuBoardConfig {
            id: crate::dxl::imu::IMU_DEFAULT_ID,
            pitch_deg: 0.0,
            roll_deg: 0.0,
            rate_deg_s: [0.0, 0.0],
            gyro_bias_deg_s: [0.4, -0.3],
            accel_noise_mg: 2.0,
            gyro_noise_deg_s: 0.5,
            sample_period_ms: 2,
            seed: 1,
        }
    }
}

impl ImuBoardConfig {
    /// A board with no noise and no bias: every sample is exactly the tilt (for tests that
    /// compare values).
    pub fn exact(id: u8, pitch_deg: f64, roll_deg: f64) -> ImuBoardConfig {
        ImuBoardConfig {
            id,
            pitch_deg,
            roll_deg,
            gyro_bias_deg_s: [0.0, 0.0],
            accel_noise_mg: 0.0,
            gyro_noise_deg_s: 0.0,
            ..ImuBoardConfig::default()
        }
    }

    /// Checks every value against its bounds; the error names it and its range.
    pub fn validate(&self) -> Result<(), String> {
        let within = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("sensor board: {name} = {v} is outside {lo} to {hi}"))
            }
        };
        if self.id > IMU_MAX_ID {
            return Err(format!("sensor board: ID {} is above {IMU_MAX_ID}", self.id));
        }
        within("pitch (°)", self.pitch_deg, -90.0, 90.0)?;
        within("roll (°)", self.roll_deg, -90.0, 90.0)?;
        for (axis, k) in [("roll", 0), ("pitch", 1)] {
            within(&format!("{axis} rate (°/s)"), self.rate_deg_s[k], -1000.0, 1000.0)?;
            within(&format!("{axis} gyro bias (°/s)"), self.gyro_bias_deg_s[k], -10.0, 10.0)?;
        }
        within("accelerometer noise (mg)", self.accel_noise_mg, 0.0, 100.0)?;
        within("gyro noise (°/s)", self.gyro_noise_deg_s, 0.0, 50.0)?;
        if !(1..=100).contains(&self.sample_period_ms) {
            return Err(format!("sensor board: sample period {} ms is outside 1 to 100", self.sample_period_ms));
        }
        Ok(())
    }
}

/// The emulated board.
pub struct ImuBoard {
    config: ImuBoardConfig,
    protocol: Protocol,
    table: [u8; IMU_TABLE_LEN],
    /// Sampling stopped at this sample (a stale board).
    frozen_at: Option<u64>,
    /// Samples carry the sensor-fault bit.
    faulty: bool,
}

impl ImuBoard {
    /// A board at power-up with factory defaults, `config`'s ID and the Baud Rate register value
    /// `baud_register` (in `protocol`'s encoding).
    pub fn new(config: &ImuBoardConfig, protocol: Protocol, baud_register: u8) -> ImuBoard {
        let mut board =
            ImuBoard { config: config.clone(), protocol, table: [0; IMU_TABLE_LEN], frozen_at: None, faulty: false };
        board.factory_reset(0xFF);
        board.set(ImuReg::Id, u32::from(config.id));
        board.set(ImuReg::BaudRate, u32::from(baud_register));
        board.set(ImuReg::SamplePeriod, u32::from(config.sample_period_ms));
        board.refresh(0);
        board
    }

    pub fn config(&self) -> &ImuBoardConfig {
        &self.config
    }

    pub fn id(&self) -> u8 {
        self.get(ImuReg::Id) as u8
    }

    /// Value of a register (raw, unsigned).
    pub fn get(&self, reg: ImuReg) -> u32 {
        let s = reg.spec();
        (0..usize::from(s.size)).fold(0u32, |acc, i| {
            acc | u32::from(self.table.get(usize::from(s.addr) + i).copied().unwrap_or(0)) << (8 * i)
        })
    }

    /// Sets a register without any access check (emulator-internal and for tests).
    pub fn set(&mut self, reg: ImuReg, value: u32) {
        let s = reg.spec();
        for i in 0..usize::from(s.size) {
            if let Some(b) = self.table.get_mut(usize::from(s.addr) + i) {
                *b = (value >> (8 * i)) as u8;
            }
        }
    }

    fn period_ns(&self) -> u64 {
        u64::from(self.config.sample_period_ms.max(1)) * 1_000_000
    }

    /// The index of the newest sample at logical time `t_ns`.
    pub fn sample_index(&self, t_ns: u64) -> u64 {
        self.frozen_at.unwrap_or(t_ns / self.period_ns())
    }

    /// Sample `k`: the tilt's gravity, the gyro bias and rate, seeded noise, clamped to the
    /// sensors' ranges with the saturation bits set.
    pub fn sample(&self, k: u64) -> ImuSample {
        let c = &self.config;
        let mut rng = Rng::new(c.seed ^ k.wrapping_mul(0xD1B5_4A32_D192_ED03));
        let (p, r) = (c.pitch_deg.to_radians(), c.roll_deg.to_radians());
        let accel_noise = c.accel_noise_mg * 1e-3 * STANDARD_GRAVITY;
        let ax = -p.sin() * STANDARD_GRAVITY + accel_noise * gaussian(&mut rng);
        let ay = p.cos() * r.sin() * STANDARD_GRAVITY + accel_noise * gaussian(&mut rng);
        let rate = |axis: usize, rng: &mut Rng| {
            (c.rate_deg_s[axis] + c.gyro_bias_deg_s[axis] + c.gyro_noise_deg_s * gaussian(rng)).to_radians()
        };
        let (gx, gy) = (rate(0, &mut rng), rate(1, &mut rng));
        let (ax, sax) = accel_to_raw(ax);
        let (ay, say) = accel_to_raw(ay);
        let (gx, sgx) = gyro_to_raw(gx);
        let (gy, sgy) = gyro_to_raw(gy);
        let bit = |set: bool, b: u8| if set { b } else { 0 };
        ImuSample {
            accel: [ax, ay],
            gyro: [gx, gy],
            counter: k as u16,
            status: bit(sax, imu_status::ACCEL_X_SATURATED)
                | bit(say, imu_status::ACCEL_Y_SATURATED)
                | bit(sgx, imu_status::GYRO_X_SATURATED)
                | bit(sgy, imu_status::GYRO_Y_SATURATED)
                | bit(self.faulty, imu_status::SENSOR_FAULT),
        }
    }

    /// Puts the newest sample at `t_ns` into the live registers.
    pub fn refresh(&mut self, t_ns: u64) {
        let sample = self.sample(self.sample_index(t_ns));
        self.table[usize::from(IMU_LIVE_ADDR)..].copy_from_slice(&sample.encode());
    }

    /// Stops sampling at the newest sample at `t_ns` (`true`), or resumes it (`false`): a board
    /// whose sensors or ADC hang while its bus side still answers.
    pub fn set_frozen(&mut self, frozen: bool, t_ns: u64) {
        self.frozen_at = if frozen { Some(self.sample_index(t_ns)) } else { None };
    }

    /// Marks every sample from now on as faulty ([`imu_status::SENSOR_FAULT`]), or not.
    pub fn set_sensor_fault(&mut self, faulty: bool) {
        self.faulty = faulty;
    }

    /// Reads `len` bytes at `addr` into `out` (the live registers as last refreshed).
    pub fn read(&self, addr: u16, len: u16, out: &mut Vec<u8>) -> Result<(), AccessError> {
        let start = usize::from(addr);
        let bytes = self.table.get(start..start + usize::from(len)).filter(|b| !b.is_empty());
        out.extend_from_slice(bytes.ok_or(AccessError::OutOfTable)?);
        Ok(())
    }

    /// Writes `data` at `addr` if every byte lands in a writable register and every value is in
    /// range (ID 0–252, a Baud Rate value the protocol defines, Return Delay Time 0–254).
    pub fn write(&mut self, addr: u16, data: &[u8]) -> Result<(), AccessError> {
        let start = usize::from(addr);
        if data.is_empty() || start + data.len() > IMU_TABLE_LEN {
            return Err(AccessError::OutOfTable);
        }
        let mut after = self.table;
        after[start..start + data.len()].copy_from_slice(data);
        for a in start..start + data.len() {
            let spec = imu_register_containing(a as u16).ok_or(AccessError::OutOfTable)?;
            if spec.access == Access::R {
                return Err(AccessError::ReadOnly);
            }
        }
        for spec in IMU_TABLE.iter().filter(|s| s.access == Access::Rw) {
            let at = usize::from(spec.addr);
            let value = (0..usize::from(spec.size)).fold(0u32, |acc, i| acc | u32::from(after[at + i]) << (8 * i));
            let defined =
                spec.reg != ImuReg::BaudRate || protocol_baud_of_register(self.protocol, value as u8).is_some();
            if value < spec.min || value > spec.max || !defined {
                return Err(AccessError::Range);
            }
        }
        self.table = after;
        Ok(())
    }

    /// Restores the EEPROM defaults. `mode` as P2: 0xFF everything, 0x01 all but ID, 0x02 all
    /// but ID and baud.
    pub fn factory_reset(&mut self, mode: u8) {
        let (id, baud) = (self.get(ImuReg::Id), self.get(ImuReg::BaudRate));
        for s in IMU_TABLE.iter().filter(|s| s.area == Area::Eeprom) {
            self.set(s.reg, s.default);
        }
        self.set(ImuReg::SamplePeriod, u32::from(self.config.sample_period_ms));
        if mode == 0x01 || mode == 0x02 {
            self.set(ImuReg::Id, id);
        }
        if mode == 0x02 {
            self.set(ImuReg::BaudRate, baud);
        }
    }
}

/// A standard normal deviate (Box–Muller).
fn gaussian(rng: &mut Rng) -> f64 {
    let u1 = 1.0 - rng.next_f64(); // (0, 1]: ln is finite
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dxl::imu::IMU_MODEL_NUMBER;

    #[test]
    fn an_exact_board_reads_its_tilt_and_counts_its_samples() {
        let board = ImuBoard::new(&ImuBoardConfig::exact(200, 10.0, -5.0), Protocol::V1, 1);
        assert_eq!(board.id(), 200);
        assert_eq!(board.get(ImuReg::ModelNumber), u32::from(IMU_MODEL_NUMBER));
        assert_eq!(board.sample_index(11_999_999), 5);
        let s = board.sample(7);
        assert_eq!(s.counter, 7);
        assert_eq!(s.accel[0], (-10f64.to_radians().sin() * 1e3).round() as i16);
        assert_eq!(s.accel[1], (10f64.to_radians().cos() * (-5f64).to_radians().sin() * 1e3).round() as i16);
        assert_eq!((s.gyro, s.status), ([0, 0], 0));
    }

    #[test]
    fn noise_is_seeded_per_sample_and_bounded_rates_saturate() {
        let config = ImuBoardConfig { rate_deg_s: [350.0, -20.0], ..ImuBoardConfig::default() };
        let board = ImuBoard::new(&config, Protocol::V2, 3);
        assert_eq!(board.sample(3), board.sample(3));
        assert_ne!(board.sample(3).accel, board.sample(4).accel);
        let s = board.sample(3);
        assert_eq!(s.gyro[0], 30_000);
        assert_eq!(s.status, imu_status::GYRO_X_SATURATED);
        assert!((s.gyro[1] + 2030).abs() < 300, "{s:?}");
        let mean: f64 = (0..2000).map(|k| f64::from(board.sample(k).accel[0])).sum::<f64>() / 2000.0;
        assert!(mean.abs() < 0.5, "upright: x ≈ 0 g, mean {mean} mg");
    }

    #[test]
    fn writes_follow_the_table() {
        let mut board = ImuBoard::new(&ImuBoardConfig::default(), Protocol::V2, 3);
        assert_eq!(board.write(5, &[0]), Ok(()));
        assert_eq!(board.get(ImuReg::ReturnDelayTime), 0);
        assert_eq!(board.write(8, &[1, 2]), Err(AccessError::ReadOnly));
        assert_eq!(board.write(0, &[1]), Err(AccessError::ReadOnly));
        assert_eq!(board.write(3, &[253]), Err(AccessError::Range));
        assert_eq!(board.write(4, &[8]), Err(AccessError::Range), "no such P2 baud code");
        assert_eq!(board.write(7, &[0]), Err(AccessError::OutOfTable));
        assert_eq!(board.write(18, &[0, 0]), Err(AccessError::OutOfTable));
        assert_eq!(board.id(), 200);
        board.factory_reset(0x01);
        assert_eq!(board.get(ImuReg::ReturnDelayTime), 250);
        let mut out = Vec::new();
        assert_eq!(board.read(0, 19, &mut out), Ok(()));
        assert_eq!(out.len(), 19);
        assert_eq!(board.read(18, 2, &mut out), Err(AccessError::OutOfTable));
        assert_eq!(board.read(3, 0, &mut out), Err(AccessError::OutOfTable));
    }

    #[test]
    fn a_frozen_board_keeps_its_sample() {
        let mut board = ImuBoard::new(&ImuBoardConfig::default(), Protocol::V1, 1);
        board.set_frozen(true, 50_000_000);
        assert_eq!(board.sample_index(90_000_000), 25);
        board.set_frozen(false, 0);
        assert_eq!(board.sample_index(90_000_000), 45);
        board.set_sensor_fault(true);
        assert_eq!(board.sample(1).status & imu_status::SENSOR_FAULT, imu_status::SENSOR_FAULT);
    }

    #[test]
    fn bounds_are_checked() {
        assert!(ImuBoardConfig::default().validate().is_ok());
        assert!(ImuBoardConfig { id: 253, ..ImuBoardConfig::default() }.validate().is_err());
        let e = ImuBoardConfig { pitch_deg: 91.0, ..ImuBoardConfig::default() }.validate().unwrap_err();
        assert!(e.contains("pitch") && e.contains("-90 to 90"), "{e}");
        assert!(ImuBoardConfig { accel_noise_mg: f64::NAN, ..ImuBoardConfig::default() }.validate().is_err());
        assert!(ImuBoardConfig { sample_period_ms: 0, ..ImuBoardConfig::default() }.validate().is_err());
    }
}
