//! The values that cross the world's boundary: commands in, robot and ball states and events out.
//!
//! Guarantees: every type is `Copy` (events and states cost no allocation per tick) and
//! serialisable (replays); an [`Events`] list holds [`MAX_EVENTS`] events, enough for everything
//! one tick can produce with [`crate::MAX_ROBOTS`] robots per team, and counts any overflow.

use nbh_hal::body::Side;
use nbh_runtime::{Pose2, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::gamecontroller::{Team, Transition};

/// A kick request.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kick {
    #[serde(with = "side")]
    pub leg: Side,
    /// In [0, 1] (clamped; NaN counts as 0).
    pub strength: f64,
    /// Direction relative to the robot's heading, rad (clamped to ±`nbh_hal` `MAX_KICK_YAW`).
    pub yaw: f64,
}

/// `nbh_hal`'s `Side` has no serde support; it is written as "Left" / "Right".
mod side {
    use nbh_hal::body::Side;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    enum Wire {
        Left,
        Right,
    }

    pub fn serialize<S: Serializer>(side: &Side, s: S) -> Result<S::Ok, S::Error> {
        match side {
            Side::Left => Wire::Left,
            Side::Right => Wire::Right,
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Side, D::Error> {
        Ok(match Wire::deserialize(d)? {
            Wire::Left => Side::Left,
            Wire::Right => Side::Right,
        })
    }
}

/// A goalie motion request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Dive {
    Left,
    Right,
    /// Bend forward with spread arms (covers the front, the robot stays up).
    Bend,
}

/// What one robot's program asks for in one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotCommand {
    /// Gait target (vx m/s, vy m/s, vθ rad/s) in the robot frame.
    pub walk: Vec3,
    /// Start a kick (only in playing, and only once the gait has stopped).
    pub kick: Option<Kick>,
    /// Start a goalie motion (only in playing; takes precedence over a kick).
    pub dive: Option<Dive>,
    /// Gaze: trunk twist that turns the cameras, rad.
    pub gaze: f64,
}

/// What a robot is doing. Tick counters count from 0 at the start of the activity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Activity {
    /// Standing or walking under the gait engine.
    Walking,
    Kicking {
        elapsed: u32,
        kick: Kick,
        struck: bool,
    },
    Diving {
        elapsed: u32,
        dive: Dive,
    },
    /// Losing balance after a contact.
    Falling {
        elapsed: u32,
    },
    /// Lying.
    Down {
        elapsed: u32,
    },
    GettingUp {
        elapsed: u32,
    },
    /// Off the field (penalised); re-enters after `left` ticks.
    Removed {
        left: u32,
    },
}

impl Activity {
    /// The robot is on its feet (walking, kicking or bending).
    pub fn upright(&self) -> bool {
        match self {
            Activity::Walking | Activity::Kicking { .. } => true,
            Activity::Diving { dive, .. } => *dive == Dive::Bend,
            _ => false,
        }
    }

    /// The robot is on the field (not removed).
    pub fn on_field(&self) -> bool {
        !matches!(self, Activity::Removed { .. })
    }
}

/// A robot as a replay or a match runner sees it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    pub team: Team,
    /// Player number within the team, from 1.
    pub number: u8,
    /// True pose in field coordinates.
    pub pose: Pose2,
    /// True velocity (vx, vy, vθ) in field coordinates.
    pub velocity: Vec3,
    pub activity: Activity,
    /// Trunk tilt (roll, pitch), rad: 0 upright, ±π/2 lying.
    pub tilt: Vec2,
    /// Current gaze (trunk twist), rad.
    pub gaze: f64,
    /// Ticks in which the robot was commanded to move while the game state forbade it (GC
    /// compliance: motion in set).
    pub illegal_motion_ticks: u64,
    /// Kick requests refused because the robot was still walking.
    pub kicks_refused: u64,
}

/// The ball.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BallState {
    pub pos: Vec2,
    pub vel: Vec2,
}

/// Something that happened in one tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Event {
    /// The game state changed.
    State(Transition),
    Goal {
        team: Team,
    },
    /// The ball went into the goal straight from the kick-off shot: no goal for `team`, a goal
    /// kick for the defenders at `placed`.
    NoGoal {
        team: Team,
        placed: Vec2,
    },
    /// Nobody touched the ball for `game.stall_time`: the referee dropped it on the centre mark.
    DropBall,
    /// The ball left the field at `at` and was placed back at `placed`.
    BallOut {
        at: Vec2,
        placed: Vec2,
    },
    /// A kick met the ball and gave it `speed` (m/s).
    Kick {
        robot: usize,
        speed: f64,
    },
    /// A kick's foot swing found no ball in reach.
    KickMissed {
        robot: usize,
    },
    DiveStarted {
        robot: usize,
        dive: Dive,
    },
    /// A diving or bending goalie stopped the ball.
    Blocked {
        robot: usize,
    },
    /// The robot lost balance (contact).
    Fall {
        robot: usize,
    },
    /// The robot's get-up motion completed: it is walking again.
    GetUpDone {
        robot: usize,
    },
    /// The robot left the field and was taken off (`World::remove_robot` reports through its
    /// return value instead).
    Removed {
        robot: usize,
    },
    /// A removed robot re-entered at the touch line.
    ReEntered {
        robot: usize,
    },
}

/// Capacity of an [`Events`] list: per robot at most one event of its own activity (dive started,
/// kick or miss, got up, re-entered), one fall, one removal and one block; per tick at most two
/// state changes, a goal (or a goal that does not count) or a ball out, and a dropped ball.
pub const MAX_EVENTS: usize = 4 * 2 * crate::world::MAX_ROBOTS + 4;

/// The events of one tick, in the order they happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Events {
    items: [Option<Event>; MAX_EVENTS],
    len: usize,
    overflow: usize,
}

impl Default for Events {
    fn default() -> Self {
        Events { items: [None; MAX_EVENTS], len: 0, overflow: 0 }
    }
}

impl Events {
    pub(crate) fn push(&mut self, event: Event) {
        match self.items.get_mut(self.len) {
            Some(slot) => {
                *slot = Some(event);
                self.len += 1;
            }
            None => self.overflow += 1,
        }
    }

    /// The events, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Event> {
        self.items[..self.len].iter().flatten()
    }

    /// Number of events.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if nothing happened.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Events that did not fit (0 unless the capacity argument of the module doc is wrong).
    pub fn overflow(&self) -> usize {
        self.overflow
    }
}
