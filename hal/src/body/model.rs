//! The robot model: segment lengths, joint limits, the joint-to-servo mapping (ids, master–slave
//! pairs, gear ratios, offsets and mounting signs), health thresholds and gait parameters, loaded
//! with serde from a TOML file.
//!
//! Guarantees: a [`RobotModel`] that exists is complete and consistent: every leg and arm joint and
//! the trunk yaw and pitch joints are present, limits are finite with `min < max`, every servo id
//! is unique and in 0..=252, every sign is ±1, every ratio positive, and every joint's servo range
//! fits the servo. Anything else is a [`ModelError`] naming the field. The shipped models
//! (`hal/config/kidsize.toml`, `hal/config/teensize.toml`) are compiled in as [`RobotKind`].

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::Deserialize;

use super::error::ModelError;
use super::gait::GaitParams;
use super::health::HealthLimits;
use super::joints::{Joint, JointVector};

/// The shipped robot models.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RobotKind {
    /// NimbRo 2007 KidSize (60 cm, 20 joints, one servo per joint).
    #[default]
    KidSize,
    /// NimbRo 2007 TeenSize Robotina (122 cm, 21 joints, 33 servos in master–slave pairs).
    TeenSize,
}

const KIDSIZE_TOML: &str = include_str!("../../config/kidsize.toml");
const TEENSIZE_TOML: &str = include_str!("../../config/teensize.toml");

impl RobotKind {
    /// The model file's text as shipped.
    pub fn source_text(self) -> &'static str {
        match self {
            RobotKind::KidSize => KIDSIZE_TOML,
            RobotKind::TeenSize => TEENSIZE_TOML,
        }
    }

    /// The parsed shipped model (parsed once per process, then shared).
    pub fn model(self) -> &'static RobotModel {
        static KID: OnceLock<RobotModel> = OnceLock::new();
        static TEEN: OnceLock<RobotModel> = OnceLock::new();
        let (cell, name) = match self {
            RobotKind::KidSize => (&KID, "built-in hal/config/kidsize.toml"),
            RobotKind::TeenSize => (&TEEN, "built-in hal/config/teensize.toml"),
        };
        // The shipped files are checked by the unit tests of this module; failing here would mean
        // the crate was built from a broken checkout, which is not a runtime input.
        cell.get_or_init(|| match RobotModel::from_toml_str(self.source_text(), name) {
            Ok(model) => model,
            Err(e) => panic!("{e}"),
        })
    }
}

/// Segment lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segments {
    /// Hip to knee.
    pub thigh: f64,
    /// Knee to ankle.
    pub shank: f64,
    /// Lateral distance between the two hip joints.
    pub hip_width: f64,
    /// Ankle joint above the sole.
    pub foot_height: f64,
    /// Shoulder to elbow.
    pub upper_arm: f64,
    /// Elbow to hand.
    pub forearm: f64,
}

/// The range of one joint in radians.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLimit {
    pub min: f64,
    pub max: f64,
}

impl JointLimit {
    /// The nearest angle within the limit.
    pub fn clamp(self, angle: f64) -> f64 {
        angle.clamp(self.min, self.max)
    }

    /// How far the angle lies outside the limit (0 inside).
    pub fn excess(self, angle: f64) -> f64 {
        (self.min - angle).max(angle - self.max).max(0.0)
    }
}

/// The geometric part of a model, small and `Copy` so that stateful components can own it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyGeometry {
    pub segments: Segments,
    /// Joint limits by [`Joint::index`]; an absent joint has the limit [0, 0].
    pub limits: [JointLimit; Joint::COUNT],
    /// Which joints the robot has.
    pub present: [bool; Joint::COUNT],
}

impl BodyGeometry {
    /// The limit of one joint.
    pub fn limit(&self, joint: Joint) -> JointLimit {
        self.limits[joint.index()]
    }
}

/// One servo driving a joint. Servo angle = `offset + sign · ratio · joint angle` (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoBinding {
    pub id: u8,
    /// +1, or −1 for a servo mounted the other way round.
    pub sign: f64,
    /// Servo angle at joint angle 0, rad.
    pub offset: f64,
}

/// How one joint is driven: a master servo, an optional slave in parallel (TeenSize), and the
/// external gear ratio between servo and joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDrive {
    pub joint: Joint,
    pub ratio: f64,
    pub master: ServoBinding,
    pub slave: Option<ServoBinding>,
}

impl JointDrive {
    /// Servo angle of one binding for a joint angle.
    pub fn servo_angle(&self, servo: &ServoBinding, joint_angle: f64) -> f64 {
        servo.offset + servo.sign * self.ratio * joint_angle
    }

