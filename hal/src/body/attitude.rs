//! Attitude estimation (paper, section 4.1): roll and pitch of the trunk from a dual-axis
//! accelerometer and two gyros, fall detection, and prone/supine classification.
//!
//! Per axis a complementary filter: θ⁻ = θ + (ω − b)·Δt, θ = α·θ⁻ + (1 − α)·θ_acc with
//! α = τ/(τ + Δt), so the accelerometer supplies only the low-frequency tilt and short linear
//! accelerations are integrated away. The gyro bias b is learned only while the robot is still
//! (the steady-state test of imu_tools' complementary filter, with the accelerometer's change per
//! tick standing in for the missing third axis): b ← b + β·(ω − b).
//!
//! Sensor conventions: accelerometer in g, the specific force in trunk axes, so a robot pitched
//! forward by p and rolled by r reads a_x = −sin p, a_y = cos p · sin r; gyro in rad/s, x = roll
//! rate, y = pitch rate. Positive pitch leans forward (face down), positive roll leans right.
//!
//! Guarantees: deterministic, no allocation; a non-finite reading is skipped for that step (the
//! estimate holds and `faults` counts it), never propagated into the estimate.

use nbh_runtime::Vec2;

use super::types::Posture;

/// Tuning of the attitude filter and the fall detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeParams {
    /// Complementary filter time constant τ, s (accelerometer trust below 1/τ).
    pub time_constant: f64,
    /// Bias learning gain β per step while still.
    pub bias_gain: f64,
    /// Stillness: |ω − b| below this, rad/s.
    pub still_rate: f64,
    /// Stillness: |ω − ω_prev| below this, rad/s.
    pub still_rate_change: f64,
    /// Stillness: |a − a_prev| below this per step, g.
    pub still_accel_change: f64,
    /// Time of stillness before the bias is learned, s.
    pub still_time: f64,
    /// Time of bias learning after which the estimator reports itself calibrated, s.
    pub calibration_time: f64,
    /// Tilt beyond which the robot is falling, rad.
    pub fall_angle: f64,
    /// Tilt beyond which a robot tilting further at `fall_rate` is already falling, rad.
    pub early_fall_angle: f64,
    /// Tilt rate (away from upright) that makes `early_fall_angle` count as a fall, rad/s.
    pub fall_rate: f64,
    /// Tilt below which a fallen robot counts as upright again, rad.
    pub upright_angle: f64,
    /// Tilt beyond which a robot at rest is lying, rad.
    pub lying_angle: f64,
    /// Time at rest before a lying posture is reported, s.
    pub lying_time: f64,
}

impl Default for AttitudeParams {
    fn default() -> Self {
        AttitudeParams {
            time_constant: 1.0,
            bias_gain: 0.01,
            still_rate: 0.2,
            still_rate_change: 0.01,
            still_accel_change: 0.01,
            still_time: 0.25,
            calibration_time: 2.0,
            fall_angle: 0.6,
            early_fall_angle: 0.35,
            fall_rate: 1.0,
            upright_angle: 0.3,
            lying_angle: 1.1,
            lying_time: 0.3,
        }
    }
}

/// The estimate after one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Attitude {
    /// Roll, rad (positive leans right).
    pub roll: f64,
    /// Pitch, rad (positive leans forward).
    pub pitch: f64,
    /// Bias-corrected turning rates (x roll, y pitch), rad/s.
    pub rate: Vec2,
    /// The learned gyro bias, rad/s.
    pub gyro_bias: Vec2,
    /// The robot is still this step (the bias is being learned).
    pub still: bool,
    /// The bias has been learned for at least `calibration_time`.
    pub calibrated: bool,
    /// A fall is in progress or the robot lies on the ground: relax, then get up.
    pub fallen: bool,
    pub posture: Posture,
    /// Non-finite readings skipped so far.
    pub faults: i64,
}

/// The stateful attitude estimator, stepped once per base period.
#[derive(Clone, Copy, Debug)]
pub struct AttitudeEstimator {
    params: AttitudeParams,
    dt: f64,
    alpha: f64,
    initialised: bool,
    angle: Vec2,
    bias: Vec2,
    prev_gyro: Vec2,
    prev_acc: Vec2,
    still_steps: u32,
    learned_steps: u32,
    rest_steps: u32,
    posture: Posture,
    faults: i64,
}

impl AttitudeEstimator {
    /// An estimator with default tuning for base period `dt` (s).
    ///
    /// # Panics
    /// If `dt` is not a positive finite number (a program constant, not a runtime input).
    pub fn new(dt: f64) -> Self {
        AttitudeEstimator::with_params(dt, AttitudeParams::default())
    }

