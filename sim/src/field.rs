//! Field geometry in field coordinates: origin at the centre mark, x along the touch lines, y to
//! the left, metres. The field knows its two ends ([`End`]); which team defends which end is the
//! game's business (the teams switch at half time, see `World::defends_negative_x`).
//!
//! Guarantees: every landmark is computed once from a validated [`FieldConfig`]; posts stand on
//! the goal lines just outside the goal width; [`Field::crossing`] classifies a ball position as
//! in play, a goal for a team, or out over a touch line or a goal line. The goals' colours and
//! the landmark poles' colour order follow `field.yellow_goal`: a landmark pole's outer segments
//! have the colour of the goal on its left as seen from the field, so the pole at +y is outer
//! in the −x goal's colour and the pole at −y in the +x goal's.

use nbh_runtime::Vec2;
use serde::{Deserialize, Serialize};

use crate::config::FieldConfig;

/// A circular pole: goal post, corner pole or obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pole {
    pub pos: Vec2,
    pub radius: f64,
}

/// One end of the field: the goal line at −x or the one at +x (TOML: `"negative_x"`,
/// `"positive_x"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    NegativeX,
    PositiveX,
}

impl End {
    /// The end a team defends, from whether it defends −x.
    pub fn defended(negative_x: bool) -> End {
        if negative_x { End::NegativeX } else { End::PositiveX }
    }

    /// −1 for the −x end, +1 for the +x end.
    pub fn sign(self) -> f64 {
        match self {
            End::NegativeX => -1.0,
            End::PositiveX => 1.0,
        }
    }

    /// The other end.
    pub fn other(self) -> End {
        match self {
            End::NegativeX => End::PositiveX,
            End::PositiveX => End::NegativeX,
        }
    }
}

/// The colour of a goal, and of a landmark pole's segments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalColour {
    Yellow,
    Blue,
}

impl GoalColour {
    /// The other goal's colour.
    pub fn other(self) -> GoalColour {
        match self {
            GoalColour::Yellow => GoalColour::Blue,
            GoalColour::Blue => GoalColour::Yellow,
        }
    }
}

/// A landmark pole: three stacked segments of `segment` height, the lowest and the highest in
/// the colour `outer`, the middle one in the other colour.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LandmarkPole {
    pub pole: Pole,
    pub outer: GoalColour,
    pub segment: f64,
}

/// Where the ball is relative to the lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Crossing {
    InPlay,
    /// Wholly over the goal line between the posts: in the goal at this end (a goal for the team
    /// that attacks it).
    Goal(End),
    /// Wholly over a touch line.
    TouchLine,
    /// Wholly over the goal line at this end, outside the goal.
    GoalLine(End),
}

/// The field's landmarks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Field {
    pub half_length: f64,
    pub half_width: f64,
    pub border: f64,
    pub half_goal_width: f64,
    pub goal_depth: f64,
    /// Height of the posts and the crossbar, m.
    pub goal_height: f64,
    /// Height of the goals' back and side walls, m (0: none).
    pub goal_wall_height: f64,
    /// The end whose goal is yellow.
    pub yellow_end: End,
    pub line_width: f64,
    /// Side of the square centre and penalty marks, m.
    pub mark_size: f64,
    /// Goal posts: −x left, −x right, +x left, +x right (left/right as seen by the goal's
    /// defender looking at the field).
    pub posts: [Pole; 4],
    /// Everything round the ball bounces off besides the posts: the corner poles (if any), the
    /// landmark poles (if any), then the obstacles.
    pub poles: Vec<Pole>,
    /// The landmark poles, in field order: the one at −y, then the one at +y (none if the field
    /// has none).
    pub landmarks: Vec<LandmarkPole>,
    /// How many of `poles` are corner poles (0 or 4).
    pub corner_count: usize,
    /// Penalty marks: −x, +x.
    pub penalty_marks: [Vec2; 2],
    pub centre_circle_radius: f64,
}

