//! The constraints between keys: pairs whose misorder makes the world panic (`clamp` with
//! crossed limits) or silently misbehave (kicks that can never meet the ball, a camera that sees
//! nothing, a removal rule that never fires).
//!
//! Guarantees: [`check`] runs after the ranges of `bounds.rs` (so every value is finite) and
//! returns the first violated [`Relation`] as a [`ConfigError::Conflict`] naming its keys, the
//! value and the limit the other keys set; docs/sim.md lists every [`Relation::rule`] verbatim
//! (tested).

use super::SimConfig;
use super::error::{ConfigError, limit, number};

/// One constraint between keys.
pub struct Relation {
    /// Every key involved, the one the error is about first.
    pub keys: &'static [&'static str],
    /// The rule, as the constraints table of docs/sim.md writes it.
    pub rule: &'static str,
    /// What goes wrong without it (docs/sim.md's reason column).
    pub why: &'static str,
    /// The first key's value and what it must be, if the rule is broken.
    violation: fn(&SimConfig) -> Option<(String, String)>,
}

/// `Some((value, limit))` when `broken`.
fn broken(broken: bool, value: f64, what: impl FnOnce() -> String) -> Option<(String, String)> {
    broken.then(|| (number(value), what()))
}

/// The nearest ground distance the cameras see (the sensors' `min_range`), m.
pub(crate) fn nearest_visible_ground(c: &SimConfig) -> f64 {
    let cam = &c.camera;
    cam.height / (cam.tilt + 0.5 * cam.vertical_fov).min(1.5).tan()
}

