//! Body-level skills (issue 5; paper, sections 4.1 and 6): the native components that `.nbh`
//! body-part behaviors declare as `extern` and call at the base rate (83.3 Hz).
//!
//! - [`joints`]: the joint table (ordering and names) shared with the behaviors and the bus.
//! - [`types`]: the `Copy` value types crossing the `.nbh` boundary.
//! - [`model`]: robot models loaded from TOML (`hal/config/*.toml`), servo mapping.
//! - [`attitude`], [`health`]: proprioception: tilt, falls, posture; temperature and voltage.
//! - [`kinematics`]: the kinematic interface for legs and arms, both directions.
//! - [`gait`], [`odometry`]: the omnidirectional gait and its motion model.
//! - [`motions`]: kick, get-up, goalie motions, relaxing before impact.
//!
//! Conventions everywhere: x forward, y left, z up; angles in radians, lengths in metres.

pub mod attitude;
pub mod error;
pub mod gait;
pub mod health;
pub mod joints;
pub mod kinematics;
pub mod model;
pub mod motions;
pub mod odometry;
pub mod types;

pub use attitude::{Attitude, AttitudeEstimator, AttitudeParams};
pub use error::ModelError;
pub use gait::{GaitEngine, GaitOutput, GaitParams};
pub use health::{Health, HealthLevel, HealthLimits, HealthMonitor};
pub use joints::{Joint, JointVector};
pub use kinematics::Kinematics;
pub use model::{BodyGeometry, JointDrive, JointLimit, RobotKind, RobotModel, Segments, ServoBinding, ServoGoal};
pub use motions::{GetupMotion, GoalieMotion, GoalieMotions, KickMotion, MotionOutput, RelaxMotion};
pub use odometry::Odometry;
pub use types::{ArmJoints, ArmPose, BodyJoints, BodyPose, LegJoints, LegPose, Posture, Side, TrunkJoints};
