//! The one table of ranges: every number of a [`SimConfig`] with its closed range and unit.
//!
//! Guarantees: [`BOUNDS`] lists every numeric key exactly once (arrays: every entry) and
//! [`check`] rejects a value outside `[min, max]`, NaN included; docs/sim.md lists the same
//! ranges (`tests/config.rs` parses its table). The ranges come from physics and the rules: a
//! KidSize-like field of at most 30 m × 20 m, steps of 1 to 50 ms, halves of at most an hour,
//! durations that fit in u32 ticks many times over, noise below what makes the percepts or the
//! odometry meaningless, probabilities in [0, 1]. Constraints between keys are in
//! `relations.rs`.

use super::SimConfig;
use super::error::{ConfigError, number};

/// Largest number of obstacle poles (technical challenges use a few; each is checked every tick
/// against every robot and the ball).
pub const MAX_OBSTACLES: usize = 16;

/// The range of one key.
#[derive(Clone, Copy, Debug)]
pub struct Bound {
    /// The TOML key, `section.name` (the Rust field path).
    pub key: &'static str,
    pub min: f64,
    pub max: f64,
    /// The unit, `–` for a ratio or a count without one.
    pub unit: &'static str,
    /// The value is an integer in TOML (`usize`, `u8`).
    pub integer: bool,
    /// Entry `i` of the key's value (a scalar has entry 0 only); `None` past the end.
    pub value: fn(&SimConfig, usize) -> Option<f64>,
}

impl Bound {
    /// The values of the key in `config` (one for a scalar).
    pub fn values(&self, config: &SimConfig) -> impl Iterator<Item = f64> {
        let value = self.value;
        (0..).map_while(move |i| value(config, i))
    }

    /// The range as messages and docs/sim.md show it, e.g. `[0.001, 0.05] s`.
    pub fn range(&self) -> String {
        let unit = if self.unit == "–" { String::new() } else { format!(" {}", self.unit) };
        format!("[{}, {}]{unit}", number(self.min), number(self.max))
    }
}

/// The numbers a config key can hold.
trait Values {
    const INTEGER: bool;
    fn nth(&self, i: usize) -> Option<f64>;
}

impl Values for f64 {
    const INTEGER: bool = false;
    fn nth(&self, i: usize) -> Option<f64> {
        (i == 0).then_some(*self)
    }
}

impl Values for usize {
    const INTEGER: bool = true;
    fn nth(&self, i: usize) -> Option<f64> {
        // Exact up to 2^53, and monotone beyond: the comparison with the range stays right.
        (i == 0).then_some(*self as f64)
    }
}

impl<const N: usize> Values for [f64; N] {
    const INTEGER: bool = false;
    fn nth(&self, i: usize) -> Option<f64> {
        self.get(i).copied()
    }
}

impl<const N: usize> Values for [u8; N] {
    const INTEGER: bool = true;
    fn nth(&self, i: usize) -> Option<f64> {
        self.get(i).map(|&v| f64::from(v))
    }
}

/// Whether the field a getter reads is an integer (the getter is never called).
const fn integer<V: Values>(_: fn(&SimConfig) -> &V) -> bool {
    V::INTEGER
}

/// One [`Bound`] per line: `path: min ..= max, "unit";`, where the key is the field path.
macro_rules! bounds {
    ($($first:ident $(. $rest:ident)* : $min:literal ..= $max:literal, $unit:literal;)*) => {
        &[$(Bound {
            key: concat!(stringify!($first) $(, ".", stringify!($rest))*),
            min: $min,
            max: $max,
            unit: $unit,
            integer: integer(|c: &SimConfig| &c.$first $(.$rest)*),
            value: |c: &SimConfig, i: usize| Values::nth(&c.$first $(.$rest)*, i),
        }),*]
    };
}

