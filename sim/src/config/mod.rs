//! The simulator's parameters: one TOML file, every field optional with a documented default
//! (the tables of docs/sim.md), units in the field docs (metres, seconds, radians, m/s).
//!
//! Guarantees: [`SimConfig::from_toml`] accepts exactly the files whose every value passes
//! [`SimConfig::validate`]: every number lies in its closed range of [`BOUNDS`] (so every value is
//! finite, every duration is at most an hour and every step at least 1 ms, so no tick count
//! can overflow), there are at most [`MAX_OBSTACLES`] obstacles, and the values that must fit
//! together do ([`RELATIONS`]). An unknown key, a wrong type, an out-of-range value or a conflict
//! is a [`ConfigError`] that names the key, the value and what is allowed. A validated config
//! never makes the world panic or produce non-finite poses (property-tested). The defaults
//! ([`SimConfig::kid_size`]) are the KidSize field of the NimbRo 2007 paper (6 m × 4 m, coloured
//! goals with walls, two landmark poles); [`SimConfig::hl9x6`] is the 9 m × 6 m Humanoid League
//! field. In TOML, `field.preset` (`"kidsize2007"` or `"hl9x6"`) chooses which of the two the
//! field keys the file leaves out come from.
//!
//! - `bounds.rs`: the one table of ranges, which docs/sim.md repeats (tested).
//! - `relations.rs`: the cross-field constraints, also listed in docs/sim.md (tested).
//! - `error.rs`: [`ConfigError`].

mod bounds;
mod error;
mod relations;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::field::End;

pub use bounds::{BOUNDS, Bound, MAX_OBSTACLES};
pub use error::ConfigError;
pub(crate) use relations::nearest_visible_ground;
pub use relations::{RELATIONS, Relation};

/// Everything the simulator needs, by topic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// The fixed step (the programs' base period), s.
    pub dt: f64,
    /// Field geometry.
    pub field: FieldConfig,
    /// The ball.
    pub ball: BallConfig,
    /// Robot size and walking noise.
    pub robot: RobotConfig,
    /// Kicks.
    pub kick: KickConfig,
    /// Goalie dives and the bend.
    pub dive: DiveConfig,
    /// Robot–robot contact, falls and get-ups.
    pub contact: ContactConfig,
    /// The inertial sensors.
    pub imu: ImuConfig,
    /// The cameras and percepts.
    pub camera: CameraConfig,
    /// GameController timing.
    pub game: GameConfig,
    /// The team network.
    pub network: NetworkConfig,
}

/// Which field [`FieldConfig`] starts from; the keys a TOML file gives override it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldPreset {
    /// The KidSize field of the NimbRo 2007 paper: 6 m × 4 m, goals of 1.5 m with 0.4 m walls,
    /// the yellow goal at −x, two landmark poles at the ends of the centre line.
    #[default]
    Kidsize2007,
    /// The Humanoid League's 9 m × 6 m field: goals of 2.6 m without walls, corner poles.
    Hl9x6,
}

