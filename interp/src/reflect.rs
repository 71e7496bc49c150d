//! The Rust types the interpreter exchanges values with, described as data: the robot interface
//! (`nbh_runtime::robot`) and the value types of the hal's native parts (`nbh_hal::body`).
//!
//! Every value the interpreter holds is a run of 64-bit [`Word`]s (a real is its bits, an int its
//! two's complement, a bool 0 or 1, an enum its variant index; vectors, poses and structs are
//! their components in order, see `layout.rs`). A [`Reflect`] type writes itself to and reads
//! itself from its *canonical* words: its fields in Rust declaration order, each canonical in
//! turn. [`Shape`] names those fields, so the loader can project a `.nbh` declaration (an
//! `extern struct` may list a subset of the Rust fields, in any order) onto the canonical words.
//!
//! Guarantees: `put` then `take` gives the value back bit for bit; `take` never panics on any
//! words (an enum index out of range reads as the default variant, which the interpreter never
//! produces); the variant lists are checked against the Rust enums at compile time (a `match`
//! over every listed variant, and each variant's discriminant equal to its index in the list).

use nbh_hal::body::{
    ArmJoints, ArmPose, Attitude, BodyJoints, BodyPose, GaitOutput, GoalieMotion, LegJoints, LegPose, MotionOutput,
    Posture, Side, TrunkJoints,
};
use nbh_runtime::robot::{
    Dive, FieldInfo, Game, GameInfo, Imu, Inputs, KickLeg, Lineup, Localization, Mate, Outputs, Percept, Role,
    ServoState, Task, TeamConfig,
};
use nbh_runtime::{Pose2, Vec2, Vec3};

/// One machine word of a value.
pub type Word = u64;

/// The fields of a Rust type, as the interpreter sees them.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Real,
    Int,
    Bool,
    Vec2,
    Vec3,
    Pose2,
    /// A fieldless enum: its Rust path and its variants in discriminant order.
    Enum {
        rust: &'static str,
        variants: &'static [&'static str],
    },
    /// A struct: its Rust path and its fields in declaration order.
    Struct {
        rust: &'static str,
        fields: Vec<(&'static str, Shape)>,
    },
    /// `[T; len]`.
    Array {
        len: usize,
        of: Box<Shape>,
    },
}

impl Shape {
    /// Canonical words of a value of this shape.
    pub fn width(&self) -> usize {
        match self {
            Shape::Real | Shape::Int | Shape::Bool | Shape::Enum { .. } => 1,
            Shape::Vec2 => 2,
            Shape::Vec3 | Shape::Pose2 => 3,
            Shape::Struct { fields, .. } => fields.iter().map(|(_, s)| s.width()).sum(),
            Shape::Array { len, of } => len * of.width(),
        }
    }

    /// How the shape is written in messages: `real`, `nbh_hal::body::Side`, `[real; 20]`.
    pub fn describe(&self) -> String {
        match self {
            Shape::Real => "real".into(),
            Shape::Int => "int".into(),
            Shape::Bool => "bool".into(),
            Shape::Vec2 => "vec2".into(),
            Shape::Vec3 => "vec3".into(),
            Shape::Pose2 => "pose2".into(),
            Shape::Enum { rust, .. } | Shape::Struct { rust, .. } => format!("`{rust}`"),
            Shape::Array { len, of } => format!("[{}; {len}]", of.describe()),
        }
    }
}

/// A Rust value type the interpreter can read and write as canonical words.
pub trait Reflect: Copy + Default + 'static {
    /// Canonical words of a value.
    const WIDTH: usize;
    /// The type's fields.
    fn shape() -> Shape;
    /// Writes the value's canonical words to `out[..WIDTH]`.
    fn put(&self, out: &mut [Word]);
    /// Reads a value from `words[..WIDTH]`.
    fn take(words: &[Word]) -> Self;
}

impl Reflect for f64 {
    const WIDTH: usize = 1;
    fn shape() -> Shape {
        Shape::Real
    }
    #[inline]
    fn put(&self, out: &mut [Word]) {
        out[0] = self.to_bits();
    }
    #[inline]
    fn take(words: &[Word]) -> Self {
        f64::from_bits(words[0])
    }
}

impl Reflect for i64 {
    const WIDTH: usize = 1;
    fn shape() -> Shape {
        Shape::Int
    }
    #[inline]
    fn put(&self, out: &mut [Word]) {
        out[0] = *self as u64;
    }
    #[inline]
    fn take(words: &[Word]) -> Self {
        words[0] as i64
    }
}

