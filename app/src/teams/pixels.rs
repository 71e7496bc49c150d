//! `--vision pixels`: each robot's cameras are rendered from the world ([`nbh_vision::render`]),
//! run through the vision pipeline, fused over the three cameras and filtered over time, and the
//! result is mapped to the simulator's [`Percepts`], which the one adapter (`interface.rs`)
//! hands to the team programs.
//!
//! Timing: a robot takes [`FPS`] frames per second (the paper's aggregate rate), one camera at a
//! time in turn (front, left, right), at logical times `k / FPS`; a call of [`Vision::frame`]
//! renders the frames that fell due since the last call (at most one per camera). The percepts
//! of a call fuse each camera's newest frame that is at most [`MAX_AGE`] old, each moved into
//! the current robot frame by the odometry since it was taken (the gait's walking velocity,
//! integrated between calls); the ball's position and velocity come from a [`BallTrack`] fed
//! with each frame's ball.
//!
//! The camera: rendered with the trunk's attitude (the world's tilt plus a small walking sway
//! the pipeline is not told of), the gaze, the lens and mounts of the simulator's camera config,
//! a slow seeded lighting drift, sensor noise, and a horizontal motion smear from the turn rate
//! and the sideways speed. The pipeline is told the tilt and the gaze.
//!
//! Mapping (the simulator's conventions, docs/sim.md): goals by colour → own/opponent from the
//! team's defended end and `field.yellow_goal`; a goal's position is between its posts (one post
//! seen: at that post's distance along the goal's bearing; none: not seen); posts left/right as
//! the goal's defender sees them (the robot's right post is the defender's left, as the robot
//! looks at the goal from the field); landmark poles by colour order into field order; the
//! obstacle is the nearest fused obstacle. A goal that does not reach up to a crossbar at its
//! post's distance, whose posts are not a goal's width apart, or that is farther than the
//! field is long, is dropped first (a landmark pole that the fisheye slants near the image's
//! sides is not recognised as a pole, and its segments may look like a goal). Penalty
//! and centre marks and corner poles are not identified (that needs localization): their
//! percepts stay unseen. A robot that is not upright sees nothing, as in the camera model.
//!
//! Guarantees: deterministic for the match seed and the sequence of calls; after a robot's first
//! frames nothing is allocated per frame.

use nbh_runtime::Vec2;
use nbh_sim::field::{End, Field, GoalColour as SimColour};
use nbh_sim::{Percept, Percepts, World};
use nbh_vision::camera::{Attitude, Camera, Lens, Mount};
use nbh_vision::colour::Calibration;
use nbh_vision::detect::{Detections, GoalColour, Marker};
use nbh_vision::frame::Frame;
use nbh_vision::fusion::{self, Observation};
use nbh_vision::pipeline::Pipeline;
use nbh_vision::render::effects::{self, SplitMix};
use nbh_vision::render::{
    Effects, FieldLayout, GoalLayout, PlainPole, Pose, Renderer, Scene, SceneBall, ScenePole, SceneRobot,
};
use nbh_vision::track::{BallTrack, Odometry, TrackParams};

use super::Vision;

/// Frames per second of one robot, over its three cameras together.
pub const FPS: f64 = 32.0;
/// Oldest camera frame that still counts, s (a little more than one round of the three cameras).
pub const MAX_AGE: f64 = 0.11;
/// Robots' height, and the height of their team marker band, m (the paper's 60 cm KidSize robots).
pub const ROBOT_HEIGHT: f64 = 0.6;
pub const MARKER_BAND: [f64; 2] = [0.3, 0.42];
/// A lying robot's height, m.
pub const LYING_HEIGHT: f64 = 0.2;
/// Height of corner and obstacle poles, m.
pub const PLAIN_POLE_HEIGHT: f64 = 0.6;
/// Walking sway of the trunk at full stepping activity (roll, pitch), rad: the image moves by
/// it, the pipeline does not know it.
pub const SWAY: (f64, f64) = (0.02, 0.01);

/// A pose in the robot's odometry frame (dead reckoning from the gait).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct OdoPose {
    x: f64,
    y: f64,
    theta: f64,
}

impl OdoPose {
    /// Moves by a velocity (vx, vy in the robot frame, vθ) for `dt`.
    fn advance(self, v: nbh_runtime::Vec3, dt: f64) -> OdoPose {
        let (s, c) = self.theta.sin_cos();
        OdoPose {
            x: self.x + (c * v.x - s * v.y) * dt,
            y: self.y + (s * v.x + c * v.y) * dt,
            theta: self.theta + v.z * dt,
        }
    }