/// Every constraint, in the order they are checked.
pub const RELATIONS: &[Relation] = &[
    Relation {
        keys: &["ball.replace_inset", "field.width"],
        rule: "`ball.replace_inset` < `field.width` / 2",
        why: "a ball out over a touch line is placed this far inside it; more would place it beyond the other line",
        violation: |c| {
            let half = 0.5 * c.field.width;
            broken(c.ball.replace_inset >= half, c.ball.replace_inset, || {
                format!("below half the field width ({} m)", limit(half))
            })
        },
    },
    Relation {
        keys: &["ball.replace_inset", "field.length"],
        rule: "`ball.replace_inset` < `field.length` / 2",
        why: "the same along the touch line (`clamp` with crossed limits panics)",
        violation: |c| {
            let half = 0.5 * c.field.length;
            broken(c.ball.replace_inset >= half, c.ball.replace_inset, || {
                format!("below half the field length ({} m)", limit(half))
            })
        },
    },
    Relation {
        keys: &["field.goal_width", "field.post_radius", "field.width"],
        rule: "`field.goal_width` + 2 · `field.post_radius` < `field.width`",
        why: "the posts stand outside the goal width and must stand inside the touch lines",
        violation: |c| {
            let f = &c.field;
            let room = f.width - 2.0 * f.post_radius;
            broken(f.goal_width >= room, f.goal_width, || {
                format!("less than the field width minus both posts ({} m)", limit(room))
            })
        },
    },
    Relation {
        keys: &["field.goal_width", "ball.radius"],
        rule: "`field.goal_width` > 2 · `ball.radius`",
        why: "the ball must fit between the posts, or no goal can be scored",
        violation: |c| {
            let diameter = 2.0 * c.ball.radius;
            broken(c.field.goal_width <= diameter, c.field.goal_width, || {
                format!("more than the ball's diameter ({} m)", limit(diameter))
            })
        },
    },
    Relation {
        keys: &["field.penalty_mark_distance", "field.length"],
        rule: "`field.penalty_mark_distance` < `field.length` / 2",
        why: "each penalty mark lies in front of its own goal, in its own half",
        violation: |c| {
            let half = 0.5 * c.field.length;
            broken(c.field.penalty_mark_distance >= half, c.field.penalty_mark_distance, || {
                format!("below half the field length ({} m)", limit(half))
            })
        },
    },
    Relation {
        keys: &["field.centre_circle_diameter", "field.width"],
        rule: "`field.centre_circle_diameter` < `field.width`",
        why: "the centre circle lies inside the touch lines",
        violation: |c| {
            broken(c.field.centre_circle_diameter >= c.field.width, c.field.centre_circle_diameter, || {
                format!("below the field width ({} m)", limit(c.field.width))
            })
        },
    },
    Relation {
        keys: &["field.centre_circle_diameter", "robot.radius", "field.length"],
        rule: "`field.centre_circle_diameter` / 2 + `robot.radius` ≤ `field.length` / 4",
        why: "the field players' start poses (half way to the own goal line) must be legal kick-off positions outside the circle, where the referee places robots at set",
        violation: |c| {
            let most = 2.0 * (0.25 * c.field.length - c.robot.radius);
            broken(c.field.centre_circle_diameter > most, c.field.centre_circle_diameter, || {
                format!(
                    "at most 2 · (`field.length` / 4 − `robot.radius`) = {} m, so the start poses lie outside the circle",
                    limit(most)
                )
            })
        },
    },
    Relation {
        keys: &["field.obstacles", "field.length", "field.width"],
        rule: "every `field.obstacles` entry [x, y] lies within ±`field.length` / 2 in x and ±`field.width` / 2 in y",
        why: "obstacle poles stand on the field",
        violation: |c| {
            let (hl, hw) = (0.5 * c.field.length, 0.5 * c.field.width);
            let (i, [x, y]) =
                c.field.obstacles.iter().enumerate().find(|(_, [x, y])| !(x.abs() <= hl && y.abs() <= hw))?;
            Some((
                format!("[{}, {}] (entry {i})", number(*x), number(*y)),
                format!("inside the field lines (|x| ≤ {} m, |y| ≤ {} m)", limit(hl), limit(hw)),
            ))
        },
    },
    Relation {
        keys: &["field.goal_wall_height", "field.goal_height"],
        rule: "`field.goal_wall_height` ≤ `field.goal_height`",
        why: "the goal's walls stand under its crossbar",
        violation: |c| {
            let f = &c.field;
            broken(f.goal_wall_height > f.goal_height, f.goal_wall_height, || {
                format!("at most `field.goal_height` ({} m)", limit(f.goal_height))
            })
        },
    },
    Relation {
        keys: &["field.landmark_pole_offset", "field.landmark_pole_radius", "field.border"],
        rule: "with `field.landmark_poles`, `field.landmark_pole_offset` + `field.landmark_pole_radius` ≤ `field.border`",
        why: "the landmark poles stand on the carpet beside the touch lines, where the robots and the ball can meet them",
        violation: |c| {
            let f = &c.field;
            let room = f.border - f.landmark_pole_radius;
            broken(f.landmark_poles && f.landmark_pole_offset > room, f.landmark_pole_offset, || {
                format!("at most `field.border` − `field.landmark_pole_radius` ({} m)", limit(room))
            })
        },
    },
    Relation {
        keys: &["game.leave_margin", "field.border"],
        rule: "`game.leave_margin` < `field.border`",
        why: "robots are kept within the border, so a larger margin never removes a robot that walks off",
        violation: |c| {
            broken(c.game.leave_margin >= c.field.border, c.game.leave_margin, || {
                format!("below the border ({} m)", limit(c.field.border))
            })
        },
    },
    Relation {
        keys: &["ball.stop_speed", "ball.max_speed"],
        rule: "`ball.stop_speed` < `ball.max_speed`",
        why: "otherwise every ball stops at once",
        violation: |c| {
            broken(c.ball.stop_speed >= c.ball.max_speed, c.ball.stop_speed, || {
                format!("below `ball.max_speed` ({} m/s)", limit(c.ball.max_speed))
            })
        },
    },
    Relation {
        keys: &["kick.min_speed", "kick.max_speed"],
        rule: "`kick.min_speed` ≤ `kick.max_speed`",
        why: "strength 0 gives the one, strength 1 the other",
        violation: |c| {
            broken(c.kick.min_speed > c.kick.max_speed, c.kick.min_speed, || {
                format!("at most `kick.max_speed` ({} m/s)", limit(c.kick.max_speed))
            })
        },
    },
    Relation {
        keys: &["kick.max_speed", "ball.max_speed"],
        rule: "`kick.max_speed` ≤ `ball.max_speed`",
        why: "a faster kick would be silently capped at the ball's largest speed",
        violation: |c| {
            broken(c.kick.max_speed > c.ball.max_speed, c.kick.max_speed, || {
                format!("at most `ball.max_speed` ({} m/s)", limit(c.ball.max_speed))
            })
        },
    },
    Relation {
        keys: &["kick.contact_time", "kick.duration"],
        rule: "`kick.contact_time` < `kick.duration`",
        why: "the foot meets the ball during the kick",
        violation: |c| {
            broken(c.kick.contact_time >= c.kick.duration, c.kick.contact_time, || {
                format!("below `kick.duration` ({} s)", limit(c.kick.duration))
            })
        },
    },
    Relation {
        keys: &["kick.reach", "robot.radius", "ball.radius"],
        rule: "`kick.reach` > `robot.radius` + `ball.radius`",
        why: "an upright robot holds the ball at least that far from its centre, so a shorter reach misses every kick",
        violation: |c| {
            let closest = c.robot.radius + c.ball.radius;
            broken(c.kick.reach <= closest, c.kick.reach, || {
                format!("more than `robot.radius` + `ball.radius` ({} m)", limit(closest))
            })
        },
    },
    Relation {
        keys: &["dive.cover_delay", "dive.duration"],
        rule: "`dive.cover_delay` < `dive.duration`",
        why: "a dive covers its region before it ends",
        violation: |c| {
            broken(c.dive.cover_delay >= c.dive.duration, c.dive.cover_delay, || {
                format!("below `dive.duration` ({} s)", limit(c.dive.duration))
            })
        },
    },
    Relation {
        keys: &["dive.cover_delay", "dive.bend_duration"],
        rule: "`dive.cover_delay` < `dive.bend_duration`",
        why: "the bend covers its region before it ends",
        violation: |c| {
            broken(c.dive.cover_delay >= c.dive.bend_duration, c.dive.cover_delay, || {
                format!("below `dive.bend_duration` ({} s)", limit(c.dive.bend_duration))
            })
        },
    },
    Relation {
        keys: &["camera.ball_range_walking", "camera.ball_range"],
        rule: "`camera.ball_range_walking` ≤ `camera.ball_range`",
        why: "motion blur shortens the range",
        violation: |c| {
            broken(c.camera.ball_range_walking > c.camera.ball_range, c.camera.ball_range_walking, || {
                format!("at most `camera.ball_range` ({} m)", limit(c.camera.ball_range))
            })
        },
    },
    Relation {
        keys: &[
            "camera.height",
            "camera.tilt",
            "camera.vertical_fov",
            "camera.ball_range_walking",
            "camera.landmark_range",
            "camera.obstacle_range",
        ],
        rule: "`camera.height` / tan(min(`camera.tilt` + `camera.vertical_fov` / 2, 1.5)) < each of \
               `camera.ball_range_walking`, `camera.landmark_range`, `camera.obstacle_range`",
        why: "the nearest ground distance the cameras see must be below every range, or some objects are never seen",
        violation: |c| {
            let nearest = nearest_visible_ground(c);
            let cam = &c.camera;
            let shortest = cam.ball_range_walking.min(cam.landmark_range).min(cam.obstacle_range);
            broken(nearest >= shortest, cam.height, || {
                format!(
                    "low enough that the nearest visible ground ({} m) is below the shortest camera range ({} m)",
                    limit(nearest),
                    limit(shortest)
                )
            })
        },
    },
    Relation {
        keys: &["game.team_numbers"],
        rule: "the two `game.team_numbers` differ",
        why: "robots find their team's record in the GameController packet by team number",
        violation: |c| {
            let [home, away] = c.game.team_numbers;
            (home == away).then(|| (format!("[{home}, {away}]"), "two different numbers".to_string()))
        },
    },
];

/// The first violated constraint.
pub(super) fn check(config: &SimConfig) -> Result<(), ConfigError> {
    for relation in RELATIONS {
        if let Some((value, limit)) = (relation.violation)(config) {
            return Err(ConfigError::Conflict { field: relation.keys[0], value, limit, keys: relation.keys });
        }
    }
    Ok(())
}
