//! Temperature and voltage watch: turns the hottest servo temperature and the supply voltage into
//! warnings for the user.
//!
//! Guarantees: a level rises as soon as its threshold is crossed and falls only after the reading
//! has recovered by the hysteresis margin, so a reading hovering at a threshold does not flicker;
//! a non-finite reading is reported as [`HealthLevel::Critical`] (a broken sensor must not look
//! healthy).

use serde::Deserialize;

/// Thresholds of the health watch (the `[health]` table of a robot model).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HealthLimits {
    /// Servo temperature that raises a warning, °C.
    pub temperature_warning: f64,
    /// Servo temperature at which the robot should stop, °C.
    pub temperature_critical: f64,
    /// Supply voltage below which a warning is raised, V.
    pub voltage_warning: f64,
    /// Supply voltage below which the robot should stop, V.
    pub voltage_critical: f64,
    /// How far a reading must recover before a level clears, °C.
    pub temperature_hysteresis: f64,
    /// How far a reading must recover before a level clears, V.
    pub voltage_hysteresis: f64,
}

impl Default for HealthLimits {
    fn default() -> Self {
        // Five LiPo cells (paper, section 3.3): 18.5 V nominal, 3.5 V per cell is low, 3.3 V is empty.
        HealthLimits {
            temperature_warning: 70.0,
            temperature_critical: 80.0,
            voltage_warning: 17.5,
            voltage_critical: 16.5,
            temperature_hysteresis: 3.0,
            voltage_hysteresis: 0.3,
        }
    }
}

impl HealthLimits {
    /// Checks the thresholds; on failure returns the field name and what is wrong.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let all = [
            ("temperature_warning", self.temperature_warning),
            ("temperature_critical", self.temperature_critical),
            ("voltage_warning", self.voltage_warning),
            ("voltage_critical", self.voltage_critical),
            ("temperature_hysteresis", self.temperature_hysteresis),
            ("voltage_hysteresis", self.voltage_hysteresis),
        ];
        for (name, value) in all {
            if !value.is_finite() {
                return Err((name, format!("must be a finite number, got {value}")));
            }
        }
        if self.temperature_critical <= self.temperature_warning {
            return Err(("temperature_critical", "must be above temperature_warning".to_string()));
        }
        if self.voltage_critical >= self.voltage_warning {
            return Err(("voltage_critical", "must be below voltage_warning".to_string()));
        }
        if self.temperature_hysteresis < 0.0 {
            return Err(("temperature_hysteresis", "must not be negative".to_string()));
        }
        if self.voltage_hysteresis < 0.0 {
            return Err(("voltage_hysteresis", "must not be negative".to_string()));
        }
        Ok(())
    }
}

/// Severity of one health reading.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum HealthLevel {
    #[default]
    Ok,
    Warning,
    Critical,
}

/// The health watch's verdict for one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Health {
    pub temperature: HealthLevel,
    pub voltage: HealthLevel,
    /// True when either reading is at warning level or worse: notify the user.
    pub warning: bool,
    /// True when either reading is critical: stop and cool down or change the battery.
    pub critical: bool,
}

/// Stateful temperature and voltage watch with hysteresis.
#[derive(Clone, Copy, Debug)]
pub struct HealthMonitor {
    limits: HealthLimits,
    temperature: HealthLevel,
    voltage: HealthLevel,
}

impl Default for HealthMonitor {
    fn default() -> Self {
        HealthMonitor::new(HealthLimits::default())
    }
}

impl HealthMonitor {
    /// A monitor with these (validated) limits, starting at [`HealthLevel::Ok`].
    pub fn new(limits: HealthLimits) -> Self {
        HealthMonitor { limits, temperature: HealthLevel::Ok, voltage: HealthLevel::Ok }
    }

    /// One step: the hottest servo temperature (°C) and the supply voltage (V).
    pub fn step(&mut self, max_temperature: f64, voltage: f64) -> Health {
        let l = self.limits;
        self.temperature = rising_level(
            self.temperature,
            max_temperature,
            l.temperature_warning,
            l.temperature_critical,
            l.temperature_hysteresis,
        );
        // Voltage is bad when low: mirror it so the same rule applies.
        self.voltage =
            rising_level(self.voltage, -voltage, -l.voltage_warning, -l.voltage_critical, l.voltage_hysteresis);
        Health {
            temperature: self.temperature,
            voltage: self.voltage,
            warning: self.temperature >= HealthLevel::Warning || self.voltage >= HealthLevel::Warning,
            critical: self.temperature == HealthLevel::Critical || self.voltage == HealthLevel::Critical,
        }
    }
}

/// Level of a reading that is bad when high, with hysteresis on the way down.
fn rising_level(current: HealthLevel, x: f64, warn: f64, crit: f64, hysteresis: f64) -> HealthLevel {
    if !x.is_finite() {
        return HealthLevel::Critical;
    }
    let raw = if x >= crit {
        HealthLevel::Critical
    } else if x >= warn {
        HealthLevel::Warning
    } else {
        HealthLevel::Ok
    };
    if raw >= current {
        return raw;
    }
    // Falling: only step down once the reading is clear of the threshold it has to leave.
    let with_margin = if x >= crit - hysteresis {
        HealthLevel::Critical
    } else if x >= warn - hysteresis {
        HealthLevel::Warning
    } else {
        HealthLevel::Ok
    };
    with_margin.min(current)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temperature_and_voltage_levels_with_hysteresis() {
        let mut m = HealthMonitor::default();
        assert_eq!(m.step(40.0, 18.5), Health::default());
        let h = m.step(71.0, 18.5);
        assert_eq!(h.temperature, HealthLevel::Warning);
        assert!(h.warning && !h.critical);
        // 69 °C is within the 3 °C hysteresis: still a warning.
        assert_eq!(m.step(69.0, 18.5).temperature, HealthLevel::Warning);
        assert_eq!(m.step(66.9, 18.5).temperature, HealthLevel::Ok);
        assert_eq!(m.step(85.0, 18.5).temperature, HealthLevel::Critical);
        assert_eq!(m.step(78.0, 18.5).temperature, HealthLevel::Critical);
        assert_eq!(m.step(76.0, 18.5).temperature, HealthLevel::Warning);

        let mut m = HealthMonitor::default();
        assert_eq!(m.step(40.0, 17.4).voltage, HealthLevel::Warning);
        assert_eq!(m.step(40.0, 17.6).voltage, HealthLevel::Warning);
        assert_eq!(m.step(40.0, 17.9).voltage, HealthLevel::Ok);
        let h = m.step(40.0, 16.0);
        assert!(h.critical && h.warning);
        assert_eq!(m.step(f64::NAN, 18.0).temperature, HealthLevel::Critical);
    }
}