    /// The motion from `self` to `later`, in `self`'s robot frame.
    fn to(self, later: OdoPose) -> Odometry {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (later.x - self.x, later.y - self.y);
        Odometry { translation: Vec2::new(c * dx + s * dy, -s * dx + c * dy), turn: later.theta - self.theta }
    }
}

/// A point of the frame taken at `odometry.translation`/`turn` ago, in the current robot frame.
fn moved(p: Vec2, m: Odometry) -> Vec2 {
    let (s, c) = (-m.turn).sin_cos();
    let q = p - m.translation;
    Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y)
}

/// Every position and bearing of `d` moved into the current frame.
fn move_detections(d: &mut Detections, m: Odometry) {
    if let Some(b) = &mut d.ball {
        b.pos = moved(b.pos, m);
    }
    for g in d.goals.iter_mut().flatten() {
        for post in [&mut g.left, &mut g.right].into_iter().flatten() {
            post.pos = moved(post.pos, m);
        }
        g.centre = g.centre.map(|c| moved(c, m));
        g.bearing -= m.turn;
        if let Some(f) = &mut g.free {
            f.left -= m.turn;
            f.right -= m.turn;
            f.centre -= m.turn;
        }
    }
    for p in d.poles.as_mut_slice() {
        p.pos = moved(p.pos, m);
    }
    for o in d.obstacles.as_mut_slice() {
        o.pos = moved(o.pos, m);
        o.left -= m.turn;
        o.right -= m.turn;
    }
    for k in d.marks.as_mut_slice() {
        k.pos = moved(k.pos, m);
        for p in k.points.as_mut_slice() {
            *p = moved(*p, m);
        }
    }
}

/// One camera's newest frame: what it saw and where the robot was.
#[derive(Clone, Debug, Default)]
struct Seen {
    time: f64,
    odometry: OdoPose,
    detections: Detections,
}

/// One robot's vision state.
#[derive(Clone, Debug, Default)]
struct Eyes {
    /// Frames taken (the next one is frame `taken`, of camera `taken % 3`).
    taken: u64,
    /// Logical time and odometry pose at the last call.
    time: f64,
    odometry: OdoPose,
    cameras: [Option<Seen>; 3],
    track: BallTrack,
    /// Time and odometry pose of the track's last update.
    track_at: (f64, OdoPose),
    /// Scratch copies of the cameras' detections, moved into the current frame.
    scratch: [Detections; 3],
}

/// The camera of robot `robot` of `world`: its pose, the posed camera the renderer draws with
/// (the attitude with the walking sway) and the one the pipeline measures with (without it).
pub struct View {
    pub pose: Pose,
    pub drawn: Camera,
    pub measured: Camera,
}

/// The lens and mounts of the world's camera config.
fn lens_and_mounts(world: &World) -> (Lens, [Mount; 3]) {
    let c = &world.config().camera;
    let lens = Lens::with_fov(nbh_vision::frame::WIDTH, nbh_vision::frame::HEIGHT, c.horizontal_fov, c.vertical_fov);
    (lens, c.yaws.map(|yaw| Mount { height: c.height, yaw, tilt: c.tilt }))
}

/// The view of camera `camera` (0 front, 1 left, 2 right) of robot `robot`; `None` for an
/// unknown robot or camera.
pub fn view(world: &World, robot: usize, camera: usize) -> Option<View> {
    let state = world.robot(robot)?;
    let (lens, mounts) = lens_and_mounts(world);
    let mount = *mounts.get(camera)?;
    let gait = world.gait_output(robot)?;
    let tilt = Attitude { roll: state.tilt.x, pitch: state.tilt.y };
    let sway = Attitude {
        roll: tilt.roll + SWAY.0 * gait.activity * gait.phase.sin(),
        pitch: tilt.pitch + SWAY.1 * gait.activity * (2.0 * gait.phase).sin(),
    };
    Some(View {
        pose: Pose { x: state.pose.x, y: state.pose.y, theta: state.pose.theta },
        drawn: Camera::new(lens, mount, sway, state.gaze),
        measured: Camera::new(lens, mount, tilt, state.gaze),
    })
}

