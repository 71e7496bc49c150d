//! Self-localization of a simulated robot: the landmark map of the simulator's field, the
//! percepts of its cameras as landmark observations, the odometry of its gait, and the
//! localizer of `nbh-localize` (docs/localization.md). The one source of the `localization` port
//! for every team.
//!
//! - **Map** ([`field_landmarks`]): goal centres, posts, penalty and centre marks, corner poles
//!   when the field has them, and any landmark poles given (the paper's field has two on the
//!   ends of the centre line). The goal at −x is yellow, the one at +x blue (the colours vision
//!   tells them apart by; the simulator's percepts name them own and opponent instead, and the
//!   team's side says which is which).
//! - **Odometry**: [`World::odometry`], the increments the robot's own gait engine measured, not
//!   the true pose (the world moves the robot by them with slip noise, and pushes and placements
//!   move it without them). A robot on a real field has exactly this.
//! - **Resets**: the pose is forgotten when the team changes sides (half time: the robots are
//!   placed by hand) and when the robot comes back from a penalty, as a robot knows from the
//!   GameController; a fall (the robot's own fall detection: it is no longer upright) adds
//!   uncertainty. Any other placement (a referee moving a robot at set, a test teleporting it) is
//!   the localizer's kidnap recovery to find.
//! - **Output**: the estimate in the team's frame (own goal at −x); confidence 0 before the
//!   first estimate.
//!
//! Guarantees: deterministic; no allocation per update; the world is only read.

use nbh_hal::body::odometry::{compose, inverse};
use nbh_localize::{GoalColour, Landmark, Localizer, MAX_LANDMARKS, Map, Observation, Observations, Params, PostSide};
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::robot::Localization;
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::field::{End, Field, GoalColour as SimGoalColour};
use nbh_sim::{Percept, Percepts, World};
use nbh_vision::bounded::Bounded;

/// The landmarks of a field, by identity.
pub type Landmarks = Bounded<(Landmark, Vec2), MAX_LANDMARKS>;

/// The colour of the goal at `end` of `field` (`field.yellow_goal`: the goals stay where they
/// are when the teams switch sides).
pub fn goal_colour(field: &Field, end: End) -> GoalColour {
    match field.goal_colour(end) {
        SimGoalColour::Yellow => GoalColour::Yellow,
        SimGoalColour::Blue => GoalColour::Blue,
    }
}

/// The identities of `field`'s poles in the percepts' order: the corner poles (field order
/// −x−y, −x+y, +x−y, +x+y; outer colour of the goal at their end) and the landmark poles (−y,
/// then +y; their own colour order). A pole is numbered after the poles of the same outer
/// colour before it, so the two corner poles at the yellow end are yellow 0 and 1, and a
/// landmark pole with yellow outer segments on a field with corner poles is yellow 2.
pub fn pole_identities(field: &Field) -> ([Option<Landmark>; 4], [Option<Landmark>; 2]) {
    let mut counts = [0u8; 2];
    let mut next = |outer: GoalColour| {
        let n = &mut counts[outer as usize];
        *n += 1;
        Landmark::Pole { outer, index: *n - 1 }
    };
    let mut corners = [None; 4];
    for (k, pole) in field.corner_poles().iter().enumerate().take(4) {
        let end = if pole.pos.x < 0.0 { End::NegativeX } else { End::PositiveX };
        corners[k] = Some(next(goal_colour(field, end)));
    }
    let mut landmark_poles = [None; 2];
    for (k, pole) in field.landmarks.iter().enumerate().take(2) {
        let outer = match pole.outer {
            SimGoalColour::Yellow => GoalColour::Yellow,
            SimGoalColour::Blue => GoalColour::Blue,
        };
        landmark_poles[k] = Some(next(outer));
    }
    (corners, landmark_poles)
}

/// The landmarks of `field`: goals, posts, marks, its corner poles and its landmark poles
/// (identities from [`pole_identities`]).
pub fn field_landmarks(field: &Field) -> Landmarks {
    let mut out = Landmarks::default();
    for end in [End::NegativeX, End::PositiveX] {
        let colour = goal_colour(field, end);
        let [left, right] = field.goal_posts(end);
        out.push((Landmark::GoalCentre(colour), field.goal_centre(end)));
        out.push((Landmark::Post(colour, PostSide::Left), left.pos));
        out.push((Landmark::Post(colour, PostSide::Right), right.pos));
        out.push((Landmark::PenaltyMark(colour), field.penalty_mark(end)));
    }
    out.push((Landmark::CentreMark, Vec2::zeros()));
    let (corners, landmark_poles) = pole_identities(field);
    for (id, pole) in corners.iter().zip(field.corner_poles()) {
        if let Some(id) = *id {
            out.push((id, pole.pos));
        }
    }
    for (id, pole) in landmark_poles.iter().zip(&field.landmarks) {
        if let Some(id) = *id {
            out.push((id, pole.pole.pos));
        }
    }
    out
}