impl Reflect for bool {
    const WIDTH: usize = 1;
    fn shape() -> Shape {
        Shape::Bool
    }
    #[inline]
    fn put(&self, out: &mut [Word]) {
        out[0] = u64::from(*self);
    }
    #[inline]
    fn take(words: &[Word]) -> Self {
        words[0] != 0
    }
}

impl Reflect for Vec2 {
    const WIDTH: usize = 2;
    fn shape() -> Shape {
        Shape::Vec2
    }
    #[inline]
    fn put(&self, out: &mut [Word]) {
        out[0] = self.x.to_bits();
        out[1] = self.y.to_bits();
    }
    #[inline]
    fn take(words: &[Word]) -> Self {
        Vec2::new(f64::from_bits(words[0]), f64::from_bits(words[1]))
    }
}

impl Reflect for Vec3 {
    const WIDTH: usize = 3;
    fn shape() -> Shape {
        Shape::Vec3
    }
    #[inline]
    fn put(&self, out: &mut [Word]) {
        out[0] = self.x.to_bits();
        out[1] = self.y.to_bits();
        out[2] = self.z.to_bits();
    }
    #[inline]
    fn take(words: &[Word]) -> Self {
        Vec3::new(f64::from_bits(words[0]), f64::from_bits(words[1]), f64::from_bits(words[2]))
    }
}

impl Reflect for Pose2 {
    const WIDTH: usize = 3;
    fn shape() -> Shape {
        Shape::Pose2
    }
    #[inline]
    fn put(&self, out: &mut [Word]) {
        out[0] = self.x.to_bits();
        out[1] = self.y.to_bits();
        out[2] = self.theta.to_bits();
    }
    #[inline]
    fn take(words: &[Word]) -> Self {
        Pose2::new(f64::from_bits(words[0]), f64::from_bits(words[1]), f64::from_bits(words[2]))
    }
}

impl<T: Reflect, const N: usize> Reflect for [T; N]
where
    [T; N]: Default,
{
    const WIDTH: usize = T::WIDTH * N;
    fn shape() -> Shape {
        Shape::Array { len: N, of: Box::new(T::shape()) }
    }
    fn put(&self, out: &mut [Word]) {
        for (i, v) in self.iter().enumerate() {
            v.put(&mut out[i * T::WIDTH..]);
        }
    }
    fn take(words: &[Word]) -> Self {
        std::array::from_fn(|i| T::take(&words[i * T::WIDTH..]))
    }
}

macro_rules! reflect_enum {
    ($($ty:ident = $rust:literal { $($v:ident),* $(,)? })*) => {$(
        impl Reflect for $ty {
            const WIDTH: usize = 1;
            fn shape() -> Shape {
                Shape::Enum { rust: $rust, variants: &[$(stringify!($v)),*] }
            }
            #[inline]
            fn put(&self, out: &mut [Word]) {
                out[0] = *self as u64;
            }
            #[inline]
            fn take(words: &[Word]) -> Self {
                const ALL: &[$ty] = &[$($ty::$v),*];
                ALL.get(words[0] as usize).copied().unwrap_or_default()
            }
        }
        const _: () = {
            // Every variant is listed (the match is exhaustive) and in discriminant order.
            #[allow(dead_code)]
            fn exhaustive(v: $ty) {
                match v { $($ty::$v)|* => {} }
            }
            const ALL: &[$ty] = &[$($ty::$v),*];
            let mut i = 0;
            while i < ALL.len() {
                assert!(ALL[i] as usize == i, "variants out of discriminant order");
                i += 1;
            }
        };
    )*};
}

macro_rules! reflect_struct {
    ($($ty:ident = $rust:literal { $($f:ident: $ft:ty),* $(,)? })*) => {$(
        impl Reflect for $ty {
            const WIDTH: usize = 0 $(+ <$ft as Reflect>::WIDTH)*;
            fn shape() -> Shape {
                Shape::Struct { rust: $rust, fields: vec![$((stringify!($f), <$ft as Reflect>::shape())),*] }
            }
            #[inline]
            fn put(&self, out: &mut [Word]) {
                let mut at = 0;
                $(
                    self.$f.put(&mut out[at..]);
                    at += <$ft as Reflect>::WIDTH;
                )*
                let _ = at;
            }
            #[inline]
            fn take(words: &[Word]) -> Self {
                let mut at = 0;
                $(
                    let $f = <$ft as Reflect>::take(&words[at..]);
                    at += <$ft as Reflect>::WIDTH;
                )*
                let _ = at;
                Self { $($f),* }
            }
        }
        const _: () = {
            // Every field is listed: the pattern has no `..`.
            #[allow(dead_code)]
            fn exhaustive(v: $ty) {
                let $ty { $($f: _),* } = v;
            }
        };
    )*};
}

