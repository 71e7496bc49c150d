//! The landmark map: every landmark the robot can recognise, by identity, at its field position.
//!
//! Identities are what vision can tell apart: goals and landmark poles are colour-coded, so the
//! field is asymmetric and a landmark's identity never leaves the side ambiguous. Goal posts are
//! named left and right as seen by the goal's defender looking at the field (the simulator's
//! convention); poles by their outer colour and a number among poles of the same colours.
//!
//! Guarantees: [`Map::new`] refuses duplicate identities, non-finite positions and more than
//! [`MAX_LANDMARKS`] landmarks with a [`MapError`] that says which; a map lives in place (no
//! heap) and [`Map::position`] is a linear scan of at most [`MAX_LANDMARKS`] entries.

use std::fmt;

use nbh_runtime::Vec2;
pub use nbh_vision::detect::GoalColour;

/// Most landmarks a map holds (goal centres, posts, marks and poles of the fields in use: 13 on
/// today's field with corner poles, 11 on the paper's 6 × 4 m field).
pub const MAX_LANDMARKS: usize = 16;

/// A goal post's side, as seen by the goal's defender looking at the field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PostSide {
    Left,
    Right,
}

/// One recognisable landmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Landmark {
    /// The centre of a goal's mouth, on its goal line.
    GoalCentre(GoalColour),
    Post(GoalColour, PostSide),
    /// A landmark pole with outer segments of colour `outer`; `index` tells poles of the same
    /// colours apart (0 when there is one).
    Pole {
        outer: GoalColour,
        index: u8,
    },
    /// The penalty mark in front of the goal of this colour.
    PenaltyMark(GoalColour),
    #[default]
    CentreMark,
}

impl Landmark {
    /// A pole's outer colour (`None` for the other landmarks).
    pub fn pole_colour(self) -> Option<GoalColour> {
        match self {
            Landmark::Pole { outer, .. } => Some(outer),
            _ => None,
        }
    }
}

impl fmt::Display for Landmark {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Landmark::GoalCentre(c) => write!(f, "the {} goal's centre", c.name()),
            Landmark::Post(c, side) => write!(f, "the {} goal's {side:?} post", c.name()),
            Landmark::Pole { outer, index } => write!(f, "landmark pole {index} with {} outer segments", outer.name()),
            Landmark::PenaltyMark(c) => write!(f, "the penalty mark before the {} goal", c.name()),
            Landmark::CentreMark => f.write_str("the centre mark"),
        }
    }
}

/// Why a map cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MapError {
    /// The same identity twice (the second entry's index).
    Duplicate {
        landmark: Landmark,
        index: usize,
    },
    NotFinite {
        landmark: Landmark,
        index: usize,
    },
    TooMany {
        count: usize,
    },
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MapError::Duplicate { landmark, index } => {
                write!(f, "landmark map entry {index}: {landmark} is listed twice; give each landmark one position")
            }
            MapError::NotFinite { landmark, index } => {
                write!(
                    f,
                    "landmark map entry {index}: {landmark} has a non-finite position; give it field coordinates in m"
                )
            }
            MapError::TooMany { count } => {
                write!(f, "the landmark map has {count} landmarks; at most {MAX_LANDMARKS} are supported")
            }
        }
    }
}

impl std::error::Error for MapError {}

/// The known landmarks, field frame (x along the touch lines, y to the left, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Map {
    entries: [(Landmark, Vec2); MAX_LANDMARKS],
    len: usize,
}

impl Default for Map {
    /// The empty map (nothing can be localised against it).
    fn default() -> Self {
        Map { entries: [(Landmark::CentreMark, Vec2::zeros()); MAX_LANDMARKS], len: 0 }
    }
}

impl Map {
    /// The map of these landmarks and positions (see the module doc for what is refused).
    pub fn new(landmarks: &[(Landmark, Vec2)]) -> Result<Map, MapError> {
        if landmarks.len() > MAX_LANDMARKS {
            return Err(MapError::TooMany { count: landmarks.len() });
        }
        let mut map = Map::default();
        for (index, &(landmark, pos)) in landmarks.iter().enumerate() {
            if !(pos.x.is_finite() && pos.y.is_finite()) {
                return Err(MapError::NotFinite { landmark, index });
            }
            if map.position(landmark).is_some() {
                return Err(MapError::Duplicate { landmark, index });
            }
            map.entries[map.len] = (landmark, pos);
            map.len += 1;
        }
        Ok(map)
    }

    /// Where `landmark` stands, if the map has it.
    pub fn position(&self, landmark: Landmark) -> Option<Vec2> {
        self.entries().iter().find(|(l, _)| *l == landmark).map(|&(_, p)| p)
    }

    pub fn entries(&self) -> &[(Landmark, Vec2)] {
        &self.entries[..self.len]
    }

    /// The only pole with outer colour `outer`, if there is exactly one (how a pole seen by
    /// vision, which knows only the colours, is named).
    pub fn single_pole(&self, outer: GoalColour) -> Option<Landmark> {
        let mut poles = self.entries().iter().filter(|(l, _)| l.pole_colour() == Some(outer));
        match (poles.next(), poles.next()) {
            (Some(&(l, _)), None) => Some(l),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_map_refuses_duplicates_non_finite_positions_and_overflow() {
        let post = Landmark::Post(GoalColour::Yellow, PostSide::Left);
        let err = Map::new(&[(post, Vec2::new(-4.5, 1.35)), (post, Vec2::new(1.0, 0.0))]).unwrap_err();
        assert_eq!(err, MapError::Duplicate { landmark: post, index: 1 });
        assert!(err.to_string().contains("the yellow goal's Left post is listed twice"), "{err}");
        let err = Map::new(&[(Landmark::CentreMark, Vec2::new(f64::NAN, 0.0))]).unwrap_err();
        assert_eq!(err, MapError::NotFinite { landmark: Landmark::CentreMark, index: 0 });
        let many: Vec<(Landmark, Vec2)> = (0..17u8)
            .map(|index| (Landmark::Pole { outer: GoalColour::Blue, index }, Vec2::new(f64::from(index), 0.0)))
            .collect();
        assert_eq!(Map::new(&many).unwrap_err(), MapError::TooMany { count: 17 });
    }

    #[test]
    fn landmarks_are_found_by_identity_and_single_poles_by_colour() {
        let yellow = Landmark::Pole { outer: GoalColour::Yellow, index: 0 };
        let blue = |index| Landmark::Pole { outer: GoalColour::Blue, index };
        let map = Map::new(&[
            (yellow, Vec2::new(0.0, 2.4)),
            (blue(0), Vec2::new(0.0, -2.4)),
            (blue(1), Vec2::new(1.0, -2.4)),
        ])
        .unwrap();
        assert_eq!(map.position(blue(1)), Some(Vec2::new(1.0, -2.4)));
        assert_eq!(map.position(Landmark::CentreMark), None);
        assert_eq!(map.single_pole(GoalColour::Yellow), Some(yellow));
        assert_eq!(map.single_pole(GoalColour::Blue), None, "two blue poles: the colours do not say which");
    }
}
