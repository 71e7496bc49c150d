//! Synthetic camera frames with known ground truth, drawn through the camera model: the exact
//! ray of every pixel centre ([`Camera::ray`]'s lens model, no blocks, no culling) is traced by
//! [`render::trace`](crate::render::trace), the one implementation of what a ray sees, which the
//! fast renderer shares: the carpet (green, with white lines and marks), the ball, the goals
//! (posts, crossbar, side and back walls up to the crossbar, all in the goal's colour), the
//! landmark poles and robots (black cylinders with a team marker band); anything else is the
//! grey background.
//!
//! Colours are the materials' (the [`PALETTE`](crate::colour::PALETTE) at their shades, 0.85 to
//! 1), then each Y, U and V sample gets Gaussian noise of σ = `noise.sigma`, and with
//! probability `noise.salt` a pixel becomes salt: its Y and its pair's U and V are uniform
//! random bytes. A pair's chroma is the mean of its two pixels'.
//!
//! For tests and benchmarks, and the fast renderer's reference: slow (one exact ray per pixel),
//! allocates, deterministic for a seed.

use nalgebra::Vector2;

use crate::camera::Camera;
use crate::detect::{BALL_RADIUS, GoalColour, Marker, POLE_RADIUS, POLE_SEGMENT, POST_RADIUS};
use crate::frame::Frame;
pub use crate::render::Pose;
use crate::render::effects::SplitMix;
use crate::render::{self, FieldLayout, GoalLayout, SceneBall};

/// The field (KidSize, the simulator's defaults), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldGeometry {
    pub half_length: f64,
    pub half_width: f64,
    /// Carpet beyond the lines.
    pub border: f64,
    pub half_goal_width: f64,
    pub goal_depth: f64,
    pub goal_height: f64,
    pub line_width: f64,
    pub centre_circle_radius: f64,
    pub penalty_mark_distance: f64,
    /// Side of the square penalty and centre marks.
    pub mark_size: f64,
}

impl Default for FieldGeometry {
    fn default() -> Self {
        FieldGeometry {
            half_length: 4.5,
            half_width: 3.0,
            border: 1.0,
            half_goal_width: 1.3,
            goal_depth: 0.6,
            goal_height: 0.9,
            line_width: 0.05,
            centre_circle_radius: 0.75,
            penalty_mark_distance: 1.5,
            mark_size: 0.1,
        }
    }
}

/// A landmark pole on the field: outer segments of colour `outer`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenePole {
    pub pos: Vector2<f64>,
    pub outer: GoalColour,
}

/// A robot on the field (a black cylinder with a marker band).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneRobot {
    pub pos: Vector2<f64>,
    pub marker: Marker,
}

/// Robots' size in the scene, m.
pub const ROBOT_RADIUS: f64 = 0.12;
pub const ROBOT_HEIGHT: f64 = 0.6;
/// The marker band's heights.
pub const MARKER_BAND: [f64; 2] = [0.3, 0.42];

/// What is on the field. The yellow goal is at −x, the blue one at +x.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub field: FieldGeometry,
    pub ball: Option<Vector2<f64>>,
    pub poles: Vec<ScenePole>,
    pub robots: Vec<SceneRobot>,
}

impl Scene {
    /// The 2007 field: a ball (if given), the two poles on the extended centre line 0.4 m outside
    /// the touch lines (seen from the field, the goal to a pole's left gives its outer colour), no
    /// robots.
    pub fn kid_size(ball: Option<Vector2<f64>>) -> Scene {
        let field = FieldGeometry::default();
        let y = field.half_width + 0.4;
        Scene {
            field,
            ball,
            poles: vec![
                ScenePole { pos: Vector2::new(0.0, y), outer: GoalColour::Yellow },
                ScenePole { pos: Vector2::new(0.0, -y), outer: GoalColour::Blue },
            ],
            robots: Vec::new(),
        }
    }

    /// The field positions of a goal's posts: (left, right) as seen from the field's centre.
    pub fn posts(&self, colour: GoalColour) -> [Vector2<f64>; 2] {
        let f = &self.field;
        let (x, py) = (self.goal_x(colour), f.half_goal_width + POST_RADIUS);
        let side = if colour == GoalColour::Yellow { -1.0 } else { 1.0 };
        // From the centre the −x goal's left post is at −y, the +x goal's at +y.
        [Vector2::new(x, side * py), Vector2::new(x, -side * py)]
    }

    fn goal_x(&self, colour: GoalColour) -> f64 {
        match colour {
            GoalColour::Yellow => -self.field.half_length,
            GoalColour::Blue => self.field.half_length,
        }
    }

    /// The renderer's description of this scene (walls up to the crossbar, no plain poles).
    pub fn to_render(&self) -> render::Scene {
        let f = &self.field;
        let goal = |colour: GoalColour| {
            let x = self.goal_x(colour);
            GoalLayout {
                line_x: x,
                back_x: x + x.signum() * f.goal_depth,
                half_width: f.half_goal_width,
                height: f.goal_height,
                wall_height: f.goal_height,
                post_radius: POST_RADIUS,
                colour,
            }
        };
        render::Scene {
            field: FieldLayout {
                half_length: f.half_length,
                half_width: f.half_width,
                border: f.border,
                line_width: f.line_width,
                centre_circle_radius: f.centre_circle_radius,
                penalty_mark_distance: f.penalty_mark_distance,
                mark_size: f.mark_size,
                goals: [goal(GoalColour::Yellow), goal(GoalColour::Blue)],
            },
            ball: self.ball.map(|pos| SceneBall { pos, radius: BALL_RADIUS }),
            poles: self
                .poles
                .iter()
                .map(|p| render::ScenePole { pos: p.pos, radius: POLE_RADIUS, segment: POLE_SEGMENT, outer: p.outer })
                .collect(),
            plain_poles: Vec::new(),
            robots: self
                .robots
                .iter()
                .map(|r| render::SceneRobot {
                    pos: r.pos,
                    radius: ROBOT_RADIUS,
                    height: ROBOT_HEIGHT,
                    marker: r.marker,
                    band: MARKER_BAND,
                })
                .collect(),
        }
    }
}