impl FieldPreset {
    /// Every preset with its TOML name.
    pub const ALL: [(FieldPreset, &'static str); 2] =
        [(FieldPreset::Kidsize2007, "kidsize2007"), (FieldPreset::Hl9x6, "hl9x6")];

    /// The TOML name (`kidsize2007`, `hl9x6`).
    pub fn name(self) -> &'static str {
        FieldPreset::ALL.iter().find(|(p, _)| *p == self).map_or("", |(_, n)| n)
    }

    /// The preset of a TOML name, or an error listing the names.
    pub fn parse(name: &str) -> Result<FieldPreset, String> {
        FieldPreset::ALL.iter().find(|(_, n)| *n == name).map(|(p, _)| *p).ok_or_else(|| {
            format!("unknown field preset `{name}`; the presets are `kidsize2007` (the default) and `hl9x6`")
        })
    }
}

/// Field geometry. Lines are where the rules put them; goal posts stand on the goal line just
/// outside the goal width (which is the inner distance between the posts).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldConfig {
    /// The preset the field keys left out of a TOML file come from.
    pub preset: FieldPreset,
    /// Touch line length (goal line to goal line), m.
    pub length: f64,
    /// Goal line length, m.
    pub width: f64,
    /// Free strip around the lines that robots can walk on (the carpet beyond the lines), m.
    pub border: f64,
    /// Inner distance between the goal posts, m.
    pub goal_width: f64,
    /// Depth of the goal behind the goal line, m.
    pub goal_depth: f64,
    /// Height of the posts and the crossbar, m (the camera renderer draws them).
    pub goal_height: f64,
    /// Height of the goal's back and side walls, in the goal's colour, m (0: no walls).
    pub goal_wall_height: f64,
    /// Radius of goal posts, m.
    pub post_radius: f64,
    /// Distance of each penalty mark from its goal line, m.
    pub penalty_mark_distance: f64,
    /// Diameter of the centre circle, m.
    pub centre_circle_diameter: f64,
    /// Width of the white lines, m.
    pub line_width: f64,
    /// Side of the square centre and penalty marks, m.
    pub mark_size: f64,
    /// The end whose goal is yellow (the other one is blue).
    pub yellow_goal: End,
    /// Corner poles stand at the four corners.
    pub corner_poles: bool,
    /// Radius of corner poles and obstacle poles, m.
    pub pole_radius: f64,
    /// Two landmark poles stand beside the field at the ends of the centre line, each of three
    /// segments: the lowest and the highest in the colour of the goal on the pole's left (seen
    /// from the field), the middle one in the other goal's colour.
    pub landmark_poles: bool,
    /// Radius of the landmark poles, m.
    pub landmark_pole_radius: f64,
    /// Height of each of a landmark pole's three segments, m.
    pub landmark_pole_segment: f64,
    /// Distance of the landmark poles' centres outside the touch lines, m.
    pub landmark_pole_offset: f64,
    /// Obstacle poles (technical challenges), field coordinates [x, y] in m.
    pub obstacles: Vec<[f64; 2]>,
}

/// The ball.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BallConfig {
    /// Radius, m.
    pub radius: f64,
    /// Rolling friction: constant deceleration, m/s².
    pub friction: f64,
    /// Speed below which the ball stops, m/s.
    pub stop_speed: f64,
    /// Largest ball speed, m/s.
    pub max_speed: f64,
    /// Share of the normal speed kept in a bounce off a goal post, corner or obstacle pole.
    pub post_restitution: f64,
    /// Share of the normal (relative) speed kept in a bounce off a robot.
    pub robot_restitution: f64,
    /// A ball out of play is placed this far inside the line it crossed, m.
    pub replace_inset: f64,
}

/// Robots: size and walking.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Radius of the robot's footprint (collisions, occlusion), m.
    pub radius: f64,
    /// Relative odometry noise: each step's motion is scaled by 1 + N(0, σ) per axis.
    pub odometry_noise: f64,
    /// Extra heading noise per step, rad (σ).
    pub heading_noise: f64,
}

/// Kicks: an impulse at the moment the foot meets the ball.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KickConfig {
    /// Duration of the whole kick motion (the `nbh_hal` kick: 2.8 s), s.
    pub duration: f64,
    /// Time from the start until the foot meets the ball (end of the swing keyframe), s.
    pub contact_time: f64,
    /// Ball speed of a kick with strength 0, m/s.
    pub min_speed: f64,
    /// Ball speed of a kick with strength 1, m/s.
    pub max_speed: f64,
    /// Relative speed noise (σ).
    pub speed_noise: f64,
    /// Direction noise (σ), rad.
    pub angle_noise: f64,
    /// The ball must be in front of the robot's centre by at most this, m.
    pub reach: f64,
    /// Lateral offset of each foot from the robot's centre line, m.
    pub foot_offset: f64,
    /// Largest lateral distance of the ball's centre from the kicking foot, m.
    pub tolerance: f64,
    /// Direction error of a ball hit at the edge of the tolerance, rad (it goes off to the side).
    pub max_deflection: f64,
}

