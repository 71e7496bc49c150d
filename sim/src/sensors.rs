//! Simulated sensors: the IMU and the percepts of three cameras, in the robot frame (x forward,
//! y left, origin between the feet), as a vision system would deliver them.
//!
//! Objects: the ball, the goals and their posts, the penalty and centre marks, the corner and
//! landmark poles (by the field's order), and the nearest obstacle (robots, obstacle poles).
//!
//! Cameras: yaws 0°, ±120° relative to the trunk (turned by the gaze), 140° × 90° each. An
//! object is seen only if it lies within a camera's horizontal field of view, beyond the nearest
//! ground distance the vertical field of view allows (`height / tan(tilt + vfov/2)`), within its
//! range (the ball's is shorter while walking: motion blur), is not hidden behind another robot,
//! and survives the false-negative draw (`miss_base + miss_per_m · range`). A seen object gets
//! range noise `noise_base + noise_per_m · range + elevation_noise · (range² + height²) /
//! height` (ground projection: an error in the elevation angle grows with the square of the
//! distance) and bearing noise; its confidence is `1 − 0.5 · range / max_range` (in (0.5, 1]);
//! an unseen one has `conf = 0` and `pos = 0`. False positives: in a frame without a ball (an
//! obstacle), with probability `false_ball` (`false_obstacle`) there is one at a random place
//! in the front camera's view. A robot that is not upright sees nothing.
//!
//! IMU (the `nbh_hal` attitude conventions): accelerometer in g, `a_x = −sin p + ẍ/g`,
//! `a_y = cos p · sin r + ÿ/g`; gyro in rad/s (roll rate, pitch rate); both with white noise
//! and a constant per-robot bias.
//!
//! Guarantees: sensor randomness comes from its own stream, so reading sensors never changes the
//! physics; readings are deterministic for a seed and the order of calls.

use nbh_runtime::Vec2;
use serde::{Deserialize, Serialize};

use crate::world::World;
use crate::world::robot_frame;

/// One perceived object.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Percept {
    /// Position in the robot frame, m.
    pub pos: Vec2,
    /// Confidence in [0, 1]; 0 means not seen.
    pub conf: f64,
}

/// Everything one robot's vision reports in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Percepts {
    pub ball: Percept,
    /// Ball velocity in the robot frame, m/s (0 when the ball is not seen).
    pub ball_velocity: Vec2,
    /// Centre of the goal the robot's team defends.
    pub own_goal: Percept,
    /// Centre of the goal the robot's team attacks.
    pub opponent_goal: Percept,
    /// Goal posts: own left, own right, opponent left, opponent right (left/right as seen by the
    /// goal's defender).
    pub goalposts: [Percept; 4],
    /// The nearest other robot or obstacle pole.
    pub obstacle: Percept,
    /// Field markers: own penalty mark, centre mark, opponent penalty mark.
    pub markers: [Percept; 3],
    /// Corner poles in field order (−x−y, −x+y, +x−y, +x+y); zero-confidence when the field has none.
    pub corner_poles: [Percept; 4],
    /// Landmark poles in field order: the one at −y, then the one at +y (`Field::landmarks`, whose
    /// `outer` gives each one's colour order); zero-confidence when the field has none.
    pub landmark_poles: [Percept; 2],
}

/// One IMU sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImuReading {
    /// Specific force (x, y) in the trunk frame, g.
    pub accel: Vec2,
    /// Angular velocity (roll rate, pitch rate), rad/s.
    pub gyro: Vec2,
}

const G: f64 = 9.81;

/// What a camera sample needs to know about the world (copied out, so the sensor stream can be
/// borrowed mutably).
struct View {
    pos: Vec2,
    theta: f64,
    /// `theta.sin_cos()`, once per frame instead of once per object.
    sin_cos: (f64, f64),
    gaze: f64,
    min_range: f64,
}