reflect_enum! {
    Game = "nbh_runtime::robot::Game" { Initial, Ready, Set, Playing, Finished }
    KickLeg = "nbh_runtime::robot::KickLeg" { None, Left, Right }
    Dive = "nbh_runtime::robot::Dive" { None, Left, Right, Bend }
    Role = "nbh_runtime::robot::Role" { Striker, Defender, Goalie }
    Lineup = "nbh_runtime::robot::Lineup" { Goalie, Field }
    Task = "nbh_runtime::robot::Task" { Game, Obstacles, Slalom, Passing }
    Side = "nbh_hal::body::Side" { Left, Right }
    Posture = "nbh_hal::body::Posture" { Upright, Falling, Prone, Supine, Side }
    GoalieMotion = "nbh_hal::body::GoalieMotion" { Idle, DiveLeft, DiveRight, BendForward }
}

reflect_struct! {
    ServoState = "nbh_runtime::robot::ServoState" { position: f64, speed: f64, load: f64, temperature: f64, voltage: f64 }
    Imu = "nbh_runtime::robot::Imu" { accel: Vec2, gyro: Vec2 }
    Percept = "nbh_runtime::robot::Percept" { pos: Vec2, conf: f64 }
    Localization = "nbh_runtime::robot::Localization" { pose: Pose2, conf: f64 }
    GameInfo = "nbh_runtime::robot::GameInfo" { state: Game, our_kickoff: bool, penalized: bool, players: i64, left_side: bool }
    Mate = "nbh_runtime::robot::Mate" {
        valid: bool, number: i64, role: Role, fallen: bool, ball: Vec2, ball_conf: f64, time_to_ball: f64,
        pose: Pose2, age: f64, claim: bool, utility: f64,
    }
    FieldInfo = "nbh_runtime::robot::FieldInfo" { half_length: f64, half_width: f64, goal_half_width: f64 }
    TeamConfig = "nbh_runtime::robot::TeamConfig" { solo: bool, lineup: Lineup, dribble_at_goal: bool, task: Task }
    Inputs = "nbh_runtime::robot::Inputs" {
        servo: [ServoState; 20], imu: Imu, ball: Percept, ball_velocity: Vec2, own_goal: Percept,
        opponent_goal: Percept, posts: [Percept; 4], obstacle: Percept, localization: Localization, game: GameInfo,
        player_number: i64, field: FieldInfo, config: TeamConfig, mates: [Mate; 4],
    }
    Outputs = "nbh_runtime::robot::Outputs" {
        goal: [f64; 20], stiffness: [f64; 20], walk: Vec3, gaze: f64, kick: KickLeg, kick_strength: f64,
        kick_yaw: f64, dive: Dive, role: Role, tell_fallen: bool, tell_ball: Vec2, tell_ball_conf: f64,
        tell_time_to_ball: f64, tell_pose: Pose2, tell_pose_conf: f64, tell_claim: bool, tell_utility: f64,
    }
    LegPose = "nbh_hal::body::LegPose" { roll: f64, pitch: f64, yaw: f64, foot_roll: f64, foot_pitch: f64, extension: f64 }
    LegJoints = "nbh_hal::body::LegJoints" {
        hip_yaw: f64, hip_roll: f64, hip_pitch: f64, knee: f64, ankle_pitch: f64, ankle_roll: f64,
    }
    ArmPose = "nbh_hal::body::ArmPose" { roll: f64, pitch: f64, extension: f64 }
    ArmJoints = "nbh_hal::body::ArmJoints" { shoulder_pitch: f64, shoulder_roll: f64, elbow: f64 }
    TrunkJoints = "nbh_hal::body::TrunkJoints" { yaw: f64, pitch: f64, roll: f64 }
    BodyPose = "nbh_hal::body::BodyPose" {
        left_leg: LegPose, right_leg: LegPose, left_arm: ArmPose, right_arm: ArmPose, trunk: TrunkJoints,
    }
    BodyJoints = "nbh_hal::body::BodyJoints" {
        left_leg: LegJoints, right_leg: LegJoints, left_arm: ArmJoints, right_arm: ArmJoints, trunk: TrunkJoints,
    }
    GaitOutput = "nbh_hal::body::GaitOutput" {
        pose: BodyPose, joints: BodyJoints, phase: f64, walking: bool, activity: f64, support: Side, velocity: Vec3,
        odometry: Pose2, faults: i64,
    }
    MotionOutput = "nbh_hal::body::MotionOutput" {
        pose: BodyPose, joints: BodyJoints, progress: f64, active: bool, done: bool, stiffness: f64,
    }
    Attitude = "nbh_hal::body::Attitude" {
        roll: f64, pitch: f64, rate: Vec2, gyro_bias: Vec2, still: bool, calibrated: bool, fallen: bool,
        posture: Posture, faults: i64,
    }
}