/// The world as robot `viewer` can see it, into `scene` (its lists reused).
pub fn fill_scene(world: &World, viewer: usize, scene: &mut Scene) {
    let f = world.field();
    let goal = |end: End| {
        let x = end.sign() * f.half_length;
        GoalLayout {
            line_x: x,
            back_x: x + end.sign() * f.goal_depth,
            half_width: f.half_goal_width,
            height: f.goal_height,
            wall_height: f.goal_wall_height,
            post_radius: f.posts[0].radius,
            colour: colour(f.goal_colour(end)),
        }
    };
    scene.field = FieldLayout {
        half_length: f.half_length,
        half_width: f.half_width,
        border: f.border,
        line_width: f.line_width,
        centre_circle_radius: f.centre_circle_radius,
        penalty_mark_distance: f.half_length - f.penalty_marks[1].x,
        mark_size: f.mark_size,
        goals: [goal(End::NegativeX), goal(End::PositiveX)],
    };
    let ball = world.ball();
    scene.ball = Some(SceneBall { pos: ball.pos, radius: world.config().ball.radius });
    scene.poles.clear();
    for l in &f.landmarks {
        scene.poles.push(ScenePole {
            pos: l.pole.pos,
            radius: l.pole.radius,
            segment: l.segment,
            outer: colour(l.outer),
        });
    }
    scene.plain_poles.clear();
    for (k, p) in f.poles.iter().enumerate() {
        let corner = k < f.corner_count;
        if corner || k >= f.corner_count + f.landmarks.len() {
            scene.plain_poles.push(PlainPole {
                pos: p.pos,
                radius: p.radius,
                height: PLAIN_POLE_HEIGHT,
                dark: !corner,
            });
        }
    }
    scene.robots.clear();
    let radius = world.config().robot.radius;
    for j in (0..world.robot_count()).filter(|&j| j != viewer) {
        let Some(r) = world.robot(j) else { continue };
        if !r.activity.on_field() {
            continue;
        }
        let marker = if j < world.home_count() { Marker::Cyan } else { Marker::Magenta };
        let height = if r.activity.upright() { ROBOT_HEIGHT } else { LYING_HEIGHT };
        scene.robots.push(SceneRobot { pos: r.pose.position(), radius, height, marker, band: MARKER_BAND });
    }
}

fn colour(c: SimColour) -> GoalColour {
    match c {
        SimColour::Yellow => GoalColour::Yellow,
        SimColour::Blue => GoalColour::Blue,
    }
}

/// The camera effects of frame `index` of robot `robot` in a match with `seed`.
pub fn camera_effects(world: &World, robot: usize, seed: u64, index: u64, lens: &Lens) -> Effects {
    let v = world.gait_output(robot).map(|g| g.velocity).unwrap_or_default();
    let mut rng = SplitMix::new(seed ^ 0x7069_7865_6c73 ^ ((robot as u64) << 48) ^ index.wrapping_mul(0x9E37_79B9));
    Effects {
        lighting: effects::lighting(seed.wrapping_add(robot as u64), world.time()),
        blur: effects::smear(lens.fx, v.z, v.y),
        noisy: true,
        noise_seed: rng.next_u64(),
    }
}

/// Renders frame `index` of camera `camera` of robot `robot` now (for `nbh vision render`).
pub fn render_frame(world: &World, robot: usize, camera: usize, seed: u64, index: u64) -> Option<Frame> {
    let v = view(world, robot, camera)?;
    let mut scene = empty_scene();
    fill_scene(world, robot, &mut scene);
    let lens = v.drawn.lens;
    let mut renderer = Renderer::new(lens);
    let mut frame = Frame::new(lens.width, lens.height);
    renderer.render(&scene, v.pose, &v.drawn, &camera_effects(world, robot, seed, index, &lens), &mut frame);
    Some(frame)
}

fn empty_scene() -> Scene {
    let goal = GoalLayout {
        line_x: 0.0,
        back_x: 0.0,
        half_width: 0.0,
        height: 0.0,
        wall_height: 0.0,
        post_radius: 0.0,
        colour: GoalColour::Yellow,
    };
    Scene {
        field: FieldLayout {
            half_length: 0.0,
            half_width: 0.0,
            border: 0.0,
            line_width: 0.0,
            centre_circle_radius: 0.0,
            penalty_mark_distance: 0.0,
            mark_size: 0.0,
            goals: [goal; 2],
        },
        ball: None,
        poles: Vec::with_capacity(4),
        plain_poles: Vec::with_capacity(24),
        robots: Vec::with_capacity(22),
    }
}

