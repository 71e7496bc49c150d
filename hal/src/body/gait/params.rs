//! Gait parameters: the `[gait]` table of a robot model file, with defaults for a KidSize robot.
//!
//! Guarantees: [`GaitParams::validate`] accepts exactly the parameter sets the pattern generator
//! is defined for (finite values, positive frequencies and limits, a swing duty below one half so
//! that one foot is always on the ground) and names the offending field otherwise.

use serde::Deserialize;

/// Parameters of the omnidirectional gait (units in the field docs; see docs/body.md).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitParams {
    /// Gait cycles (two steps) per second, Hz.
    pub step_frequency: f64,
    /// Fraction of a cycle each foot spends in the air, in (0, 0.5).
    pub swing_duty: f64,
    /// Speed limits of the gait target vector: m/s, m/s, rad/s.
    pub max_vx: f64,
    pub max_vy: f64,
    pub max_vtheta: f64,
    /// Acceleration limits: m/s², m/s², rad/s².
    pub max_ax: f64,
    pub max_ay: f64,
    pub max_atheta: f64,
    /// Leg extension while standing (knees slightly bent), in [0, 1).
    pub stand_extension: f64,
    /// Extension added to the swing leg at mid-swing (foot lift), fraction of leg length.
    pub lift: f64,
    /// Extension added to the stance leg at mid-stance (loading), fraction of leg length.
    pub load: f64,
    /// Lateral weight shift: leg roll amplitude at zero speed, rad.
    pub shift: f64,
    /// Extra shift per rad of swing amplitude (faster walking shifts more), rad/rad.
    pub shift_per_swing: f64,
    /// Phase lead of the weight shift over the swing, rad.
    pub shift_phase: f64,
    /// Share of the shift that the foot roll takes in the opposite direction.
    pub foot_shift_share: f64,
    /// Constant outward leg roll that keeps the feet apart, rad.
    pub leg_spread: f64,
    /// Forward trunk lean per forward speed, rad per m/s.
    pub lean_per_speed: f64,
    /// Foot angle feedback from the trunk's angular velocity, rad per rad/s (pitch and roll).
    pub gyro_pitch_gain: f64,
    pub gyro_roll_gain: f64,
    /// Largest foot angle correction from the gyro feedback, rad.
    pub gyro_limit: f64,
    /// Time constant of the low-pass filter on the gyro feedback, s (0: unfiltered). Keeps gyro
    /// noise and jumps from shaking the feet.
    pub gyro_time_constant: f64,
    /// Arm pitch swing per rad of the opposite leg's pitch.
    pub arm_swing: f64,
    /// Outward arm roll while walking and standing, rad.
    pub arm_roll: f64,
    /// Arm extension while walking and standing, in [0, 1).
    pub arm_extension: f64,
    /// Largest trunk twist (gaze) angle, rad.
    pub max_twist: f64,
    /// Largest trunk twist rate, rad/s.
    pub twist_rate: f64,
    /// Time to ramp the stepping in (start) or out (stop), s.
    pub ramp_time: f64,
    /// A target below this fraction of the speed limits (in the normalised norm) does not start
    /// walking and lets a walking robot stop.
    pub start_threshold: f64,
}

impl Default for GaitParams {
    fn default() -> Self {
        GaitParams {
            step_frequency: 1.75,
            swing_duty: 0.35,
            max_vx: 0.30,
            max_vy: 0.15,
            max_vtheta: 1.2,
            max_ax: 0.4,
            max_ay: 0.3,
            max_atheta: 2.0,
            stand_extension: 0.05,
            lift: 0.08,
            load: 0.015,
            shift: 0.07,
            shift_per_swing: 0.25,
            shift_phase: 0.0,
            foot_shift_share: 0.2,
            leg_spread: 0.02,
            lean_per_speed: 0.15,
            gyro_pitch_gain: 0.08,
            gyro_roll_gain: 0.08,
            gyro_limit: 0.15,
            gyro_time_constant: 0.05,
            arm_swing: 0.6,
            arm_roll: 0.15,
            arm_extension: 0.1,
            max_twist: 0.8,
            twist_rate: 2.0,
            ramp_time: 0.35,
            start_threshold: 0.02,
        }
    }
}

impl GaitParams {
    /// Checks every field; on failure returns the field name and what is wrong with it.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let fields: [(&'static str, f64); 28] = [
            ("step_frequency", self.step_frequency),
            ("swing_duty", self.swing_duty),
            ("max_vx", self.max_vx),
            ("max_vy", self.max_vy),
            ("max_vtheta", self.max_vtheta),
            ("max_ax", self.max_ax),
            ("max_ay", self.max_ay),
            ("max_atheta", self.max_atheta),
            ("stand_extension", self.stand_extension),
            ("lift", self.lift),
            ("load", self.load),
            ("shift", self.shift),
            ("shift_per_swing", self.shift_per_swing),
            ("shift_phase", self.shift_phase),
            ("foot_shift_share", self.foot_shift_share),
            ("leg_spread", self.leg_spread),
            ("lean_per_speed", self.lean_per_speed),
            ("gyro_pitch_gain", self.gyro_pitch_gain),
            ("gyro_roll_gain", self.gyro_roll_gain),
            ("gyro_limit", self.gyro_limit),
            ("gyro_time_constant", self.gyro_time_constant),
            ("arm_swing", self.arm_swing),
            ("arm_roll", self.arm_roll),
            ("arm_extension", self.arm_extension),
            ("max_twist", self.max_twist),
            ("twist_rate", self.twist_rate),
            ("ramp_time", self.ramp_time),
            ("start_threshold", self.start_threshold),
        ];
        for (name, value) in fields {
            if !value.is_finite() {
                return Err((name, format!("must be a finite number, got {value}")));
            }
        }
        let positive = [
            ("step_frequency", self.step_frequency),
            ("max_vx", self.max_vx),
            ("max_vy", self.max_vy),
            ("max_vtheta", self.max_vtheta),
            ("max_ax", self.max_ax),
            ("max_ay", self.max_ay),
            ("max_atheta", self.max_atheta),
            ("twist_rate", self.twist_rate),
            ("ramp_time", self.ramp_time),
            ("start_threshold", self.start_threshold),
        ];
        for (name, value) in positive {
            if value <= 0.0 {
                return Err((name, format!("must be greater than 0, got {value}")));
            }
        }
        let non_negative = [
            ("lift", self.lift),
            ("load", self.load),
            ("shift", self.shift),
            ("shift_per_swing", self.shift_per_swing),
            ("gyro_limit", self.gyro_limit),
            ("gyro_time_constant", self.gyro_time_constant),
            ("max_twist", self.max_twist),
        ];
        for (name, value) in non_negative {
            if value < 0.0 {
                return Err((name, format!("must not be negative, got {value}")));
            }
        }
        if !(self.swing_duty > 0.0 && self.swing_duty < 0.5) {
            return Err((
                "swing_duty",
                format!("must lie in (0, 0.5) so that one foot always supports the robot, got {}", self.swing_duty),
            ));
        }
        let extension = self.stand_extension + self.lift + self.load;
        if self.stand_extension < 0.0 || extension >= 1.0 {
            return Err((
                "stand_extension",
                format!("stand_extension + lift + load must lie in [0, 1), got {extension}"),
            ));
        }
        if !(0.0..1.0).contains(&self.arm_extension) {
            return Err(("arm_extension", format!("must lie in [0, 1), got {}", self.arm_extension)));
        }
        if self.start_threshold >= 1.0 {
            return Err(("start_threshold", format!("must be below 1, got {}", self.start_threshold)));
        }
        Ok(())
    }
}