/// A Rust type the interpreter knows by its path: its shape and its `Default` as canonical words.
pub struct KnownType {
    pub shape: fn() -> Shape,
    pub default: fn() -> Vec<Word>,
}

fn default_words<T: Reflect>() -> Vec<Word> {
    let mut out = vec![0; T::WIDTH];
    T::default().put(&mut out);
    out
}

macro_rules! known {
    ($($ty:ident),* $(,)?) => {
        &[$(KnownType {
            shape: <$ty as Reflect>::shape,
            default: default_words::<$ty>,
        }),*]
    };
}

/// Every Rust type an `extern struct`, `extern enum` or `extern hardware` may name to be run by
/// the interpreter (others are laid out as declared, see [`known_type`]).
const KNOWN: &[KnownType] = known![
    Game,
    KickLeg,
    Dive,
    Role,
    ServoState,
    Imu,
    Percept,
    Localization,
    GameInfo,
    Mate,
    Lineup,
    Task,
    FieldInfo,
    TeamConfig,
    Inputs,
    Outputs,
    Side,
    Posture,
    GoalieMotion,
    LegPose,
    LegJoints,
    ArmPose,
    ArmJoints,
    TrunkJoints,
    BodyPose,
    BodyJoints,
    GaitOutput,
    MotionOutput,
    Attitude,
];

/// The known Rust type at `path` (as an `extern` declaration writes it), if any.
pub fn known_type(path: &str) -> Option<&'static KnownType> {
    KNOWN.iter().find(|k| rust_path(k) == path)
}

fn rust_path(k: &KnownType) -> &'static str {
    match (k.shape)() {
        Shape::Enum { rust, .. } | Shape::Struct { rust, .. } => rust,
        _ => "",
    }
}

/// The Rust paths of every known type, for messages.
pub fn known_paths() -> Vec<&'static str> {
    KNOWN.iter().map(rust_path).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: Reflect + PartialEq + std::fmt::Debug>(v: T) {
        let mut w = vec![0; T::WIDTH];
        v.put(&mut w);
        assert_eq!(T::take(&w), v);
        assert_eq!(T::shape().width(), T::WIDTH);
    }

    #[test]
    fn values_round_trip_through_their_words() {
        round_trip(-0.0f64);
        round_trip(i64::MIN);
        round_trip(Vec3::new(1.0, -2.0, 3.5));
        round_trip(Role::Goalie);
        let mut inputs = Inputs::default();
        inputs.servo[19].voltage = 12.5;
        inputs.mates[3].role = Role::Defender;
        inputs.game.players = 5;
        round_trip(inputs);
        let mut outputs = Outputs::default();
        outputs.stiffness[7] = 0.25;
        outputs.tell_pose = Pose2::new(1.0, 2.0, 3.0);
        round_trip(outputs);
        round_trip(GaitOutput { support: Side::Right, faults: 3, ..GaitOutput::default() });
    }

    #[test]
    fn a_bad_enum_word_reads_as_the_default() {
        assert_eq!(Role::take(&[99]), Role::Striker);
    }

    #[test]
    fn known_types_are_found_by_path() {
        let gait = known_type("nbh_hal::body::GaitOutput").expect("known");
        assert_eq!((gait.default)().len(), GaitOutput::WIDTH);
        assert!(known_type("nbh_hal::body::Nothing").is_none());
        assert_eq!(known_paths().len(), KNOWN.len());
    }
}
