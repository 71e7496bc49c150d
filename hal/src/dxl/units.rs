//! Unit conversions between register values and SI units, per model.
//!
//! Conventions: angles in radians relative to the servo's centre (512 on RX/DX, 2048 on MX/X),
//! positive counter-clockwise (increasing register value); speeds in rad/s; load as a signed
//! fraction of maximum torque in [-1, 1]; voltage in volts; temperature in °C; compliance in
//! [0, 1] (0 = stiffest, 1 = softest). Guarantees: conversions to raw values clamp to the
//! register's range and map NaN to the centre/stiffest value, so no goal can leave the table's
//! limits; conversions from raw never panic.

use std::f64::consts::PI;

use super::control_table::Model;

const RPM_TO_RAD_S: f64 = 2.0 * PI / 60.0;

/// Position resolution and range of a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionScale {
    /// Radians per register unit.
    pub rad_per_unit: f64,
    /// Register value of 0 rad.
    pub centre: u32,
    /// Largest register value.
    pub max: u32,
}

impl Model {
    /// Position scale: RX/DX 1024 steps over 300°, MX and X 4096 steps per turn.
    pub fn position_scale(self) -> PositionScale {
        match self {
            Model::Rx64 | Model::Dx117 => {
                PositionScale { rad_per_unit: 300f64.to_radians() / 1024.0, centre: 512, max: 1023 }
            }
            _ => PositionScale { rad_per_unit: 2.0 * PI / 4096.0, centre: 2048, max: 4095 },
        }
    }

    /// Angle (rad from centre) to a Goal Position value, clamped to the range.
    pub fn position_to_raw(self, rad: f64) -> u32 {
        let s = self.position_scale();
        if rad.is_nan() {
            return s.centre;
        }
        let raw = (f64::from(s.centre) + rad / s.rad_per_unit).round();
        raw.clamp(0.0, f64::from(s.max)) as u32
    }

    /// Present/Goal Position value to rad from centre.
    pub fn position_from_raw(self, raw: u32) -> f64 {
        let s = self.position_scale();
        // X-series positions are signed 32-bit (multi-turn modes).
        let raw = if self == Model::Xm430 { f64::from(raw as i32) } else { f64::from(raw) };
        (raw - f64::from(s.centre)) * s.rad_per_unit
    }

    /// rad/s per speed unit: RX/DX 0.111 rpm, MX 0.114 rpm, X 0.229 rpm.
    pub fn speed_unit(self) -> f64 {
        RPM_TO_RAD_S
            * match self {
                Model::Rx64 | Model::Dx117 => 0.111,
                Model::Mx28 | Model::Mx64 | Model::Mx106 => 0.114,
                Model::Xm430 => 0.229,
            }
    }

    /// Present Speed / Velocity value to rad/s (P1: bit 10 = clockwise = negative).
    pub fn speed_from_raw(self, raw: u32) -> f64 {
        let signed = match self {
            Model::Xm430 => f64::from(raw as i32),
            _ => sign_magnitude(raw),
        };
        signed * self.speed_unit()
    }

    /// Signed speed (rad/s) to a Present Speed encoding (used by the emulator).
    pub fn speed_to_raw(self, rad_s: f64) -> u32 {
        let units = if rad_s.is_nan() { 0.0 } else { (rad_s / self.speed_unit()).round() };
        match self {
            Model::Xm430 => (units.clamp(-1023.0, 1023.0) as i32) as u32,
            _ => to_sign_magnitude(units),
        }
    }

    /// Moving Speed (P1) limit value to rad/s; 0 means "no limit" and gives the model's
    /// no-load speed.
    pub fn moving_speed_limit(self, raw: u32) -> f64 {
        if raw == 0 { self.no_load_speed() } else { f64::from(raw.min(1023)) * self.speed_unit() }
    }

    /// No-load speed at nominal voltage, rad/s.
    pub fn no_load_speed(self) -> f64 {
        RPM_TO_RAD_S
            * match self {
                Model::Rx64 => 64.0,
                Model::Dx117 => 85.0,
                Model::Mx28 => 55.0,
                Model::Mx64 => 63.0,
                Model::Mx106 => 45.0,
                Model::Xm430 => 46.0,
            }
    }

    /// Present Load (P1, 0.1 % steps, bit 10 = clockwise) or Present Current (X, signed,
    /// relative to the 1193-unit current limit) to a signed fraction of maximum torque.
    pub fn load_from_raw(self, raw: u32) -> f64 {
        match self {
            Model::Xm430 => f64::from(raw as u16 as i16) / XM_CURRENT_LIMIT,
            _ => sign_magnitude(raw) / 1023.0,
        }
    }

    /// Signed load fraction to the Present Load/Current encoding (used by the emulator).
    pub fn load_to_raw(self, load: f64) -> u32 {
        let load = if load.is_nan() { 0.0 } else { load.clamp(-1.0, 1.0) };
        match self {
            Model::Xm430 => u32::from((load * XM_CURRENT_LIMIT).round() as i16 as u16),
            _ => to_sign_magnitude((load * 1023.0).round()),
        }
    }

