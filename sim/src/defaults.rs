//! The documented defaults of every [`crate::config`] section (the tables of docs/sim.md).
//!
//! Guarantees: these values are the ones docs/sim.md lists (the field's for each preset); the
//! motion durations equal those of the `nbh_hal` motions at the 12 ms base period (tested in
//! `tests/config.rs`).

use std::f64::consts::PI;

use crate::config::{
    BallConfig, CameraConfig, ConfigError, ContactConfig, DiveConfig, FieldConfig, FieldPreset, GameConfig, ImuConfig,
    KickConfig, NetworkConfig, RobotConfig,
};
use crate::field::End;

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig::preset(FieldPreset::default())
    }
}

impl FieldConfig {
    /// The field of `preset` (the tables of docs/sim.md, where the paper's values are sourced).
    pub fn preset(preset: FieldPreset) -> FieldConfig {
        match preset {
            FieldPreset::Kidsize2007 => FieldConfig {
                preset,
                length: 6.0,
                width: 4.0,
                border: 0.7,
                goal_width: 1.5,
                goal_depth: 0.5,
                goal_height: 0.9,
                goal_wall_height: 0.4,
                post_radius: 0.05,
                penalty_mark_distance: 1.5,
                centre_circle_diameter: 1.2,
                line_width: 0.05,
                mark_size: 0.1,
                yellow_goal: End::NegativeX,
                corner_poles: false,
                pole_radius: 0.05,
                landmark_poles: true,
                landmark_pole_radius: 0.1,
                landmark_pole_segment: 0.2,
                landmark_pole_offset: 0.4,
                obstacles: Vec::new(),
            },
            FieldPreset::Hl9x6 => FieldConfig {
                preset,
                length: 9.0,
                width: 6.0,
                border: 1.0,
                goal_width: 2.6,
                goal_depth: 0.6,
                goal_height: 0.9,
                goal_wall_height: 0.0,
                post_radius: 0.05,
                penalty_mark_distance: 1.5,
                centre_circle_diameter: 1.5,
                line_width: 0.05,
                mark_size: 0.1,
                yellow_goal: End::NegativeX,
                corner_poles: true,
                pole_radius: 0.05,
                landmark_poles: false,
                landmark_pole_radius: 0.1,
                landmark_pole_segment: 0.2,
                landmark_pole_offset: 0.4,
                obstacles: Vec::new(),
            },
        }
    }

    /// This field with the keys of a `[field]` TOML table (already known to parse) put over it.
    pub(crate) fn overlaid(&self, given: toml::Table) -> Result<FieldConfig, ConfigError> {
        let fail = |e: String| ConfigError::Parse(format!("field: {e}"));
        let mut table = toml::Table::try_from(self).map_err(|e| fail(e.to_string()))?;
        table.extend(given);
        toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| fail(e.to_string()))
    }
}

impl Default for BallConfig {
    fn default() -> Self {
        BallConfig {
            radius: 0.075,
            friction: 0.8,
            stop_speed: 0.01,
            max_speed: 6.0,
            post_restitution: 0.6,
            robot_restitution: 0.3,
            replace_inset: 0.1,
        }
    }
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig { radius: 0.12, odometry_noise: 0.05, heading_noise: 0.0005 }
    }
}

impl Default for KickConfig {
    fn default() -> Self {
        KickConfig {
            duration: 2.8,
            contact_time: 1.5,
            min_speed: 0.5,
            max_speed: 2.2,
            speed_noise: 0.1,
            angle_noise: 0.08,
            reach: 0.32,
            foot_offset: 0.055,
            tolerance: 0.07,
            max_deflection: 0.5,
        }
    }
}

impl Default for DiveConfig {
    fn default() -> Self {
        DiveConfig {
            duration: 1.15,
            bend_duration: 2.5,
            cover_delay: 0.3,
            reach: 0.6,
            half_depth: 0.15,
            bend_half_width: 0.3,
            restitution: 0.3,
        }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            safe_speed: 0.15,
            fall_per_speed: 2.0,
            release_gap: 0.1,
            fall_time: 0.6,
            down_time: 1.0,
            getup_time: 3.2,
            walk_falls_per_minute: 0.1,
            turn_falls_per_minute: 0.1,
            kick_fall_chance: 0.02,
        }
    }
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig { accel_noise: 0.02, accel_bias: 0.02, gyro_noise: 0.02, gyro_bias: 0.03 }
    }
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            yaws: [0.0, 2.0 * PI / 3.0, -2.0 * PI / 3.0],
            horizontal_fov: 140f64.to_radians(),
            vertical_fov: 90f64.to_radians(),
            height: 0.55,
            tilt: 0.5,
            ball_range: 4.5,
            ball_range_walking: 2.5,
            landmark_range: 9.0,
            obstacle_range: 4.0,
            noise_base: 0.02,
            noise_per_m: 0.02,
            bearing_noise: 0.02,
            miss_base: 0.05,
            miss_per_m: 0.05,
            velocity_noise: 0.1,
            elevation_noise: 0.005,
            false_ball: 0.005,
            false_obstacle: 0.005,
        }
    }
}

impl Default for GameConfig {
    fn default() -> Self {
        GameConfig {
            team_numbers: [1, 2],
            half_duration: 600.0,
            initial_time: 1.0,
            ready_time: 30.0,
            set_time: 5.0,
            half_time_break: 10.0,
            broadcast_period: 0.5,
            leave_margin: 0.5,
            removal_time: 30.0,
            kick_off_time: 10.0,
            stall_time: 45.0,
        }
    }
}

impl Default for NetworkConfig {
    fn default() -> Self {
        NetworkConfig { latency: 0.02, jitter: 0.02, loss: 0.05, max_message: 512, capacity: 1024 }
    }
}