/// The landmarks among the simulator's `percepts` of a robot whose team defends `own` on
/// `field`.
pub fn observations(percepts: &Percepts, field: &Field, own: End, out: &mut Observations) {
    out.clear();
    let mut push = |landmark: Landmark, p: Percept| {
        if let Some(o) = Observation::from_robot_frame(landmark, p.pos, p.conf) {
            out.push(o);
        }
    };
    let (ours, theirs) = (goal_colour(field, own), goal_colour(field, own.other()));
    push(Landmark::GoalCentre(ours), percepts.own_goal);
    push(Landmark::GoalCentre(theirs), percepts.opponent_goal);
    let posts = [(ours, PostSide::Left), (ours, PostSide::Right), (theirs, PostSide::Left), (theirs, PostSide::Right)];
    for (&(colour, side), &p) in posts.iter().zip(&percepts.goalposts) {
        push(Landmark::Post(colour, side), p);
    }
    let marks = [Landmark::PenaltyMark(ours), Landmark::CentreMark, Landmark::PenaltyMark(theirs)];
    for (&mark, &p) in marks.iter().zip(&percepts.markers) {
        push(mark, p);
    }
    let (corners, landmark_poles) = pole_identities(field);
    for (id, &p) in
        corners.iter().zip(&percepts.corner_poles).chain(landmark_poles.iter().zip(&percepts.landmark_poles))
    {
        if let Some(id) = *id {
            push(id, p);
        }
    }
}

/// The pose `p` (field frame) in the frame of a team that attacks towards `sign` · x.
fn team_frame(p: Pose2, sign: f64) -> Pose2 {
    let turn = if sign < 0.0 { std::f64::consts::PI } else { 0.0 };
    Pose2::new(sign * p.x, sign * p.y, wrap_angle(p.theta + turn))
}

/// One robot's self-localization in the simulator (see the module doc).
pub struct SelfLocalization {
    localizer: Localizer,
    map: Map,
    /// The field the percepts are named on (goal colours, pole identities).
    field: Field,
    observations: Observations,
    /// The world's odometry read-out and tick at the last update.
    last: Option<(Pose2, u64)>,
    /// Whether the team defended −x at the last update.
    defended_negative_x: Option<bool>,
    was_upright: bool,
    was_removed: bool,
    newest: Localization,
}

impl SelfLocalization {
    /// The localization of a robot in `world` (its field's map, default parameters).
    pub fn new(world: &World) -> SelfLocalization {
        SelfLocalization::on_field(world.field())
    }

    /// The localization of a robot on `field`, for a robot that is not in a simulator's world
    /// (the robot process).
    pub fn on_field(field: &Field) -> SelfLocalization {
        let landmarks = field_landmarks(field);
        // Unique identities, at most `MAX_LANDMARKS`, finite positions of a validated
        // configuration: the map cannot be refused; were it ever, the robot stays unlocalised.
        let map = Map::new(landmarks.as_slice()).unwrap_or_default();
        SelfLocalization {
            localizer: Localizer::new(Params::default()),
            map,
            field: field.clone(),
            observations: Observations::default(),
            last: None,
            defended_negative_x: None,
            was_upright: true,
            was_removed: false,
            newest: Localization::default(),
        }
    }

    /// The map this robot localises against.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// The newest estimate (what [`SelfLocalization::update`] last returned).
    pub fn newest(&self) -> Localization {
        self.newest
    }

    /// One update of robot `robot` with the camera frame `percepts` (`None`: no frame this time);
    /// the estimate in the team's frame.
    pub fn update(&mut self, world: &World, robot: usize, percepts: Option<&Percepts>) -> Localization {
        let Some(state) = world.robot(robot) else { return Localization::default() };
        let body = BodyState {
            tick: world.tick(),
            dt: world.config().dt,
            odometry: world.odometry(robot).unwrap_or_default(),
            defends_negative_x: world.defends_negative_x(state.team),
            removed: !state.activity.on_field(),
            upright: state.activity.upright(),
        };
        self.update_body(&body, percepts)
    }

    /// One update from what a robot knows of itself (`body`) and the camera frame `percepts`
    /// (`None`: no frame this time); the estimate in the team's frame. The one update of the
    /// simulator's robots and of the robot process.
    pub fn update_body(&mut self, body: &BodyState, percepts: Option<&Percepts>) -> Localization {
        let negative_x = body.defends_negative_x;
        let side_changed = self.defended_negative_x.is_some_and(|before| before != negative_x);
        if side_changed || (self.was_removed && !body.removed) {
            self.localizer.reset();
        }
        if self.was_upright && !body.upright {
            self.localizer.fell();
        }
        (self.defended_negative_x, self.was_upright, self.was_removed) = (Some(negative_x), body.upright, body.removed);

        if let Some((before, at)) = self.last {
            let dt = body.tick.saturating_sub(at) as f64 * body.dt;
            self.localizer.predict(compose(inverse(before), body.odometry), dt);
        }
        self.last = Some((body.odometry, body.tick));
        if let Some(percepts) = percepts {
            observations(percepts, &self.field, End::defended(negative_x), &mut self.observations);
            self.localizer.update(&self.map, self.observations.as_slice());
        }
        let attack_sign = if negative_x { 1.0 } else { -1.0 };
        self.newest = match self.localizer.estimate() {
            Some(e) => Localization { pose: team_frame(e.pose, attack_sign), conf: e.conf },
            None => Localization::default(),
        };
        self.newest
    }
}