/// Goalie dives and the bend.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiveConfig {
    /// Duration of a side dive until the robot lies (the `nbh_hal` dive: 1.15 s), s.
    pub duration: f64,
    /// Duration of the bend (the `nbh_hal` bend: 2.5 s), s.
    pub bend_duration: f64,
    /// Time from the start until the body covers its region, s.
    pub cover_delay: f64,
    /// Sideways reach of a dive from the robot's centre, m.
    pub reach: f64,
    /// Half the depth (along the robot's x) of the covered region, m.
    pub half_depth: f64,
    /// Half the width of the region the bend covers, m.
    pub bend_half_width: f64,
    /// Share of the ball's speed kept when it bounces off the covering body.
    pub restitution: f64,
}

/// Robot–robot contact, falls and getting up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Closing speed below which a contact never makes a robot fall, m/s.
    pub safe_speed: f64,
    /// Fall probability per m/s of closing speed above `safe_speed`, at contact onset.
    pub fall_per_speed: f64,
    /// Gap between the discs at which a contact ends, m: robots that keep pushing stay in one
    /// contact (one fall draw) instead of touching anew every tick.
    pub release_gap: f64,
    /// Time from losing balance to lying, s.
    pub fall_time: f64,
    /// Time lying before the get-up starts, s.
    pub down_time: f64,
    /// Duration of the get-up motion (the `nbh_hal` get-up from prone: 3.2 s), s.
    pub getup_time: f64,
    /// Falls per minute of walking at the gait's full speed, without any contact; the rate
    /// scales with the square of the speed's share of the gait's limit.
    pub walk_falls_per_minute: f64,
    /// Falls per minute of turning at the gait's full turn rate; scales with its square.
    pub turn_falls_per_minute: f64,
    /// Probability that a kick makes the kicker fall (drawn at the foot's contact).
    pub kick_fall_chance: f64,
}

/// The inertial sensors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuConfig {
    /// Accelerometer noise (σ), g.
    pub accel_noise: f64,
    /// Spread (σ) of the constant accelerometer bias drawn per robot, g.
    pub accel_bias: f64,
    /// Gyro noise (σ), rad/s.
    pub gyro_noise: f64,
    /// Spread (σ) of the constant gyro bias drawn per robot, rad/s.
    pub gyro_bias: f64,
}

/// The three cameras and the percepts they give.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Yaw of each camera relative to the trunk, rad (paper: 0°, ±120°).
    pub yaws: [f64; 3],
    /// Horizontal field of view of each camera, rad (paper: 140°).
    pub horizontal_fov: f64,
    /// Vertical field of view, rad (paper: 90°).
    pub vertical_fov: f64,
    /// Camera height above the ground, m.
    pub height: f64,
    /// Downward tilt of the optical axes, rad. With the vertical field of view this sets the
    /// nearest visible ground distance.
    pub tilt: f64,
    /// Largest ball range while standing, m.
    pub ball_range: f64,
    /// Largest ball range while walking (motion blur), m.
    pub ball_range_walking: f64,
    /// Largest range of goal posts, goals and corner poles, m.
    pub landmark_range: f64,
    /// Largest range of obstacles (robots, poles) and field markers, m.
    pub obstacle_range: f64,
    /// Range noise: σ = `noise_base` + `noise_per_m` · range; the constant part, m.
    pub noise_base: f64,
    /// Range noise: the part per metre of range.
    pub noise_per_m: f64,
    /// Bearing noise (σ), rad.
    pub bearing_noise: f64,
    /// False negatives: miss probability = `miss_base` + `miss_per_m` · range; the constant part.
    pub miss_base: f64,
    /// False negatives: the part per metre of range, 1/m.
    pub miss_per_m: f64,
    /// Ball velocity estimate noise (σ), m/s.
    pub velocity_noise: f64,
    /// Error (σ) of an object's elevation angle below the horizon, rad. Ground projection turns
    /// it into a range error of `elevation_noise · (range² + height²) / height`: the range
    /// noise grows with the square of the distance.
    pub elevation_noise: f64,
    /// Probability per frame of a false ball (when no ball is seen): a ball percept at a random
    /// place in the front camera's view.
    pub false_ball: f64,
    /// Probability per frame of a false obstacle (when none is seen), alike.
    pub false_obstacle: f64,
}