impl World {
    /// The percepts of `robot` now (all zero for an unknown or not upright robot). Consumes the
    /// sensor stream: call it once per camera frame.
    pub fn percepts(&mut self, robot: usize) -> Percepts {
        let mut out = Percepts::default();
        let Some(r) = self.robots.get(robot) else { return out };
        if !r.state.activity.upright() {
            return out;
        }
        let cam = &self.config.camera;
        let view = View {
            pos: r.state.pose.position(),
            theta: r.state.pose.theta,
            sin_cos: r.state.pose.theta.sin_cos(),
            gaze: r.state.gaze,
            min_range: crate::config::nearest_visible_ground(&self.config),
        };
        let team = r.state.team;
        let walking = r.gait_out.walking;
        let ball_range = if walking { cam.ball_range_walking } else { cam.ball_range };
        let (false_ball, false_obstacle) = (cam.false_ball, cam.false_obstacle);
        let (landmark, obstacle_range) = (cam.landmark_range, cam.obstacle_range);

        out.ball = self.sense(robot, &view, self.ball.pos, ball_range);
        if out.ball.conf > 0.0 {
            let v = robot_frame(self.ball.vel, view.theta);
            let s = self.config.camera.velocity_noise;
            out.ball_velocity = v + Vec2::new(self.sensor_rng.gauss(s), self.sensor_rng.gauss(s));
        }
        // Own and opponent follow the side the team plays on in this half.
        let own_end = self.defended_end(team);
        let own = self.field.goal_posts(own_end);
        let opp = self.field.goal_posts(own_end.other());
        let posts = [own[0].pos, own[1].pos, opp[0].pos, opp[1].pos];
        for (k, p) in posts.iter().enumerate() {
            out.goalposts[k] = self.sense(robot, &view, *p, landmark);
        }
        out.own_goal = self.sense(robot, &view, self.field.goal_centre(own_end), landmark);
        out.opponent_goal = self.sense(robot, &view, self.field.goal_centre(own_end.other()), landmark);

        let markers = [self.field.penalty_mark(own_end), Vec2::zeros(), self.field.penalty_mark(own_end.other())];
        for (k, m) in markers.iter().enumerate() {
            out.markers[k] = self.sense(robot, &view, *m, obstacle_range);
        }
        for k in 0..self.field.corner_count {
            let p = self.field.poles[k].pos;
            out.corner_poles[k] = self.sense(robot, &view, p, landmark);
        }
        for k in 0..self.field.landmarks.len() {
            let p = self.field.landmarks[k].pole.pos;
            out.landmark_poles[k] = self.sense(robot, &view, p, landmark);
        }

        // The nearest obstacle the cameras can see (in range, in a camera's field of view, not
        // hidden by a robot): other robots on the field and obstacle poles. (One out of view no
        // longer blanks the percept when a farther one is in view.)
        let mut nearest: Option<(f64, Vec2)> = None;
        let candidates = self.robots.iter().enumerate().filter(|&(j, o)| j != robot && o.state.activity.on_field());
        let robots = candidates.map(|(_, o)| o.state.pose.position());
        let poles = self.field.obstacle_poles().iter().map(|p| p.pos);
        for p in robots.chain(poles) {
            let d = (p - view.pos).norm();
            if nearest.is_none_or(|(best, _)| d < best) && self.in_view(robot, &view, p, obstacle_range) {
                nearest = Some((d, p));
            }
        }
        if let Some((_, p)) = nearest {
            out.obstacle = self.sense(robot, &view, p, obstacle_range);
        }
        // False positives last, their numbers drawn in every frame, so they shift nothing else.
        let ghost = self.false_positive(&view, false_ball, ball_range);
        if out.ball.conf == 0.0 {
            out.ball = ghost;
        }
        let ghost = self.false_positive(&view, false_obstacle, obstacle_range);
        if out.obstacle.conf == 0.0 {
            out.obstacle = ghost;
        }
        out
    }

    /// With probability `p`, a false detection at a uniformly random range (between the nearest
    /// visible ground and `max_range`) and bearing within the front camera's view; else nothing.
    /// Always draws three numbers.
    fn false_positive(&mut self, view: &View, p: f64, max_range: f64) -> Percept {
        let (seen, u_range, u_bearing) =
            (self.sensor_rng.chance(p), self.sensor_rng.uniform(), self.sensor_rng.uniform());
        let near = view.min_range.min(max_range);
        if !seen {
            return Percept::default();
        }
        let range = near + u_range * (max_range - near);
        let fov = self.config.camera.horizontal_fov;
        let bearing = view.gaze + self.config.camera.yaws[0] + (u_bearing - 0.5) * fov;
        Percept { pos: Vec2::new(range * bearing.cos(), range * bearing.sin()), conf: 1.0 - 0.5 * range / max_range }
    }