/// Rendered camera images through the vision pipeline: the `pixels` [`Vision`].
pub struct PixelVision {
    seed: u64,
    /// Built at the first frame, from the world's camera config.
    renderer: Option<Renderer>,
    pipeline: Pipeline,
    frame: Frame,
    scene: Scene,
    eyes: Vec<Eyes>,
    params: TrackParams,
}

impl PixelVision {
    pub fn new(seed: u64) -> PixelVision {
        let (w, h) = (nbh_vision::frame::WIDTH, nbh_vision::frame::HEIGHT);
        PixelVision {
            seed,
            renderer: None,
            pipeline: Pipeline::new(&Calibration::default(), w, h),
            frame: Frame::new(w, h),
            scene: empty_scene(),
            eyes: Vec::new(),
            params: TrackParams::default(),
        }
    }

    /// Takes frame `eyes.taken` of robot `robot` and feeds the ball track.
    fn take(&mut self, world: &World, robot: usize, time: f64) {
        let eyes = &mut self.eyes[robot];
        let (index, camera) = (eyes.taken, (eyes.taken % 3) as usize);
        eyes.taken += 1;
        let Some(v) = view(world, robot, camera) else { return };
        let renderer = self.renderer.get_or_insert_with(|| Renderer::new(v.drawn.lens));
        fill_scene(world, robot, &mut self.scene);
        let fx = camera_effects(world, robot, self.seed, index, &v.drawn.lens);
        renderer.render(&self.scene, v.pose, &v.drawn, &fx, &mut self.frame);
        let detections = self.pipeline.process(&self.frame, &v.measured);
        let ball = detections.ball.map(|b| Observation { pos: b.pos, conf: b.conf });
        let (then, at) = eyes.track_at;
        let dt = if eyes.track.conf > 0.0 { time - then } else { 0.0 };
        eyes.track = eyes.track.step(ball, dt, at.to(eyes.odometry), &self.params);
        eyes.track_at = (time, eyes.odometry);
        let seen = eyes.cameras[camera].get_or_insert_with(Seen::default);
        seen.time = time;
        seen.odometry = eyes.odometry;
        seen.detections.clone_from(detections);
        drop_implausible_goals(&mut seen.detections, &v.measured, world.field());
    }
}

impl Vision for PixelVision {
    fn frame(&mut self, world: &mut World, robot: usize) -> Percepts {
        let Some(state) = world.robot(robot) else { return Percepts::default() };
        if self.eyes.len() <= robot {
            self.eyes.resize_with(robot + 1, Eyes::default);
        }
        let time = world.time();
        let velocity = world.gait_output(robot).map(|g| g.velocity).unwrap_or_default();
        {
            let eyes = &mut self.eyes[robot];
            eyes.odometry = eyes.odometry.advance(velocity, (time - eyes.time).max(0.0));
            eyes.time = time;
        }
        if !state.activity.upright() {
            // A robot that is not upright sees nothing; its old frames are stale when it is up.
            self.eyes[robot].cameras = Default::default();
            return Percepts::default();
        }
        let due = (time * FPS).floor() as u64 + 1;
        let first = self.eyes[robot].taken.max(due.saturating_sub(3));
        self.eyes[robot].taken = first;
        while self.eyes[robot].taken < due {
            self.take(&*world, robot, time);
        }
        let eyes = &mut self.eyes[robot];
        let mut fresh: [bool; 3] = [false; 3];
        for (k, seen) in eyes.cameras.iter().enumerate() {
            if let Some(s) = seen.as_ref().filter(|s| time - s.time <= MAX_AGE) {
                eyes.scratch[k].clone_from(&s.detections);
                move_detections(&mut eyes.scratch[k], s.odometry.to(eyes.odometry));
                fresh[k] = true;
            }
        }
        let mut list: [&Detections; 3] = [&eyes.scratch[0]; 3];
        let mut n = 0;
        for (scratch, _) in eyes.scratch.iter().zip(fresh).filter(|(_, f)| *f) {
            list[n] = scratch;
            n += 1;
        }
        let fused = fusion::fuse_cameras(&list[..n]);
        let (then, at) = eyes.track_at;
        let track = eyes.track.predict(time - then, at.to(eyes.odometry), &self.params);
        percepts(&*world, state.team, &fused, track)
    }
}

