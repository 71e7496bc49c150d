//! The value types of `.nbh` programs as Rust types, shared by generated code, the runtime and the
//! native parts in `nbh-hal`.
//!
//! | `.nbh` | Rust |
//! |---|---|
//! | `bool` | `bool` |
//! | `int` | `i64` |
//! | `real` | `f64` |
//! | `vec2` | [`Vec2`] (`nalgebra::Vector2<f64>`) |
//! | `vec3` | [`Vec3`] (`nalgebra::Vector3<f64>`) |
//! | `pose2` | [`Pose2`] |

use serde::{Deserialize, Serialize};

/// A 2D vector (`vec2` in `.nbh`).
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 3D vector (`vec3` in `.nbh`), e.g. the gait target (vx, vy, vθ).
pub type Vec3 = nalgebra::Vector3<f64>;

/// A planar pose (`pose2` in `.nbh`): position in metres and heading in radians.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose2 {
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    pub fn from_position(position: Vec2, theta: f64) -> Self {
        Self { x: position.x, y: position.y, theta }
    }

    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}
