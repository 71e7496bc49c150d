//! What a camera can see, as the simulator (or a test) describes it: the field's layout (lines,
//! goals, poles) and what moves on it (the ball, robots), in field coordinates (metres, x along
//! the touch lines, y to the left, z up, origin at the centre mark); and the surfaces' materials.
//!
//! Guarantees: plain data, no allocation after the lists have grown once (a caller refills a
//! scene per frame with `clear` and `push`); every material is a palette colour of one class
//! (or the neutral grey background, or a neutral grey that is in no class) with a shade in
//! [0.85, 1], so that with the renderer's lighting in [0.94, 1.05] every colour stays inside the
//! default calibration's shading range (0.8 to 1.05).

use nalgebra::{Vector2, Vector3};

use crate::colour::{BACKGROUND, ColourClass, palette};
use crate::detect::{GoalColour, Marker};

/// A robot's pose on the field: position (m) and heading (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    /// A field point in this robot's frame.
    pub fn to_robot(self, p: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.theta.sin_cos();
        let d = p - Vector2::new(self.x, self.y);
        Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
    }

    /// A point of this robot's frame in field coordinates.
    pub fn to_field(self, p: Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.theta.sin_cos();
        Vector3::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y, p.z)
    }
}

/// One goal: posts and crossbar of `height`, and (if `wall_height` > 0) a back wall and two side
/// walls, all in the goal's colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalLayout {
    /// x of the goal line.
    pub line_x: f64,
    /// x of the back wall (beyond the goal line).
    pub back_x: f64,
    /// Half the inner distance between the posts, m.
    pub half_width: f64,
    pub height: f64,
    pub wall_height: f64,
    pub post_radius: f64,
    pub colour: GoalColour,
}

impl GoalLayout {
    /// The posts' centres: (at −y, at +y).
    pub fn posts(&self) -> [Vector2<f64>; 2] {
        let y = self.half_width + self.post_radius;
        [Vector2::new(self.line_x, -y), Vector2::new(self.line_x, y)]
    }
}

/// The static part of the scene: carpet, lines, goals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldLayout {
    pub half_length: f64,
    pub half_width: f64,
    /// Carpet beyond the lines, m; beyond it the floor is background.
    pub border: f64,
    pub line_width: f64,
    pub centre_circle_radius: f64,
    pub penalty_mark_distance: f64,
    /// Side of the square centre and penalty marks.
    pub mark_size: f64,
    /// The goals at −x and at +x.
    pub goals: [GoalLayout; 2],
}

/// A landmark pole: three segments of `segment` height, outer ones of colour `outer`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenePole {
    pub pos: Vector2<f64>,
    pub radius: f64,
    pub segment: f64,
    pub outer: GoalColour,
}

/// A pole of one colour: dark (an obstacle, which the vision takes for an obstacle) or neutral
/// grey (a corner pole, which it does not detect).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlainPole {
    pub pos: Vector2<f64>,
    pub radius: f64,
    pub height: f64,
    pub dark: bool,
}

/// A robot: a dark cylinder, with its team marker as a band at `band` heights (when it shows:
/// a lying robot is only as high as its body is thick).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneRobot {
    pub pos: Vector2<f64>,
    pub radius: f64,
    pub height: f64,
    pub marker: Marker,
    pub band: [f64; 2],
}

/// The ball: an orange sphere resting on the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneBall {
    pub pos: Vector2<f64>,
    pub radius: f64,
}

/// Everything a camera can see.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub field: FieldLayout,
    pub ball: Option<SceneBall>,
    pub poles: Vec<ScenePole>,
    pub plain_poles: Vec<PlainPole>,
    pub robots: Vec<SceneRobot>,
}

/// What a surface is made of: a palette colour and a shade, or the background.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum Material {
    #[default]
    Background,
    Carpet,
    Line,
    Ball,
    YellowPost,
    YellowBackWall,
    YellowSideWall,
    BluePost,
    BlueBackWall,
    BlueSideWall,
    YellowSegment,
    BlueSegment,
    Body,
    BodyTop,
    Cyan,
    Magenta,
    /// Neutral grey, darker than the background, in no colour class.
    Grey,
}

/// Number of materials.
pub const MATERIALS: usize = 17;

impl Material {
    pub const ALL: [Material; MATERIALS] = [
        Material::Background,
        Material::Carpet,
        Material::Line,
        Material::Ball,
        Material::YellowPost,
        Material::YellowBackWall,
        Material::YellowSideWall,
        Material::BluePost,
        Material::BlueBackWall,
        Material::BlueSideWall,
        Material::YellowSegment,
        Material::BlueSegment,
        Material::Body,
        Material::BodyTop,
        Material::Cyan,
        Material::Magenta,
        Material::Grey,
    ];

    /// The colour class the material is painted in (`None`: background or neutral grey).
    pub fn class(self) -> Option<ColourClass> {
        Some(match self {
            Material::Background | Material::Grey => return None,
            Material::Carpet => ColourClass::Field,
            Material::Line => ColourClass::White,
            Material::Ball => ColourClass::Ball,
            Material::YellowPost | Material::YellowBackWall | Material::YellowSideWall | Material::YellowSegment => {
                ColourClass::YellowGoal
            }
            Material::BluePost | Material::BlueBackWall | Material::BlueSideWall | Material::BlueSegment => {
                ColourClass::BlueGoal
            }
            Material::Body | Material::BodyTop => ColourClass::Black,
            Material::Cyan => ColourClass::Cyan,
            Material::Magenta => ColourClass::Magenta,
        })
    }

    /// The surface's shade before lighting, in [0.85, 1]: walls facing away from the light are
    /// darker, tops brighter.
    pub fn shade(self) -> f64 {
        match self {
            Material::YellowBackWall | Material::BlueBackWall => 0.85,
            Material::YellowSideWall | Material::BlueSideWall => 0.9,
            Material::YellowSegment | Material::BlueSegment | Material::Body | Material::Cyan | Material::Magenta => {
                0.95
            }
            _ => 1.0,
        }
    }

    /// The full-brightness YUV colour.
    pub fn colour(self) -> [u8; 3] {
        match (self, self.class()) {
            (Material::Grey, _) => [96, 128, 128],
            (_, Some(class)) => palette(class),
            (_, None) => BACKGROUND,
        }
    }

    /// The YUV of this material under `lighting` (shade × lighting clamped to [0.8, 1.05], luma
    /// and chroma scaled together, like light).
    pub fn lit(self, lighting: f64) -> [f64; 3] {
        let s = (self.shade() * lighting).clamp(0.8, 1.05);
        let [y, u, v] = self.colour().map(f64::from);
        [y * s, 128.0 + (u - 128.0) * s, 128.0 + (v - 128.0) * s]
    }

    /// The post, back wall and side wall material of a goal's colour.
    pub fn goal(colour: GoalColour) -> [Material; 3] {
        match colour {
            GoalColour::Yellow => [Material::YellowPost, Material::YellowBackWall, Material::YellowSideWall],
            GoalColour::Blue => [Material::BluePost, Material::BlueBackWall, Material::BlueSideWall],
        }
    }

    /// A pole segment's material.
    pub fn segment(colour: GoalColour) -> Material {
        match colour {
            GoalColour::Yellow => Material::YellowSegment,
            GoalColour::Blue => Material::BlueSegment,
        }
    }
}