/// Drops goals that do not reach up to where the crossbar of a goal at their post's distance
/// would be, that are much shorter than its posts, or whose two posts stand much closer together
/// or farther apart than a goal's width: near the image's sides the fisheye slants a landmark
/// pole so much that the pipeline does not recognise it as a pole, and it may take one of its
/// segments (at most 0.6 m high), or its two outer segments, for a goal; and goals farther away
/// than anything on the field can be (the field's diagonal with its borders). A goal cut by the
/// image's top is kept from the height checks.
fn drop_implausible_goals(d: &mut Detections, camera: &Camera, field: &nbh_sim::field::Field) {
    let (goal_height, goal_width) = (field.goal_height, 2.0 * field.half_goal_width);
    let farthest = 2.0 * (field.half_length + field.border).hypot(field.half_width + field.border);
    for slot in &mut d.goals {
        let Some(goal) = slot else { continue };
        let Some(post) = goal.left.or(goal.right) else { continue };
        if [goal.left, goal.right].iter().flatten().any(|p| p.pos.norm() > farthest) {
            *slot = None;
            continue;
        }
        if let (Some(l), Some(r)) = (goal.left, goal.right) {
            // Ground projection errs by a few per cent of the distance: allow that on top of a
            // third of the width.
            let allowed = goal_width / 3.0 + 0.05 * post.pos.norm();
            if ((l.pos - r.pos).norm() - goal_width).abs() > allowed {
                *slot = None;
                continue;
            }
        }
        let at = |z: f64| camera.project_unclipped(nalgebra::Vector3::new(post.pos.x, post.pos.y, z));
        if let (Some(foot), Some(top)) = (at(0.0), at(goal_height)) {
            let expected = (foot - top).norm();
            let too_low = f64::from(goal.bbox.y0) > top.y + 0.25 * expected;
            let too_short = f64::from(goal.bbox.height()) < 0.5 * expected;
            if goal.bbox.y0 > 0 && (too_low || too_short) {
                *slot = None;
            }
        }
    }
}

/// The simulator's percepts of the fused camera percepts (see the module doc).
fn percepts(world: &World, team: nbh_sim::Team, fused: &fusion::Percepts, track: BallTrack) -> Percepts {
    camera_percepts(world.field(), world.defended_end(team), fused, Some((track.pos, track.vel)))
}

/// The percepts the robot interface takes of the fused camera percepts of a robot whose team
/// defends `own_end` of `field` (the mapping of the module doc, without a world: also the robot
/// process's camera). `ball`: the filtered ball position and velocity; `None` takes the fused
/// ball's position and no velocity.
pub fn camera_percepts(field: &Field, own_end: End, fused: &fusion::Percepts, ball: Option<(Vec2, Vec2)>) -> Percepts {
    let mut out = Percepts::default();
    let seen = |o: Observation| Percept { pos: o.pos, conf: o.conf.clamp(0.0, 1.0) };
    if let Some(b) = fused.ball {
        let (pos, vel) = ball.unwrap_or((b.pos, Vec2::zeros()));
        out.ball = Percept { pos, conf: b.conf.clamp(0.0, 1.0) };
        out.ball_velocity = vel;
    }
    for (end, goal_slot, posts) in [(own_end, 0, 0), (own_end.other(), 1, 2)] {
        let Some(g) = fused.goals[colour(field.goal_colour(end)) as usize] else { continue };
        let goal = match (g.centre, g.left.or(g.right)) {
            (Some(c), _) => Percept { pos: c, conf: g.conf.clamp(0.0, 1.0) },
            (None, Some(post)) => {
                let d = post.pos.norm();
                Percept { pos: Vec2::new(d * g.bearing.cos(), d * g.bearing.sin()), conf: g.conf.clamp(0.0, 1.0) }
            }
            (None, None) => Percept::default(),
        };
        if goal_slot == 0 {
            out.own_goal = goal
        } else {
            out.opponent_goal = goal
        }
        // The robot looks at the goal from the field: its right post is the defender's left.
        out.goalposts[posts] = g.right.map(seen).unwrap_or_default();
        out.goalposts[posts + 1] = g.left.map(seen).unwrap_or_default();
    }
    if let Some(o) = fused.obstacles.iter().min_by(|a, b| a.pos.norm().total_cmp(&b.pos.norm())) {
        out.obstacle = seen(*o);
    }
    for (k, l) in field.landmarks.iter().enumerate().take(2) {
        if let Some(p) = fused.poles[colour(l.outer) as usize].as_slice().first() {
            out.landmark_poles[k] = seen(*p);
        }
    }
    out
}