/// Every numeric key and its closed range (the parameter table of docs/sim.md).
pub const BOUNDS: &[Bound] = bounds! {
    dt: 0.001 ..= 0.05, "s";
    field.length: 2.0 ..= 30.0, "m";
    field.width: 1.0 ..= 20.0, "m";
    field.border: 0.1 ..= 5.0, "m";
    field.goal_width: 0.3 ..= 20.0, "m";
    field.goal_depth: 0.1 ..= 2.0, "m";
    field.goal_height: 0.2 ..= 3.0, "m";
    field.goal_wall_height: 0.0 ..= 3.0, "m";
    field.post_radius: 0.01 ..= 0.5, "m";
    field.penalty_mark_distance: 0.3 ..= 15.0, "m";
    field.centre_circle_diameter: 0.1 ..= 20.0, "m";
    field.line_width: 0.01 ..= 0.3, "m";
    field.mark_size: 0.02 ..= 0.5, "m";
    field.pole_radius: 0.01 ..= 0.5, "m";
    field.landmark_pole_radius: 0.02 ..= 0.5, "m";
    field.landmark_pole_segment: 0.05 ..= 1.0, "m";
    field.landmark_pole_offset: 0.0 ..= 5.0, "m";
    ball.radius: 0.02 ..= 0.5, "m";
    ball.friction: 0.01 ..= 10.0, "m/s²";
    ball.stop_speed: 0.0 ..= 1.0, "m/s";
    ball.max_speed: 0.1 ..= 15.0, "m/s";
    ball.post_restitution: 0.0 ..= 1.0, "–";
    ball.robot_restitution: 0.0 ..= 1.0, "–";
    ball.replace_inset: 0.0 ..= 15.0, "m";
    robot.radius: 0.05 ..= 1.0, "m";
    robot.odometry_noise: 0.0 ..= 1.0, "–";
    robot.heading_noise: 0.0 ..= 0.1, "rad";
    kick.duration: 0.1 ..= 10.0, "s";
    kick.contact_time: 0.0 ..= 10.0, "s";
    kick.min_speed: 0.0 ..= 15.0, "m/s";
    kick.max_speed: 0.1 ..= 15.0, "m/s";
    kick.speed_noise: 0.0 ..= 1.0, "–";
    kick.angle_noise: 0.0 ..= 1.0, "rad";
    kick.reach: 0.05 ..= 2.0, "m";
    kick.foot_offset: 0.0 ..= 0.5, "m";
    kick.tolerance: 0.005 ..= 0.5, "m";
    kick.max_deflection: 0.0 ..= 1.5, "rad";
    dive.duration: 0.1 ..= 10.0, "s";
    dive.bend_duration: 0.1 ..= 10.0, "s";
    dive.cover_delay: 0.0 ..= 10.0, "s";
    dive.reach: 0.05 ..= 2.0, "m";
    dive.half_depth: 0.01 ..= 1.0, "m";
    dive.bend_half_width: 0.01 ..= 2.0, "m";
    dive.restitution: 0.0 ..= 1.0, "–";
    contact.safe_speed: 0.0 ..= 10.0, "m/s";
    contact.fall_per_speed: 0.0 ..= 1e6, "1/(m/s)";
    contact.release_gap: 0.0 ..= 0.5, "m";
    contact.fall_time: 0.05 ..= 10.0, "s";
    contact.down_time: 0.0 ..= 60.0, "s";
    contact.getup_time: 0.1 ..= 30.0, "s";
    contact.walk_falls_per_minute: 0.0 ..= 60.0, "1/min";
    contact.turn_falls_per_minute: 0.0 ..= 60.0, "1/min";
    contact.kick_fall_chance: 0.0 ..= 1.0, "–";
    imu.accel_noise: 0.0 ..= 1.0, "g";
    imu.accel_bias: 0.0 ..= 1.0, "g";
    imu.gyro_noise: 0.0 ..= 1.0, "rad/s";
    imu.gyro_bias: 0.0 ..= 1.0, "rad/s";
    camera.yaws: -6.3 ..= 6.3, "rad";
    camera.horizontal_fov: 0.1 ..= 6.3, "rad";
    camera.vertical_fov: 0.1 ..= 3.1, "rad";
    camera.height: 0.05 ..= 3.0, "m";
    camera.tilt: 0.0 ..= 1.5, "rad";
    camera.ball_range: 0.1 ..= 50.0, "m";
    camera.ball_range_walking: 0.1 ..= 50.0, "m";
    camera.landmark_range: 0.1 ..= 50.0, "m";
    camera.obstacle_range: 0.1 ..= 50.0, "m";
    camera.noise_base: 0.0 ..= 1.0, "m";
    camera.noise_per_m: 0.0 ..= 1.0, "–";
    camera.bearing_noise: 0.0 ..= 1.0, "rad";
    camera.miss_base: 0.0 ..= 1.0, "–";
    camera.miss_per_m: 0.0 ..= 1.0, "1/m";
    camera.velocity_noise: 0.0 ..= 10.0, "m/s";
    camera.elevation_noise: 0.0 ..= 0.2, "rad";
    camera.false_ball: 0.0 ..= 1.0, "–";
    camera.false_obstacle: 0.0 ..= 1.0, "–";
    game.team_numbers: 0.0 ..= 255.0, "–";
    game.half_duration: 1.0 ..= 3600.0, "s";
    game.initial_time: 0.0 ..= 600.0, "s";
    game.ready_time: 0.0 ..= 600.0, "s";
    game.set_time: 0.0 ..= 600.0, "s";
    game.half_time_break: 0.0 ..= 1800.0, "s";
    game.broadcast_period: 0.05 ..= 10.0, "s";
    game.leave_margin: 0.0 ..= 5.0, "m";
    game.removal_time: 0.0 ..= 600.0, "s";
    game.kick_off_time: 0.0 ..= 60.0, "s";
    game.stall_time: 5.0 ..= 3600.0, "s";
    network.latency: 0.0 ..= 5.0, "s";
    network.jitter: 0.0 ..= 5.0, "s";
    network.loss: 0.0 ..= 1.0, "–";
    network.max_message: 1.0 ..= 65507.0, "bytes";
    network.capacity: 1.0 ..= 65536.0, "messages";
};

/// The first value outside its range, then too many obstacles.
pub(super) fn check(config: &SimConfig) -> Result<(), ConfigError> {
    for bound in BOUNDS {
        let several = (bound.value)(config, 1).is_some();
        for (i, v) in bound.values(config).enumerate() {
            // Written so that NaN fails.
            if !(v >= bound.min && v <= bound.max) {
                let value = if several { format!("{} (entry {i})", number(v)) } else { number(v) };
                return Err(ConfigError::OutOfRange { field: bound.key, value, range: bound.range() });
            }
        }
    }
    let obstacles = config.field.obstacles.len();
    if obstacles > MAX_OBSTACLES {
        return Err(ConfigError::OutOfRange {
            field: "field.obstacles",
            value: format!("a list of {obstacles} poles"),
            range: format!("[0, {MAX_OBSTACLES}] poles"),
        });
    }
    Ok(())
}