/// What a robot knows of itself at one update: its logical time, its gait's odometry, its side
/// (from the GameController) and whether it is off the field or down.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyState {
    pub tick: u64,
    /// Base period, s.
    pub dt: f64,
    /// The gait engine's odometry read-out (the pose it integrated, from an arbitrary origin).
    pub odometry: Pose2,
    /// The robot's team defends the goal at −x.
    pub defends_negative_x: bool,
    /// Taken off the field (penalized).
    pub removed: bool,
    /// Standing (not falling, down or getting up).
    pub upright: bool,
}

#[cfg(test)]
mod tests {
    use nbh_sim::SimConfig;

    use super::*;

    #[test]
    fn the_papers_field_has_eleven_landmarks_and_the_hl_field_thirteen() {
        // The paper's field: no corner poles, a pole of each colour order on the centre line.
        let paper = Field::new(&SimConfig::kid_size().field);
        let landmarks = field_landmarks(&paper);
        assert_eq!(landmarks.len(), 11);
        let map = Map::new(landmarks.as_slice()).unwrap();
        let (corners, poles) = pole_identities(&paper);
        assert_eq!(corners, [None; 4]);
        for (id, pole) in poles.iter().zip(&paper.landmarks) {
            assert_eq!(map.position(id.unwrap()), Some(pole.pole.pos));
        }
        assert_eq!(map.single_pole(GoalColour::Yellow), Some(Landmark::Pole { outer: GoalColour::Yellow, index: 0 }));
        assert_eq!(map.single_pole(GoalColour::Blue), Some(Landmark::Pole { outer: GoalColour::Blue, index: 0 }));

        let hl = Field::new(&SimConfig::hl9x6().field);
        let landmarks = field_landmarks(&hl);
        assert_eq!(landmarks.len(), 13);
        let map = Map::new(landmarks.as_slice()).unwrap();
        let blue = goal_colour(&hl, End::PositiveX);
        assert_eq!(map.position(Landmark::Post(blue, PostSide::Left)), Some(Vec2::new(4.5, -1.35)));
        assert_eq!(
            map.position(Landmark::Pole { outer: goal_colour(&hl, End::NegativeX), index: 1 }),
            Some(Vec2::new(-4.5, 3.0))
        );
    }

    #[test]
    fn percepts_are_named_by_the_colour_of_the_goal_the_team_defends() {
        let mut p = Percepts { own_goal: Percept { pos: Vec2::new(-1.0, 0.0), conf: 0.9 }, ..Percepts::default() };
        p.goalposts[2] = Percept { pos: Vec2::new(3.0, 1.0), conf: 0.8 };
        p.corner_poles[3] = Percept { pos: Vec2::new(2.0, 2.0), conf: 0.7 };
        p.landmark_poles[1] = Percept { pos: Vec2::new(1.0, 2.0), conf: 0.6 };
        let mut out = Observations::default();
        let hl = Field::new(&SimConfig::hl9x6().field);
        observations(&p, &hl, End::PositiveX, &mut out);
        let names: Vec<Landmark> = out.iter().map(|o| o.landmark).collect();
        assert_eq!(
            names,
            [
                Landmark::GoalCentre(GoalColour::Blue),
                Landmark::Post(GoalColour::Yellow, PostSide::Left),
                Landmark::Pole { outer: GoalColour::Blue, index: 1 },
            ]
        );
        assert!((out.as_slice()[0].bearing.abs() - std::f64::consts::PI).abs() < 1e-12);
        // The paper's field has no corner poles and names its landmark poles.
        let paper = Field::new(&SimConfig::kid_size().field);
        observations(&p, &paper, End::PositiveX, &mut out);
        let last = out.iter().last().map(|o| o.landmark);
        assert_eq!(last, pole_identities(&paper).1[1]);
        assert_eq!(out.iter().count(), 3);
    }

    #[test]
    fn the_team_frame_turns_the_field_for_a_team_that_attacks_minus_x() {
        let p = team_frame(Pose2::new(1.0, -2.0, 0.5), -1.0);
        assert!((p.x + 1.0).abs() < 1e-15 && (p.y - 2.0).abs() < 1e-15);
        assert!((p.theta - wrap_angle(0.5 + std::f64::consts::PI)).abs() < 1e-15);
        assert_eq!(team_frame(Pose2::new(1.0, -2.0, 0.5), 1.0), Pose2::new(1.0, -2.0, 0.5));
    }
}
