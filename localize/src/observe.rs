//! Landmark observations: identity, egocentric distance and bearing, confidence; the noise model
//! the localization assumes for them; and the observations in the vision pipeline's fused
//! percepts.
//!
//! Guarantees: [`Observation::from_robot_frame`] turns a robot-frame position (x forward, y
//! left) into distance and bearing and refuses non-finite or zero-confidence ones; an
//! [`Observations`] list holds [`MAX_OBSERVATIONS`] in place and counts what did not fit.

use nbh_runtime::Vec2;
use nbh_vision::bounded::Bounded;
use nbh_vision::fusion::{Observation as Seen, Percepts};

use crate::map::{GoalColour, Landmark, Map, PostSide};

/// Most observations one update takes (every landmark of a map, each seen once).
pub const MAX_OBSERVATIONS: usize = crate::map::MAX_LANDMARKS;

/// One landmark seen by the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observation {
    pub landmark: Landmark,
    /// From the origin of the robot frame (on the ground between the feet), m.
    pub distance: f64,
    /// Direction, rad, counter-clockwise from the robot's forward axis.
    pub bearing: f64,
    /// In (0, 1]: how sure vision is of the landmark (a weight, not a variance).
    pub conf: f64,
}

impl Observation {
    /// The observation of `landmark` seen at `pos` (robot frame) with confidence `conf`; `None`
    /// when not seen (`conf` ≤ 0) or not finite.
    pub fn from_robot_frame(landmark: Landmark, pos: Vec2, conf: f64) -> Option<Observation> {
        let usable = conf > 0.0 && conf.is_finite() && pos.x.is_finite() && pos.y.is_finite();
        usable.then(|| Observation { landmark, distance: pos.norm(), bearing: pos.y.atan2(pos.x), conf: conf.min(1.0) })
    }

    /// The landmark's position in the robot frame.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.distance * self.bearing.cos(), self.distance * self.bearing.sin())
    }
}

/// The observations of one update.
pub type Observations = Bounded<Observation, MAX_OBSERVATIONS>;

/// The measurement noise the localization assumes: range σ = `range_base` + `range_per_m` ·
/// distance, bearing σ = `bearing`. The defaults are a little above the simulator's camera model
/// (σ 0.02 m + 5 %, 0.02 rad; docs/sim.md) and the vision pipeline's golden tests (≤ 0.06 m +
/// 4 %), so that neither source is trusted more than it deserves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    pub range_base: f64,
    pub range_per_m: f64,
    /// rad.
    pub bearing: f64,
}

impl Default for Noise {
    fn default() -> Self {
        Noise { range_base: 0.03, range_per_m: 0.05, bearing: 0.03 }
    }
}

impl Noise {
    /// Range σ at `distance`, m.
    pub fn range_sigma(&self, distance: f64) -> f64 {
        self.range_base + self.range_per_m * distance
    }
}

/// The landmarks of the vision pipeline's fused percepts (`nbh_vision::fusion::fuse_cameras`),
/// named for `map`, into `out` (cleared first).
///
/// Goals are named by colour. Vision names posts by the robot's left and right; a robot on the
/// field sees a goal from its mouth, facing the goal's defender, so the robot's left post is the
/// defender's right one. A pole is named when the map has exactly one pole of its colours.
/// Spots (penalty and centre marks look alike) and line points carry no identity and are left
/// out: naming them needs data association against the estimate, which this crate does not do.
pub fn vision_observations(percepts: &Percepts, map: &Map, out: &mut Observations) {
    out.clear();
    let mut push = |landmark: Landmark, seen: Option<Seen>| {
        if let Some(o) = seen.filter(|_| map.position(landmark).is_some())
            && let Some(o) = Observation::from_robot_frame(landmark, o.pos, o.conf)
        {
            out.push(o);
        }
    };
    for colour in [GoalColour::Yellow, GoalColour::Blue] {
        let Some(goal) = percepts.goals[colour as usize] else { continue };
        push(Landmark::Post(colour, PostSide::Right), goal.left);
        push(Landmark::Post(colour, PostSide::Left), goal.right);
        push(Landmark::GoalCentre(colour), goal.centre.map(|pos| Seen { pos, conf: goal.conf }));
    }
    for colour in [GoalColour::Yellow, GoalColour::Blue] {
        let (poles, name) = (&percepts.poles[colour as usize], map.single_pole(colour));
        // Two poles of one colour order in one frame: the colours cannot say which is which.
        if let (Some(name), [pole]) = (name, poles.as_slice()) {
            push(name, Some(*pole));
        }
    }
}

#[cfg(test)]
mod tests {
    use nbh_vision::fusion::GoalPercept;

    use super::*;

    #[test]
    fn a_robot_frame_position_becomes_distance_and_bearing() {
        let o = Observation::from_robot_frame(Landmark::CentreMark, Vec2::new(0.0, 2.0), 0.7).unwrap();
        assert!((o.distance - 2.0).abs() < 1e-15 && (o.bearing - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((o.position() - Vec2::new(0.0, 2.0)).norm() < 1e-15);
        assert_eq!(Observation::from_robot_frame(Landmark::CentreMark, Vec2::new(1.0, 0.0), 0.0), None);
        assert_eq!(Observation::from_robot_frame(Landmark::CentreMark, Vec2::new(f64::NAN, 0.0), 1.0), None);
    }

    #[test]
    fn vision_posts_swap_sides_and_single_poles_are_named() {
        let yellow_pole = Landmark::Pole { outer: GoalColour::Yellow, index: 0 };
        let map = Map::new(&[
            (Landmark::Post(GoalColour::Blue, PostSide::Left), Vec2::new(3.0, -0.75)),
            (Landmark::Post(GoalColour::Blue, PostSide::Right), Vec2::new(3.0, 0.75)),
            (yellow_pole, Vec2::new(0.0, 2.4)),
        ])
        .unwrap();
        let mut p = Percepts::default();
        let seen = |x, y| Some(Seen { pos: Vec2::new(x, y), conf: 0.9 });
        // Facing the blue goal from the centre: its left post as the robot sees it is at +y.
        p.goals[GoalColour::Blue as usize] =
            Some(GoalPercept { left: seen(3.0, 0.75), right: seen(3.0, -0.75), conf: 0.9, ..GoalPercept::default() });
        p.poles[GoalColour::Yellow as usize].push(Seen { pos: Vec2::new(0.0, 2.4), conf: 0.8 });
        let mut out = Observations::default();
        vision_observations(&p, &map, &mut out);
        let names: Vec<Landmark> = out.iter().map(|o| o.landmark).collect();
        assert_eq!(
            names,
            [
                Landmark::Post(GoalColour::Blue, PostSide::Right),
                Landmark::Post(GoalColour::Blue, PostSide::Left),
                yellow_pole
            ]
        );
        assert!(out.as_slice()[0].bearing > 0.0, "the defender's right post is on the robot's left");
    }
}