    /// One object at field position `p`, seen from `view` by robot `robot`.
    fn sense(&mut self, robot: usize, view: &View, p: Vec2, max_range: f64) -> Percept {
        let cam = &self.config.camera;
        let d = p - view.pos;
        // `robot_frame(d, view.theta)` with the frame's sine and cosine computed once.
        let (s, c) = view.sin_cos;
        let rel = Vec2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
        let range = rel.norm();
        // Draw the same numbers whatever the outcome, so one object's visibility does not shift
        // the noise of the others (the normal transforms run only for what is seen).
        let miss = self.sensor_rng.uniform();
        let range_noise = self.sensor_rng.gauss_deferred(1.0);
        let bearing_noise = self.sensor_rng.gauss_deferred(cam.bearing_noise);
        if miss < cam.miss_base + cam.miss_per_m * range || !self.in_view(robot, view, p, max_range) {
            return Percept::default();
        }
        let bearing = rel.y.atan2(rel.x);
        // Ground projection: an elevation error δ moves the point by δ · (d² + h²) / h.
        let h = cam.height;
        let sigma = cam.noise_base + cam.noise_per_m * range + cam.elevation_noise * (range * range + h * h) / h;
        let r = (range + sigma * range_noise.value()).max(0.0);
        let b = bearing + bearing_noise.value();
        Percept { pos: Vec2::new(r * b.cos(), r * b.sin()), conf: 1.0 - 0.5 * range / max_range }
    }

    /// Whether field position `p` lies where robot `robot`'s cameras can see it from `view`: within
    /// `max_range` (and beyond the cameras' nearest range), in a camera's field of view, and not
    /// hidden by another robot. Draws no random numbers (a percept's miss is [`Self::sense`]'s).
    fn in_view(&self, robot: usize, view: &View, p: Vec2, max_range: f64) -> bool {
        let cam = &self.config.camera;
        let d = p - view.pos;
        let (s, c) = view.sin_cos;
        let rel = Vec2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
        let range = rel.norm();
        if range > max_range || range < view.min_range {
            return false;
        }
        let bearing = rel.y.atan2(rel.x);
        let half = 0.5 * cam.horizontal_fov;
        let in_fov =
            cam.yaws.iter().any(|yaw| nbh_hal::body::gait::wrap_angle(bearing - view.gaze - yaw).abs() <= half);
        in_fov && !self.occluded(robot, view.pos, p)
    }

    /// True if another robot stands between `from` and `to`.
    fn occluded(&self, robot: usize, from: Vec2, to: Vec2) -> bool {
        let radius = self.config.robot.radius;
        let line = to - from;
        let length = line.norm();
        if length < 1e-9 {
            return false;
        }
        let dir = line / length;
        self.robots.iter().enumerate().any(|(j, o)| {
            if j == robot || !o.state.activity.on_field() {
                return false;
            }
            let c = o.state.pose.position() - from;
            let along = c.dot(&dir);
            // Only robots clearly in front of the object hide it (not the object robot itself).
            along > 0.0 && along < length - radius && (c - dir * along).norm() < radius
        })
    }

    /// The IMU of `robot` now (zero for an unknown index). Consumes the sensor stream.
    pub fn imu(&mut self, robot: usize) -> ImuReading {
        let Some(r) = self.robots.get(robot) else { return ImuReading::default() };
        let c = self.config.imu.clone();
        let (tilt, accel, rate) = (r.state.tilt, r.accel, r.tilt_rate);
        let (ab, gb) = (r.accel_bias, r.gyro_bias);
        let (roll, pitch) = (tilt.x, tilt.y);
        let clean = Vec2::new(-pitch.sin() + accel.x / G, pitch.cos() * roll.sin() + accel.y / G);
        let rng = &mut self.sensor_rng;
        let noise_a = Vec2::new(rng.gauss(c.accel_noise), rng.gauss(c.accel_noise));
        let noise_g = Vec2::new(rng.gauss(c.gyro_noise), rng.gauss(c.gyro_noise));
        ImuReading { accel: clean + ab + noise_a, gyro: rate + gb + noise_g }
    }
}
