//! The fixed-step runtime of nbh: what generated layer code calls, and the drivers around it.

pub mod value;

pub use value::{Pose2, Vec2, Vec3};