    /// Present Voltage (0.1 V steps) to volts.
    pub fn voltage_from_raw(self, raw: u32) -> f64 {
        f64::from(raw) * 0.1
    }

    /// Volts to the Present Voltage encoding.
    pub fn voltage_to_raw(self, volts: f64) -> u32 {
        if volts.is_nan() { 0 } else { (volts * 10.0).round().clamp(0.0, 255.0) as u32 }
    }

    /// Present Temperature (°C) — the register is already in degrees.
    pub fn temperature_from_raw(self, raw: u32) -> f64 {
        f64::from(raw)
    }
}

/// X-series Current Limit default (units of 2.69 mA), taken as "full load".
const XM_CURRENT_LIMIT: f64 = 1193.0;

/// Decodes the P1 sign-magnitude format: bits 0–9 magnitude, bit 10 set = clockwise.
fn sign_magnitude(raw: u32) -> f64 {
    let magnitude = f64::from(raw & 0x3FF);
    if raw & 0x400 != 0 { -magnitude } else { magnitude }
}

fn to_sign_magnitude(units: f64) -> u32 {
    let magnitude = units.abs().min(1023.0) as u32;
    if units < 0.0 { magnitude | 0x400 } else { magnitude }
}

/// The compliance register values of one servo, in the model's own terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComplianceRaw {
    /// RX/DX: margin (position units) and slope (one of 2, 4, …, 128), the same both ways.
    MarginSlope { margin: u8, slope: u8 },
    /// MX (P gain byte) and X (Position P Gain, 16 bits).
    PGain(u16),
}

/// How compliance in [0, 1] is mapped to registers.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ComplianceMapping {
    /// RX/DX compliance margin (position units), fixed.
    pub margin: u8,
    /// MX P gain at compliance 0 (firmware default 32).
    pub mx_p_stiff: u16,
    /// X-series Position P Gain at compliance 0 (firmware default 800).
    pub xm_p_stiff: u16,
}

impl Default for ComplianceMapping {
    fn default() -> Self {
        ComplianceMapping { margin: 1, mx_p_stiff: 32, xm_p_stiff: 800 }
    }
}

impl ComplianceMapping {
    /// Compliance (0 = stiff, 1 = soft; clamped, NaN = stiff) to the model's registers.
    /// RX/DX slopes step through 2, 4, …, 128 (a larger slope is softer); MX/X scale the
    /// P gain down linearly to 0 (limp).
    pub fn to_raw(&self, model: Model, compliance: f64) -> ComplianceRaw {
        let c = if compliance.is_nan() { 0.0 } else { compliance.clamp(0.0, 1.0) };
        match model {
            Model::Rx64 | Model::Dx117 => {
                let step = (c * 6.0).round() as u32; // 0..=6 → 2^1..=2^7
                ComplianceRaw::MarginSlope { margin: self.margin, slope: 1u8 << (step + 1) }
            }
            Model::Mx28 | Model::Mx64 | Model::Mx106 => {
                ComplianceRaw::PGain((f64::from(self.mx_p_stiff.min(254)) * (1.0 - c)).round() as u16)
            }
            Model::Xm430 => ComplianceRaw::PGain((f64::from(self.xm_p_stiff.min(16383)) * (1.0 - c)).round() as u16),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_round_trip_within_half_a_step() {
        for model in Model::ALL {
            for rad in [-2.0, -0.5, 0.0, 0.3, 1.9] {
                let back = model.position_from_raw(model.position_to_raw(rad));
                assert!((back - rad).abs() <= model.position_scale().rad_per_unit / 2.0 + 1e-12, "{model} {rad}");
            }
        }
        assert_eq!(Model::Rx64.position_to_raw(0.0), 512);
        assert_eq!(Model::Rx64.position_to_raw(100.0), 1023);
        assert_eq!(Model::Mx64.position_to_raw(f64::NAN), 2048);
    }

    #[test]
    fn p1_sign_bit_means_clockwise() {
        assert!(Model::Rx64.speed_from_raw(0x400 | 100) < 0.0);
        assert!((Model::Rx64.load_from_raw(1023) - 1.0).abs() < 1e-12);
        assert_eq!(Model::Rx64.load_to_raw(-1.0), 0x400 | 1023);
        assert!((Model::Xm430.load_from_raw(Model::Xm430.load_to_raw(-0.5)) + 0.5).abs() < 1e-3);
    }

    #[test]
    fn compliance_maps_to_slopes_and_gains() {
        let m = ComplianceMapping::default();
        assert_eq!(m.to_raw(Model::Rx64, 0.0), ComplianceRaw::MarginSlope { margin: 1, slope: 2 });
        assert_eq!(m.to_raw(Model::Rx64, 1.0), ComplianceRaw::MarginSlope { margin: 1, slope: 128 });
        assert_eq!(m.to_raw(Model::Rx64, 0.5), ComplianceRaw::MarginSlope { margin: 1, slope: 16 });
        assert_eq!(m.to_raw(Model::Xm430, 0.25), ComplianceRaw::PGain(600));
        assert_eq!(m.to_raw(Model::Mx64, 2.0), ComplianceRaw::PGain(0));
    }
}