impl Field {
    /// The field of a validated configuration.
    pub fn new(c: &FieldConfig) -> Field {
        let (hl, hw) = (0.5 * c.length, 0.5 * c.width);
        let py = 0.5 * c.goal_width + c.post_radius;
        let post = |x: f64, y: f64| Pole { pos: Vec2::new(x, y), radius: c.post_radius };
        let mut poles = Vec::new();
        if c.corner_poles {
            for (x, y) in [(-hl, -hw), (-hl, hw), (hl, -hw), (hl, hw)] {
                poles.push(Pole { pos: Vec2::new(x, y), radius: c.pole_radius });
            }
        }
        let corner_count = poles.len();
        let yellow = |end: End| if end == c.yellow_goal { GoalColour::Yellow } else { GoalColour::Blue };
        let mut landmarks = Vec::new();
        if c.landmark_poles {
            let y = hw + c.landmark_pole_offset;
            // Seen from the field, the pole at −y has the +x goal on its left, the one at +y the −x goal.
            for (y, left) in [(-y, End::PositiveX), (y, End::NegativeX)] {
                let pole = Pole { pos: Vec2::new(0.0, y), radius: c.landmark_pole_radius };
                landmarks.push(LandmarkPole { pole, outer: yellow(left), segment: c.landmark_pole_segment });
            }
        }
        poles.extend(landmarks.iter().map(|l| l.pole));
        poles.extend(c.obstacles.iter().map(|&[x, y]| Pole { pos: Vec2::new(x, y), radius: c.pole_radius }));
        Field {
            half_length: hl,
            half_width: hw,
            border: c.border,
            half_goal_width: 0.5 * c.goal_width,
            goal_depth: c.goal_depth,
            goal_height: c.goal_height,
            goal_wall_height: c.goal_wall_height,
            yellow_end: c.yellow_goal,
            line_width: c.line_width,
            mark_size: c.mark_size,
            // The −x goal's defender faces +x, so its left post is at +y; the +x one's at −y.
            posts: [post(-hl, py), post(-hl, -py), post(hl, -py), post(hl, py)],
            poles,
            landmarks,
            corner_count,
            penalty_marks: [
                Vec2::new(-hl + c.penalty_mark_distance, 0.0),
                Vec2::new(hl - c.penalty_mark_distance, 0.0),
            ],
            centre_circle_radius: 0.5 * c.centre_circle_diameter,
        }
    }

    /// The corner poles (none, or −x−y, −x+y, +x−y, +x+y).
    pub fn corner_poles(&self) -> &[Pole] {
        &self.poles[..self.corner_count]
    }

    /// The obstacle poles (`field.obstacles`).
    pub fn obstacle_poles(&self) -> &[Pole] {
        &self.poles[self.corner_count + self.landmarks.len()..]
    }

    /// The colour of the goal at `end`.
    pub fn goal_colour(&self, end: End) -> GoalColour {
        if end == self.yellow_end { GoalColour::Yellow } else { GoalColour::Blue }
    }

    /// The centre of the goal at `end`.
    pub fn goal_centre(&self, end: End) -> Vec2 {
        Vec2::new(end.sign() * self.half_length, 0.0)
    }

    /// The posts of the goal at `end`, (left, right) as seen by its defender.
    pub fn goal_posts(&self, end: End) -> [Pole; 2] {
        match end {
            End::NegativeX => [self.posts[0], self.posts[1]],
            End::PositiveX => [self.posts[2], self.posts[3]],
        }
    }

    /// The penalty mark in front of the goal at `end`.
    pub fn penalty_mark(&self, end: End) -> Vec2 {
        match end {
            End::NegativeX => self.penalty_marks[0],
            End::PositiveX => self.penalty_marks[1],
        }
    }

    /// Classifies a ball of radius `r` at `p`.
    pub fn crossing(&self, p: Vec2, r: f64) -> Crossing {
        let beyond_x = p.x.abs() > self.half_length + r;
        if beyond_x {
            let end = if p.x < 0.0 { End::NegativeX } else { End::PositiveX };
            let in_goal = p.y.abs() < self.half_goal_width && p.x.abs() <= self.half_length + self.goal_depth;
            return if in_goal { Crossing::Goal(end) } else { Crossing::GoalLine(end) };
        }
        if p.y.abs() > self.half_width + r { Crossing::TouchLine } else { Crossing::InPlay }
    }

    /// True if `p` lies inside the lines extended by `margin`.
    pub fn inside(&self, p: Vec2, margin: f64) -> bool {
        p.x.abs() <= self.half_length + margin && p.y.abs() <= self.half_width + margin
    }
}