    /// The joint angle read back from the master servo's angle.
    pub fn joint_angle(&self, master_angle: f64) -> f64 {
        (master_angle - self.master.offset) / (self.master.sign * self.ratio)
    }
}

/// A goal position for one servo.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoGoal {
    pub id: u8,
    /// Servo angle in radians (0 = the servo's centre).
    pub angle: f64,
}

/// A complete robot model.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    pub name: String,
    /// Standing height, m.
    pub height: f64,
    /// Largest servo angle either side of the servo's centre, rad.
    pub servo_range: f64,
    pub geometry: BodyGeometry,
    pub health: HealthLimits,
    pub gait: GaitParams,
    /// Joint drives in [`Joint`] order (present joints only).
    pub drives: Vec<JointDrive>,
}

impl RobotModel {
    /// Loads and validates a model file.
    pub fn load(path: &std::path::Path) -> Result<RobotModel, ModelError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError {
            source: source.clone(),
            field: "(file)".to_string(),
            location: None,
            message: format!("cannot read the file: {e}; check the path"),
        })?;
        RobotModel::from_toml_str(&text, &source)
    }

    /// Parses and validates a model from TOML text; `source` names it in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<RobotModel, ModelError> {
        let file: ModelFile = toml::from_str(text).map_err(|e| ModelError::from_toml(text, source, &e))?;
        file.validate(source)
    }

    /// The drive of one joint, if the robot has that joint.
    pub fn drive(&self, joint: Joint) -> Option<&JointDrive> {
        self.drives.iter().find(|d| d.joint == joint)
    }

    /// Number of servos (a master–slave pair counts twice).
    pub fn servo_count(&self) -> usize {
        self.drives.iter().map(|d| 1 + usize::from(d.slave.is_some())).sum()
    }

    /// Goal angles for every servo, masters before their slaves, in joint order. Allocation-free.
    pub fn servo_goals<'a>(&'a self, joints: &'a JointVector) -> impl Iterator<Item = ServoGoal> + 'a {
        self.drives.iter().flat_map(move |d| {
            let angle = joints[d.joint];
            let master = ServoGoal { id: d.master.id, angle: d.servo_angle(&d.master, angle) };
            let slave = d.slave.map(|s| ServoGoal { id: s.id, angle: d.servo_angle(&s, angle) });
            std::iter::once(master).chain(slave)
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    name: String,
    height: f64,
    servo_range: f64,
    segments: Segments,
    #[serde(default)]
    health: HealthLimits,
    #[serde(default)]
    gait: GaitParams,
    joints: BTreeMap<String, JointFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    min: f64,
    max: f64,
    #[serde(default = "one")]
    ratio: f64,
    servos: Vec<ServoFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoFile {
    id: i64,
    #[serde(default = "one_i64")]
    sign: i64,
    #[serde(default)]
    offset: f64,
}

fn one() -> f64 {
    1.0
}

fn one_i64() -> i64 {
    1
}

impl ModelFile {
    fn validate(self, source: &str) -> Result<RobotModel, ModelError> {
        let err = |field: String, message: String| ModelError::field(source, field, message);
        if self.name.trim().is_empty() {
            return Err(err("name".into(), "must not be empty".into()));
        }
        positive(source, "height", self.height)?;
        positive(source, "servo_range", self.servo_range)?;
        let s = self.segments;
        for (name, value) in [
            ("thigh", s.thigh),
            ("shank", s.shank),
            ("hip_width", s.hip_width),
            ("foot_height", s.foot_height),
            ("upper_arm", s.upper_arm),
            ("forearm", s.forearm),
        ] {
            positive(source, &format!("segments.{name}"), value)?;
        }
        self.health.validate().map_err(|(f, m)| err(format!("health.{f}"), m))?;
        self.gait.validate().map_err(|(f, m)| err(format!("gait.{f}"), m))?;

        let mut limits = [JointLimit::default(); Joint::COUNT];
        let mut present = [false; Joint::COUNT];
        let mut drives = Vec::new();
        let mut servo_owner: BTreeMap<u8, String> = BTreeMap::new();
        for (name, j) in &self.joints {
            let Some(joint) = Joint::from_name(name) else {
                let known: Vec<&str> = Joint::ALL.iter().map(|j| j.name()).collect();
                return Err(err(
                    format!("joints.{name}"),
                    format!("unknown joint; known joints: {}", known.join(", ")),
                ));
            };
            let field = |f: &str| format!("joints.{name}.{f}");
            finite(source, &field("min"), j.min)?;
            finite(source, &field("max"), j.max)?;
            if j.min >= j.max {
                return Err(err(field("max"), format!("must be greater than min ({} >= {})", j.min, j.max)));
            }
            positive(source, &field("ratio"), j.ratio)?;
            if j.servos.is_empty() || j.servos.len() > 2 {
                return Err(err(
                    field("servos"),
                    format!("needs one servo or a master–slave pair (two), got {}", j.servos.len()),
                ));
            }
            let mut bindings = Vec::with_capacity(2);
            for (k, servo) in j.servos.iter().enumerate() {
                let sfield = |f: &str| format!("joints.{name}.servos[{k}].{f}");
                let id = u8::try_from(servo.id)
                    .ok()
                    .filter(|id| *id <= 252)
                    .ok_or_else(|| err(sfield("id"), format!("must be a Dynamixel id in 0..=252, got {}", servo.id)))?;
                if let Some(other) = servo_owner.insert(id, name.clone()) {
                    return Err(err(sfield("id"), format!("servo id {id} is already used by joint {other}")));
                }
                if servo.sign != 1 && servo.sign != -1 {
                    return Err(err(sfield("sign"), format!("must be 1 or -1, got {}", servo.sign)));
                }
                finite(source, &sfield("offset"), servo.offset)?;
                let binding = ServoBinding { id, sign: servo.sign as f64, offset: servo.offset };
                for limit in [j.min, j.max] {
                    let angle = binding.offset + binding.sign * j.ratio * limit;
                    if angle.abs() > self.servo_range + 1e-12 {
                        return Err(err(
                            sfield("offset"),
                            format!(
                                "joint limit {limit} rad needs servo angle {angle:.3} rad, beyond servo_range \
                                 ±{} rad; narrow min/max or change offset/ratio",
                                self.servo_range
                            ),
                        ));
                    }
                }
                bindings.push(binding);
            }
            limits[joint.index()] = JointLimit { min: j.min, max: j.max };
            present[joint.index()] = true;
            drives.push(JointDrive { joint, ratio: j.ratio, master: bindings[0], slave: bindings.get(1).copied() });
        }
        for joint in Joint::ALL {
            if joint != Joint::TrunkRoll && !present[joint.index()] {
                return Err(err(
                    format!("joints.{}", joint.name()),
                    "missing: every leg and arm joint and trunk_yaw and trunk_pitch must be configured".into(),
                ));
            }
        }
        drives.sort_by_key(|d| d.joint);
        Ok(RobotModel {
            name: self.name,
            height: self.height,
            servo_range: self.servo_range,
            geometry: BodyGeometry { segments: s, limits, present },
            health: self.health,
            gait: self.gait,
            drives,
        })
    }
}

fn finite(source: &str, field: &str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::field(source, field, format!("must be a finite number, got {value}")))
    }
}

fn positive(source: &str, field: &str, value: f64) -> Result<(), ModelError> {
    finite(source, field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ModelError::field(source, field, format!("must be greater than 0, got {value}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_models_load() {
        let kid = RobotKind::KidSize.model();
        assert_eq!(kid.drives.len(), 20);
        assert_eq!(kid.servo_count(), 20);
        assert!(!kid.geometry.present[Joint::TrunkRoll.index()]);
        let teen = RobotKind::TeenSize.model();
        assert_eq!(teen.drives.len(), 21);
        assert_eq!(teen.servo_count(), 33);
        assert!(teen.drive(Joint::LeftKnee).is_some_and(|d| d.slave.is_some()));
        assert!(teen.drive(Joint::LeftHipYaw).is_some_and(|d| d.slave.is_none()));
    }

    #[test]
    fn servo_mapping_round_trips() {
        let teen = RobotKind::TeenSize.model();
        let mut joints = JointVector::default();
        for (i, j) in Joint::ALL.into_iter().enumerate() {
            let l = teen.geometry.limit(j);
            joints[j] = l.min + (l.max - l.min) * (i as f64 + 0.5) / Joint::COUNT as f64;
        }
        let goals: Vec<ServoGoal> = teen.servo_goals(&joints).collect();
        assert_eq!(goals.len(), 33);
        for d in &teen.drives {
            let master = goals.iter().find(|g| g.id == d.master.id).map(|g| g.angle).unwrap_or(f64::NAN);
            assert!((d.joint_angle(master) - joints[d.joint]).abs() < 1e-12);
            assert!(master.abs() <= teen.servo_range);
        }
    }
}