    /// An estimator with explicit tuning.
    ///
    /// # Panics
    /// If `dt` is not a positive finite number.
    pub fn with_params(dt: f64, params: AttitudeParams) -> Self {
        assert!(dt.is_finite() && dt > 0.0, "AttitudeEstimator: base period must be positive, got {dt}");
        AttitudeEstimator {
            params,
            dt,
            alpha: params.time_constant / (params.time_constant + dt),
            initialised: false,
            angle: Vec2::zeros(),
            bias: Vec2::zeros(),
            prev_gyro: Vec2::zeros(),
            prev_acc: Vec2::zeros(),
            still_steps: 0,
            learned_steps: 0,
            rest_steps: 0,
            posture: Posture::Upright,
            faults: 0,
        }
    }

    /// One step with the accelerometer (g) and gyro (rad/s) readings.
    pub fn step(&mut self, acc: Vec2, gyro: Vec2) -> Attitude {
        let p = self.params;
        let acc_ok = acc.iter().all(|v| v.is_finite());
        let gyro_ok = gyro.iter().all(|v| v.is_finite());
        self.faults += i64::from(!acc_ok) + i64::from(!gyro_ok);

        let acc_angle = acc_ok.then(|| accel_tilt(acc));
        if !self.initialised
            && let Some((roll, pitch)) = acc_angle
        {
            self.angle = Vec2::new(roll.unwrap_or(0.0), pitch);
            self.prev_acc = acc;
            self.prev_gyro = if gyro_ok { gyro } else { Vec2::zeros() };
            self.initialised = true;
        }

        let rate = if gyro_ok { gyro - self.bias } else { Vec2::zeros() };
        if gyro_ok {
            self.angle += rate * self.dt;
        }
        if let Some((roll, pitch)) = acc_angle {
            self.angle.y = self.alpha * self.angle.y + (1.0 - self.alpha) * pitch;
            // Roll is unobservable from two axes when the trunk is near horizontal.
            if let Some(roll) = roll {
                self.angle.x = self.alpha * self.angle.x + (1.0 - self.alpha) * roll;
            }
        }

        let still = gyro_ok
            && acc_ok
            && rate.abs().max() < p.still_rate
            && (gyro - self.prev_gyro).abs().max() < p.still_rate_change
            && (acc - self.prev_acc).abs().max() < p.still_accel_change;
        self.still_steps = if still { self.still_steps.saturating_add(1) } else { 0 };
        let learning = f64::from(self.still_steps) * self.dt >= p.still_time;
        if learning {
            self.bias += (gyro - self.bias) * p.bias_gain;
            self.learned_steps = self.learned_steps.saturating_add(1);
        }
        if gyro_ok {
            self.prev_gyro = gyro;
        }
        if acc_ok {
            self.prev_acc = acc;
        }

        self.classify(rate);
        Attitude {
            roll: self.angle.x,
            pitch: self.angle.y,
            rate,
            gyro_bias: self.bias,
            still: learning,
            calibrated: f64::from(self.learned_steps) * self.dt >= p.calibration_time,
            fallen: self.posture != Posture::Upright,
            posture: self.posture,
            faults: self.faults,
        }
    }

    /// Fall detection and posture: Upright → Falling → (at rest) Prone/Supine/Side → Upright.
    fn classify(&mut self, rate: Vec2) {
        let p = self.params;
        let (roll, pitch) = (self.angle.x, self.angle.y);
        let tilt = roll.hypot(pitch);
        // Rate of the tilt magnitude: positive when moving away from upright.
        let away = if tilt > 1e-9 { (roll * rate.x + pitch * rate.y) / tilt } else { 0.0 };
        let resting = rate.abs().max() < p.still_rate;
        self.rest_steps = if resting { self.rest_steps.saturating_add(1) } else { 0 };
        let rested = f64::from(self.rest_steps) * self.dt >= p.lying_time;
        self.posture = match self.posture {
            Posture::Upright => {
                if tilt > p.fall_angle || (tilt > p.early_fall_angle && away > p.fall_rate) {
                    Posture::Falling
                } else {
                    Posture::Upright
                }
            }
            _ if tilt < p.upright_angle => Posture::Upright,
            _ if tilt > p.lying_angle && rested => {
                if pitch.abs() >= roll.abs() {
                    if pitch > 0.0 { Posture::Prone } else { Posture::Supine }
                } else {
                    Posture::Side
                }
            }
            Posture::Falling => Posture::Falling,
            // Lying but moving (being picked up, rolling over): falling again until at rest.
            lying => {
                if rested {
                    lying
                } else {
                    Posture::Falling
                }
            }
        };
    }
}

/// Roll (if observable) and pitch from the accelerometer.
fn accel_tilt(acc: Vec2) -> (Option<f64>, f64) {
    let pitch = (-acc.x).clamp(-1.0, 1.0).asin();
    let c = pitch.cos();
    let roll = (c > 0.2).then(|| (acc.y / c).clamp(-1.0, 1.0).asin());
    (roll, pitch)
}