/// The GameController's timing and rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GameConfig {
    /// Team numbers on the wire (home, away).
    pub team_numbers: [u8; 2],
    /// Length of one half of playing time, s.
    pub half_duration: f64,
    /// Time in initial before ready, s.
    pub initial_time: f64,
    /// Time in ready (robots walk to their kick-off positions), s.
    pub ready_time: f64,
    /// Time in set (nobody moves), s.
    pub set_time: f64,
    /// Half-time break (state finished between the halves), s.
    pub half_time_break: f64,
    /// Period of the GameController broadcast, s (real GC: 2 Hz).
    pub broadcast_period: f64,
    /// A robot whose centre leaves the field lines by more than this is removed, m.
    pub leave_margin: f64,
    /// Time a removed robot stays out before it re-enters at the touch line, s.
    pub removal_time: f64,
    /// After a kick-off, the team that does not kick off stays out of the centre circle until
    /// the ball is touched or this much playing time has passed, s (rules: 10 s).
    pub kick_off_time: f64,
    /// When nobody has touched the ball for this much playing time, the referee drops it on the
    /// centre mark, s.
    pub stall_time: f64,
}

/// The simulated WLAN between teammates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkConfig {
    /// Mean latency, s.
    pub latency: f64,
    /// Uniform jitter added to the latency, s (latency + [0, jitter)).
    pub jitter: f64,
    /// Probability that one message to one teammate is lost.
    pub loss: f64,
    /// Largest message, bytes (HSL `TEAM_MESSAGE_MAX_SIZE`).
    pub max_message: usize,
    /// Largest number of messages in flight; more are dropped and counted.
    pub capacity: usize,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig::kid_size()
    }
}

impl SimConfig {
    /// The defaults of docs/sim.md: the KidSize field of the NimbRo 2007 paper
    /// ([`FieldPreset::Kidsize2007`]).
    pub fn kid_size() -> SimConfig {
        SimConfig::with_field(FieldPreset::Kidsize2007)
    }

    /// The Humanoid League's 9 m × 6 m field ([`FieldPreset::Hl9x6`]); every other parameter as
    /// [`SimConfig::kid_size`].
    pub fn hl9x6() -> SimConfig {
        SimConfig::with_field(FieldPreset::Hl9x6)
    }

    /// The defaults with the field of `preset`.
    pub fn with_field(preset: FieldPreset) -> SimConfig {
        SimConfig {
            dt: 0.012,
            field: FieldConfig::preset(preset),
            ball: BallConfig::default(),
            robot: RobotConfig::default(),
            kick: KickConfig::default(),
            dive: DiveConfig::default(),
            contact: ContactConfig::default(),
            imu: ImuConfig::default(),
            camera: CameraConfig::default(),
            game: GameConfig::default(),
            network: NetworkConfig::default(),
        }
    }

    /// Parses a TOML document (missing keys take their defaults, missing field keys those of
    /// `field.preset`) and validates it.
    pub fn from_toml(text: &str) -> Result<SimConfig, ConfigError> {
        let parse = |e: toml::de::Error| ConfigError::Parse(e.to_string());
        // Parsed straight from the text first, so that unknown keys and wrong types are reported
        // with their line.
        let mut config: SimConfig = toml::from_str(text).map_err(parse)?;
        if config.field.preset != FieldPreset::default() {
            let table: toml::Table = toml::from_str(text).map_err(parse)?;
            let given = table.get("field").and_then(toml::Value::as_table).cloned().unwrap_or_default();
            config.field = FieldConfig::preset(config.field.preset).overlaid(given)?;
        }
        config.validate()?;
        Ok(config)
    }

    /// Reads, parses and validates a TOML file.
    pub fn load(path: &Path) -> Result<SimConfig, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Read { path: path.display().to_string(), reason: e.to_string() })?;
        SimConfig::from_toml(&text).map_err(|e| match e {
            ConfigError::Parse(m) => ConfigError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// The configuration as TOML (every field, so it documents the defaults).
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers, bools and arrays cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every value against its range ([`BOUNDS`]) and then the values that must fit
    /// together ([`RELATIONS`]); the error names the first offending key, its value and what is
    /// allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        bounds::check(self)?;
        relations::check(self)
    }
}
