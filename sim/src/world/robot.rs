//! Robots: commands to motion. A walking robot is moved by its gait engine's odometry (so the
//! gait's speed and acceleration limits apply) with multiplicative noise; kicks, dives, falls,
//! get-ups and removals are timed activities; contacts between robots can make them fall.
//!
//! Guarantees: a robot moves only in ready and playing, and kicks or dives only in playing; a
//! kick starts only when the gait has stopped (else it is refused and counted); a fallen robot is
//! down for `fall_time + down_time + getup_time` and then walks again (event `GetUpDone`); a
//! removed robot re-enters after `removal_time` at its own half's touch line.

use std::f64::consts::FRAC_PI_2;

use nbh_hal::body::Side;
use nbh_hal::body::motions::MAX_KICK_YAW;
use nbh_runtime::{Pose2, Vec2, Vec3};

use super::types::{Activity, Dive, Event, Events, Kick, RobotCommand};
use super::{LEAVING_PENALTY, World};

/// Rotates a field-frame vector into a frame with heading `theta`.
pub(crate) fn to_local(v: Vec2, theta: f64) -> Vec2 {
    let (s, c) = theta.sin_cos();
    Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

/// Rotates a vector of a frame with heading `theta` into the field frame.
pub(crate) fn to_field(v: Vec2, theta: f64) -> Vec2 {
    let (s, c) = theta.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

fn wrap(a: f64) -> f64 {
    nbh_hal::body::gait::wrap_angle(a)
}

fn finite_or(x: f64, default: f64) -> f64 {
    if x.is_finite() { x } else { default }
}

impl World {
    pub(crate) fn step_robot(&mut self, i: usize, command: &RobotCommand, events: &mut Events) {
        let state = self.game.state();
        let timing = self.timing;
        let dt = self.config.dt;
        let old_velocity = self.robots[i].state.velocity;
        let old_tilt = self.robots[i].state.tilt;
        let activity = self.robots[i].state.activity;
        let mut next = activity;
        let mut moved = false;
        // Set when the robot loses balance by itself (walking, turning, kicking): towards where.
        let mut falls: Option<Vec2> = None;
        match activity {
            Activity::Walking => {
                if !state.may_walk() {
                    // Frozen: stand still at once. Asking to move here is what GC compliance counts.
                    let wants = command.walk != Vec3::zeros() || command.kick.is_some() || command.dive.is_some();
                    let r = &mut self.robots[i];
                    r.state.illegal_motion_ticks += u64::from(wants && state == crate::GameState::Set);
                    r.gait = self.gait_template;
                    r.gait_out = Default::default();
                } else if let Some(dive) = command.dive.filter(|_| state.may_kick()) {
                    next = Activity::Diving { elapsed: 0, dive };
                    self.robots[i].lying = match dive {
                        Dive::Left => Vec2::new(-FRAC_PI_2, 0.0),
                        Dive::Right => Vec2::new(FRAC_PI_2, 0.0),
                        Dive::Bend => Vec2::zeros(),
                    };
                    events.push(Event::DiveStarted { robot: i, dive });
                } else if let Some(kick) = command.kick.filter(|_| state.may_kick()) {
                    if self.robots[i].gait_out.walking {
                        self.robots[i].state.kicks_refused += 1;
                        falls = self.walk(i, command);
                        moved = true;
                    } else {
                        let kick = Kick {
                            leg: kick.leg,
                            strength: finite_or(kick.strength, 0.0).clamp(0.0, 1.0),
                            yaw: finite_or(kick.yaw, 0.0).clamp(-MAX_KICK_YAW, MAX_KICK_YAW),
                        };
                        next = Activity::Kicking { elapsed: 0, kick, struck: false };
                    }
                } else {
                    falls = self.walk(i, command);
                    moved = true;
                }
            }
            Activity::Kicking { elapsed, kick, struck } => {
                let mut struck = struck;
                if !struck && elapsed + 1 >= timing.kick_contact {
                    self.strike(i, kick, events);
                    struck = true;
                    // Drawn for every kick, whatever the outcome; it falls forward, after the foot.
                    if self.rng.chance(self.config.contact.kick_fall_chance) {
                        let theta = self.robots[i].state.pose.theta;
                        falls = Some(Vec2::new(theta.cos(), theta.sin()));
                    }
                }
                next = if elapsed + 1 >= timing.kick {
                    Activity::Walking
                } else {
                    Activity::Kicking { elapsed: elapsed + 1, kick, struck }
                };
            }
            Activity::Diving { elapsed, dive } => {
                let total = if dive == Dive::Bend { timing.bend } else { timing.dive };
                let lying = self.robots[i].lying;
                self.robots[i].state.tilt = lying * (f64::from(elapsed + 1) / f64::from(total)).min(1.0);
                next = if elapsed + 1 < total {
                    Activity::Diving { elapsed: elapsed + 1, dive }
                } else if dive == Dive::Bend {
                    Activity::Walking
                } else {
                    Activity::Down { elapsed: 0 }
                };
            }
            Activity::Falling { elapsed } => {
                let lying = self.robots[i].lying;
                self.robots[i].state.tilt = lying * (f64::from(elapsed + 1) / f64::from(timing.fall)).min(1.0);
                next = if elapsed + 1 < timing.fall {
                    Activity::Falling { elapsed: elapsed + 1 }
                } else {
                    Activity::Down { elapsed: 0 }
                };
            }
            Activity::Down { elapsed } => {
                next = if elapsed + 1 < timing.down.max(1) {
                    Activity::Down { elapsed: elapsed + 1 }
                } else {
                    Activity::GettingUp { elapsed: 0 }
                };
            }
            Activity::GettingUp { elapsed } => {
                let lying = self.robots[i].lying;
                self.robots[i].state.tilt = lying * (1.0 - f64::from(elapsed + 1) / f64::from(timing.getup)).max(0.0);
                next = if elapsed + 1 < timing.getup {
                    Activity::GettingUp { elapsed: elapsed + 1 }
                } else {
                    events.push(Event::GetUpDone { robot: i });
                    Activity::Walking
                };
            }
            Activity::Removed { left } => {
                if left == 0 {
                    self.re_enter(i);
                    events.push(Event::ReEntered { robot: i });
                    next = Activity::Walking;
                } else {
                    next = Activity::Removed { left: left - 1 };
                }
            }
        }
        let template = self.gait_template;
        let r = &mut self.robots[i];
        if !moved {
            r.state.velocity = Vec3::zeros();
            if next != activity && next == Activity::Walking {
                // Motions end standing: the gait starts again from its standing pose.
                r.gait = template;
                r.gait_out = Default::default();
            }
        }
        r.state.activity = next;
        if let Some(towards) = falls {
            // The robot falls forward along `towards`: as if pushed from behind.
            self.fall(i, -towards, events);
        }
        let r = &mut self.robots[i];
        let dv = r.state.velocity - old_velocity;
        r.accel = to_local(Vec2::new(dv.x, dv.y) / dt, r.state.pose.theta);
        r.tilt_rate = (r.state.tilt - old_tilt) / dt;
    }

    /// One gait step and the robot's resulting motion. Returns the direction (field frame) the
    /// robot falls towards when the step made it lose balance (walking fast or turning).
    fn walk(&mut self, i: usize, command: &RobotCommand) -> Option<Vec2> {
        let dt = self.config.dt;
        let (odometry_noise, heading_noise) = (self.config.robot.odometry_noise, self.config.robot.heading_noise);
        let (walk_rate, turn_rate) =
            (self.config.contact.walk_falls_per_minute, self.config.contact.turn_falls_per_minute);
        let rng = &mut self.rng;
        let r = &mut self.robots[i];
        let p = *r.gait.0.params();
        let gaze = finite_or(command.gaze, 0.0).clamp(-p.max_twist, p.max_twist);
        r.state.gaze += (gaze - r.state.gaze).clamp(-p.twist_rate * dt, p.twist_rate * dt);
        let out = r.gait.0.step(command.walk, command.gaze, Vec2::zeros());
        r.gait_out = out;
        let o = out.odometry;
        r.odometry = nbh_hal::body::odometry::compose(r.odometry, o);
        // Draw every number on every step, so the stream does not depend on the motion.
        let noise = [rng.gauss(odometry_noise), rng.gauss(odometry_noise), rng.gauss(odometry_noise)];
        let heading = rng.gauss(heading_noise) * f64::from(u8::from(out.walking));
        let lose_balance = rng.uniform();
        let d = Vec2::new(o.x * (1.0 + noise[0]), o.y * (1.0 + noise[1]));
        let dtheta = o.theta * (1.0 + noise[2]) + heading;
        let pose = r.state.pose;
        let step = to_field(d, pose.theta);
        r.state.pose = Pose2::new(pose.x + step.x, pose.y + step.y, wrap(pose.theta + dtheta));
        r.state.velocity = Vec3::new(step.x / dt, step.y / dt, dtheta / dt);
        // Falls without a contact: the rate grows with the square of the speed's and the turn
        // rate's shares of the gait's limits.
        let v = out.velocity;
        let speed = (v.x.abs() / p.max_vx).max(v.y.abs() / p.max_vy).min(1.0);
        let turn = (v.z.abs() / p.max_vtheta).min(1.0);
        let chance = dt / 60.0 * (walk_rate * speed * speed + turn_rate * turn * turn);
        (lose_balance < chance).then(|| {
            // Walking it falls the way it walks; turning, to the side it turns away from.
            let towards = if speed >= turn { Vec2::new(v.x, v.y) } else { Vec2::new(0.0, -v.z) };
            let towards = if towards.norm() > 0.0 { towards } else { Vec2::new(1.0, 0.0) };
            to_field(towards, pose.theta)
        })
    }

    /// The kick's foot meets (or misses) the ball.
    fn strike(&mut self, i: usize, kick: Kick, events: &mut Events) {
        let k = &self.config.kick;
        let pose = self.robots[i].state.pose;
        let rel = to_local(self.ball.pos - pose.position(), pose.theta);
        let foot = if kick.leg == Side::Left { k.foot_offset } else { -k.foot_offset };
        let offset = (rel.y - foot) / k.tolerance;
        if !(rel.x > 0.0 && rel.x <= k.reach && offset.abs() <= 1.0) {
            events.push(Event::KickMissed { robot: i });
            return;
        }
        // A ball met off-centre goes off to its side and loses speed.
        let quality = 1.0 - 0.5 * offset * offset;
        let speed = (k.min_speed + kick.strength * (k.max_speed - k.min_speed))
            * quality
            * (1.0 + self.rng.gauss(k.speed_noise)).max(0.0);
        let direction = pose.theta + kick.yaw + offset * k.max_deflection + self.rng.gauss(k.angle_noise);
        let speed = speed.min(self.config.ball.max_speed);
        self.ball.vel = Vec2::new(direction.cos(), direction.sin()) * speed;
        self.touched(i);
        events.push(Event::Kick { robot: i, speed });
    }

    /// A removed robot comes back at its own half's touch line, on the side away from the ball.
    fn re_enter(&mut self, i: usize) {
        let f = &self.field;
        let s = self.game.attack_sign(self.robots[i].state.team);
        let side = if self.ball.pos.y > 0.0 { -1.0 } else { 1.0 };
        let pose = Pose2::new(-s * 0.5 * f.half_length, side * f.half_width, -side * FRAC_PI_2);
        self.place_robot(i, pose);
        self.robots[i].penalty = 0;
    }

    /// Robot–robot contacts (with falls at contact onset), robot–pole contacts, and robots that
    /// leave the field.
    pub(crate) fn robot_contacts(&mut self, events: &mut Events) {
        let radius = self.config.robot.radius;
        let c = self.config.contact.clone();
        let n = self.robots.len();
        for a in 0..n {
            for b in a + 1..n {
                let (ra, rb) = (&self.robots[a].state, &self.robots[b].state);
                if !ra.activity.on_field() || !rb.activity.on_field() {
                    self.robots[a].contacts &= !(1 << b);
                    self.robots[b].contacts &= !(1 << a);
                    continue;
                }
                let delta = rb.pose.position() - ra.pose.position();
                let d = delta.norm();
                if d >= 2.0 * radius {
                    // The push below leaves pushing robots exactly touching; a contact ends only
                    // when they have really separated, so it is judged once, at its onset.
                    if d >= 2.0 * radius + c.release_gap {
                        self.robots[a].contacts &= !(1 << b);
                        self.robots[b].contacts &= !(1 << a);
                    }
                    continue;
                }
                let normal = if d > 1e-9 { delta / d } else { Vec2::new(1.0, 0.0) };
                let va = Vec2::new(ra.velocity.x, ra.velocity.y);
                let vb = Vec2::new(rb.velocity.x, rb.velocity.y);
                let closing = (va - vb).dot(&normal).max(0.0);
                let push = normal * (0.5 * (2.0 * radius - d));
                self.robots[a].state.pose.x -= push.x;
                self.robots[a].state.pose.y -= push.y;
                self.robots[b].state.pose.x += push.x;
                self.robots[b].state.pose.y += push.y;
                if self.robots[a].contacts & (1 << b) == 0 {
                    self.robots[a].contacts |= 1 << b;
                    self.robots[b].contacts |= 1 << a;
                    let p = (closing - c.safe_speed) * c.fall_per_speed;
                    // Both draws happen on every contact onset, whatever the outcome.
                    let falls = [self.rng.chance(p), self.rng.chance(p)];
                    for (robot, falls, towards) in [(a, falls[0], normal), (b, falls[1], -normal)] {
                        if falls && self.robots[robot].state.activity.upright() {
                            self.fall(robot, towards, events);
                        }
                    }
                }
            }
        }
        // Until the kick-off is in play (ball touched, or its time is up).
        if self.last_touch.is_some() || self.game.state() != crate::GameState::Playing {
            self.kick_off_until = None;
        }
        if self.kick_off_until.is_some_and(|until| self.tick >= until) {
            self.kick_off_until = None;
        }
        let keep_out = self.kick_off_until.map(|_| self.field.centre_circle_radius + radius);
        for i in 0..n {
            if !self.robots[i].state.activity.on_field() {
                continue;
            }
            let mut p = self.robots[i].state.pose.position();
            for pole in self.field.posts.iter().chain(self.field.poles.iter()) {
                let delta = p - pole.pos;
                let d = delta.norm();
                let min = radius + pole.radius;
                if d < min {
                    let normal = if d > 1e-9 { delta / d } else { Vec2::new(1.0, 0.0) };
                    p = pole.pos + normal * min;
                }
            }
            let kept_out = self.referee.keep_out_both || self.robots[i].state.team != self.game.kick_off();
            if let Some(keep_out) = keep_out.filter(|_| kept_out) {
                // The team that does not kick off (both teams at a dropped ball) waits at the
                // centre circle's edge.
                let d = p.norm();
                if d < keep_out {
                    let own_half = Vec2::new(-self.game.attack_sign(self.robots[i].state.team), 0.0);
                    p = if d > 1e-9 { p / d } else { own_half } * keep_out;
                }
            }
            let f = &self.field;
            p.x = p.x.clamp(-f.half_length - f.border, f.half_length + f.border);
            p.y = p.y.clamp(-f.half_width - f.border, f.half_width + f.border);
            self.robots[i].state.pose.x = p.x;
            self.robots[i].state.pose.y = p.y;
            if !self.field.inside(p, self.config.game.leave_margin) {
                self.robots[i].state.activity = Activity::Removed { left: self.timing.removal };
                self.robots[i].penalty = LEAVING_PENALTY;
                self.robots[i].contacts = 0;
                events.push(Event::Removed { robot: i });
            }
        }
    }

    /// Robot `i` loses balance towards `towards` (field frame): it falls on the side it was hit
    /// from, front or back, or sideways.
    pub(crate) fn fall(&mut self, i: usize, towards: Vec2, events: &mut Events) {
        let r = &mut self.robots[i];
        let local = to_local(towards, r.state.pose.theta);
        // Pushed from the direction of `towards`: it falls away from the contact.
        r.lying = if local.x.abs() >= local.y.abs() {
            Vec2::new(0.0, -FRAC_PI_2 * local.x.signum())
        } else {
            Vec2::new(FRAC_PI_2 * local.y.signum(), 0.0)
        };
        r.state.activity = Activity::Falling { elapsed: 0 };
        r.state.velocity = Vec3::zeros();
        events.push(Event::Fall { robot: i });
    }
}