/// Sensor noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// σ of the Gaussian noise per sample, levels.
    pub sigma: f64,
    /// Probability of a salt pixel.
    pub salt: f64,
    pub seed: u64,
}

impl Noise {
    pub const CLEAN: Noise = Noise { sigma: 0.0, salt: 0.0, seed: 0 };
}

/// A frame before noise: each pixel's luma and each pair's mean chroma.
#[derive(Clone, Debug, PartialEq)]
pub struct Clean {
    width: usize,
    height: usize,
    /// Per pixel Y; per pair U and V (at the pair's first and second pixel).
    samples: Vec<[f32; 2]>,
}

impl Clean {
    /// The frame with `noise` (deterministic for `noise.seed`).
    pub fn with_noise(&self, noise: &Noise) -> Frame {
        let mut frame = Frame::new(self.width, self.height);
        let mut rng = SplitMix::new(noise.seed);
        let jitter = |rng: &mut SplitMix| if noise.sigma > 0.0 { noise.sigma * rng.gaussian() } else { 0.0 };
        for (i, pair) in self.samples.chunks_exact(2).enumerate() {
            let (x, y) = ((2 * i) % self.width, (2 * i) / self.width);
            let mut yy = [byte(pair[0][0] as f64 + jitter(&mut rng)), byte(pair[1][0] as f64 + jitter(&mut rng))];
            let mut u = byte(pair[0][1] as f64 + jitter(&mut rng));
            let mut v = byte(pair[1][1] as f64 + jitter(&mut rng));
            for luma in &mut yy {
                if noise.salt > 0.0 && rng.uniform() < noise.salt {
                    *luma = rng.byte();
                    u = rng.byte();
                    v = rng.byte();
                }
            }
            frame.set_pair(x, y, yy[0], yy[1], u, v);
        }
        frame
    }
}

/// Renders what `camera` on a robot at `pose` sees of `scene`, with noise.
pub fn render(scene: &Scene, pose: Pose, camera: &Camera, noise: &Noise) -> Frame {
    render_clean(scene, pose, camera).with_noise(noise)
}

/// Renders what `camera` on a robot at `pose` sees of `scene`, before noise.
pub fn render_clean(scene: &Scene, pose: Pose, camera: &Camera) -> Clean {
    render_scene(&scene.to_render(), pose, camera)
}

/// Renders a renderer's scene per pixel (the reference of `render::Renderer`), before noise.
pub fn render_scene(scene: &render::Scene, pose: Pose, camera: &Camera) -> Clean {
    let (w, h) = (camera.lens.width, camera.lens.height);
    let materials = render::reference_materials(scene, pose, camera);
    let mut samples = Vec::with_capacity(w * h);
    for pair in materials.chunks_exact(2) {
        let (a, b) = (pair[0].lit(1.0), pair[1].lit(1.0));
        samples.push([a[0] as f32, ((a[1] + b[1]) / 2.0) as f32]);
        samples.push([b[0] as f32, ((a[2] + b[2]) / 2.0) as f32]);
    }
    Clean { width: w, height: h, samples }
}

fn byte(x: f64) -> u8 {
    x.round().clamp(0.0, 255.0) as u8
}

/// The KidSize 2007 field of the paper as the simulator's default preset (`kidsize2007`, see
/// docs/sim.md) lays it out, for the renderer's tests and benchmark: 6 m × 4 m, 0.7 m of carpet
/// beyond the lines, goals 1.5 m wide, 0.9 m high, 0.5 m deep with 0.4 m walls (yellow at −x),
/// landmark poles 0.4 m outside the touch lines on the centre line; no ball, no robots.
pub fn paper_scene() -> render::Scene {
    let goal = |x: f64, colour: GoalColour| GoalLayout {
        line_x: x,
        back_x: x + x.signum() * 0.5,
        half_width: 0.75,
        height: 0.9,
        wall_height: 0.4,
        post_radius: POST_RADIUS,
        colour,
    };
    let pole = |y: f64, outer: GoalColour| render::ScenePole {
        pos: Vector2::new(0.0, y),
        radius: POLE_RADIUS,
        segment: POLE_SEGMENT,
        outer,
    };
    render::Scene {
        field: FieldLayout {
            half_length: 3.0,
            half_width: 2.0,
            border: 0.7,
            line_width: 0.05,
            centre_circle_radius: 0.6,
            penalty_mark_distance: 1.5,
            mark_size: 0.1,
            goals: [goal(-3.0, GoalColour::Yellow), goal(3.0, GoalColour::Blue)],
        },
        ball: None,
        // Seen from the field, the pole at −y has the blue (+x) goal on its left.
        poles: vec![pole(-2.4, GoalColour::Blue), pole(2.4, GoalColour::Yellow)],
        plain_poles: Vec::new(),
        robots: Vec::new(),
    }
}

/// A robot of the renderer's scene (0.12 m radius, 0.6 m high, marker band at 0.30–0.42 m).
pub fn robot(pos: Vector2<f64>, marker: Marker) -> render::SceneRobot {
    render::SceneRobot { pos, radius: ROBOT_RADIUS, height: ROBOT_HEIGHT, marker, band: MARKER_BAND }
}
