//! nbh-localize: self-localization after the paper's section 4.3 (docs/localization.md).
//!
//! Per update, the landmarks seen (identity, egocentric distance and bearing, confidence) give
//! one pose hypothesis per pair of distinct landmarks ([`triangulate`]); a weighted mean-shift in
//! (x, y, θ) finds the dominant mode and leaves out the hypotheses of a misread landmark, and the
//! mode's hypotheses fuse into one pose measurement with a covariance ([`meanshift`]). A Kalman
//! filter over the pose ([`filter::Localizer`]) moves the estimate by odometry, corrects it with
//! that measurement (or, with fewer than two landmarks, with each landmark's range and bearing),
//! re-initialises from the triangulation when measurements disagree with it consistently (the
//! robot was carried elsewhere), and loses confidence on falls and while it sees nothing.
//!
//! - [`map`]: the landmarks by identity; [`observe`]: observations, the measurement noise model,
//!   observations from the vision pipeline's fused percepts.
//! - [`triangulate`], [`meanshift`], [`filter`]: the three steps above.
//!
//! Guarantees: no dependency on the simulator (the robot process links this crate); no
//! allocation per update (fixed-capacity buffers inside the [`filter::Localizer`]); pure
//! arithmetic in a fixed order, so results are deterministic.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod filter;
pub mod map;
pub mod meanshift;
pub mod observe;
pub mod triangulate;

pub use filter::{Estimate, Localizer, Outcome, Params};

/// `a − b` for headings in [−π, π] (as every stored heading is), in [−π, π]: one comparison
/// instead of `wrap_angle`'s remainder, in the loops that compare many headings.
pub(crate) fn heading_difference(a: f64, b: f64) -> f64 {
    let d = a - b;
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else if d < -std::f64::consts::PI {
        d + std::f64::consts::TAU
    } else {
        d
    }
}
pub use map::{GoalColour, Landmark, MAX_LANDMARKS, Map, MapError, PostSide};
pub use observe::{MAX_OBSERVATIONS, Noise, Observation, Observations};
