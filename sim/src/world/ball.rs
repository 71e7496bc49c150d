//! Ball physics: goalie blocks, rolling friction, bounces off poles and robots, goals and balls
//! out of play.
//!
//! Friction is a constant deceleration `a` applied before the position update (semi-implicit
//! Euler), so a ball rolling at v stops after ⌈v/(a·Δt)⌉ steps, having travelled at most
//! v²/(2a) + v·Δt/2 (tested). Bounces reflect the normal component of the velocity relative to
//! the obstacle, scaled by the restitution, and push the ball out of the overlap.
//!
//! Guarantees: the ball never ends a step inside a pole or an upright robot; goals and outs are
//! judged only while playing, on the ball wholly over the line; a ball out of play is placed back
//! inside the field and stopped.

use nbh_runtime::Vec2;

use super::World;
use super::robot::{to_field, to_local};
use super::types::{Activity, BallState, Dive, Event, Events};
use crate::field::Crossing;
use crate::gamecontroller::GameState;

impl World {
    pub(crate) fn step_ball(&mut self, events: &mut Events) {
        self.blocks(events);
        let b = self.config.ball.clone();
        let dt = self.config.dt;
        let mut ball = self.ball;
        let speed = ball.vel.norm();
        if speed > 0.0 {
            let slower = (speed.min(b.max_speed) - b.friction * dt).max(0.0);
            ball.vel *= if slower < b.stop_speed { 0.0 } else { slower / speed };
        }
        ball.pos += ball.vel * dt;
        for pole in self.field.posts.iter().chain(self.field.poles.iter()) {
            bounce(&mut ball, pole.pos, Vec2::zeros(), pole.radius + b.radius, b.post_restitution);
        }
        let radius = self.config.robot.radius + b.radius;
        // Bit i: robot i touched the ball in this step (at most 22 robots).
        let mut touches = 0u32;
        for (i, r) in self.robots.iter().enumerate() {
            if !r.state.activity.upright() {
                continue;
            }
            let v = Vec2::new(r.state.velocity.x, r.state.velocity.y);
            if bounce(&mut ball, r.state.pose.position(), v, radius, b.robot_restitution) {
                touches |= 1 << i;
            }
        }
        self.ball = ball;
        for i in 0..self.robots.len() {
            if touches & (1 << i) != 0 {
                self.touched(i);
            }
        }
        self.judge(events);
    }

    /// Diving and bending goalies stop a ball that comes at the region they cover.
    fn blocks(&mut self, events: &mut Events) {
        let d = self.config.dive.clone();
        let r = self.config.ball.radius;
        let mut blocked = 0u32;
        for (i, robot) in self.robots.iter().enumerate() {
            let Activity::Diving { elapsed, dive } = robot.state.activity else { continue };
            if elapsed < self.timing.cover {
                continue;
            }
            let pose = robot.state.pose;
            let rel = to_local(self.ball.pos - pose.position(), pose.theta);
            let (y0, y1) = match dive {
                Dive::Left => (0.0, d.reach),
                Dive::Right => (-d.reach, 0.0),
                Dive::Bend => (-d.bend_half_width, d.bend_half_width),
            };
            let inside = rel.x.abs() <= d.half_depth + r && rel.y >= y0 - r && rel.y <= y1 + r;
            let mut vel = to_local(self.ball.vel, pose.theta);
            if inside && vel.x < 0.0 {
                vel = Vec2::new(-vel.x * d.restitution, vel.y * d.restitution);
                let front = Vec2::new(d.half_depth + r, rel.y);
                self.ball =
                    BallState { pos: pose.position() + to_field(front, pose.theta), vel: to_field(vel, pose.theta) };
                blocked |= 1 << i;
                events.push(Event::Blocked { robot: i });
            }
        }
        for i in 0..self.robots.len() {
            if blocked & (1 << i) != 0 {
                self.touched(i);
            }
        }
    }

    /// Goals and balls out of play.
    fn judge(&mut self, events: &mut Events) {
        let r = self.config.ball.radius;
        let crossing = self.field.crossing(self.ball.pos, r);
        if crossing == Crossing::InPlay {
            return;
        }
        if self.game.state() != GameState::Playing {
            // Outside play the ball goes back to the centre mark.
            self.ball = BallState::default();
            return;
        }
        let at = self.ball.pos;
        let f = &self.field;
        let inset = self.config.ball.replace_inset;
        let placed = match crossing {
            Crossing::Goal(end) => {
                // A goal for the team attacking that end (which one depends on the half).
                let team = self.defender(end).other();
                if self.goal_disallowed() {
                    self.disallow_goal(team, end, at, events);
                    return;
                }
                events.push(Event::Goal { team });
                if let Some(t) = self.game.goal(team) {
                    self.on_transition(t, events);
                }
                return;
            }
            Crossing::TouchLine => Vec2::new(
                at.x.clamp(-f.half_length + inset, f.half_length - inset),
                at.y.signum() * (f.half_width - inset),
            ),
            Crossing::GoalLine(end) => {
                let defender = self.defender(end);
                let x = at.x.signum() * (f.half_length - inset);
                if self.last_touch.map(|i| self.robots[i].state.team) == Some(defender) {
                    // Corner kick for the attackers.
                    Vec2::new(x, at.y.signum() * (f.half_width - inset))
                } else {
                    // Goal kick: in front of the goal, on the side the ball left.
                    self.goal_kick_spot(end, at)
                }
            }
            Crossing::InPlay => return,
        };
        self.ball = BallState { pos: placed, vel: Vec2::zeros() };
        self.last_touch = None;
        events.push(Event::BallOut { at, placed });
    }
}

/// Bounces `ball` off a circle at `centre` moving with `vel`; `reach` is the sum of the radii.
/// Returns true on contact.
fn bounce(ball: &mut BallState, centre: Vec2, vel: Vec2, reach: f64, restitution: f64) -> bool {
    let delta = ball.pos - centre;
    let d = delta.norm();
    if d >= reach {
        return false;
    }
    let normal = if d > 1e-9 { delta / d } else { Vec2::new(1.0, 0.0) };
    ball.pos = centre + normal * reach;
    let relative = ball.vel - vel;
    let vn = relative.dot(&normal);
    if vn < 0.0 {
        ball.vel -= normal * ((1.0 + restitution) * vn);
    }
    true
}
