//! The referee's rules that keep a game honest and moving: touches of the ball, the kick-off
//! shot that may not score, and the dropped ball that restarts a stalled game.
//!
//! - **Touches.** Every touch (a kick that meets the ball, a bounce off an upright robot, a
//!   goalie's block) goes through [`World::touched`], which keeps the last toucher, the ticks
//!   since the last touch and the kick-off shot.
//! - **Kick-off shot.** After a kick-off (set → playing) the first robot to touch the ball, while
//!   the ball is not wholly outside the centre circle, takes the kick-off shot. The shot ends
//!   when another robot touches the ball, or when the same robot touches it again once the ball
//!   has wholly left the circle. A goal while it lasts does not count: it is a goal kick for the
//!   defending team ([`Event::NoGoal`]). The first toucher may be of either team: when the
//!   kicking team leaves the ball alone for `game.kick_off_time`, the other team's first touch of
//!   the ball on the centre mark is the kick-off shot alike (docs/sim.md says why).
//! - **Stall.** When nobody has touched the ball for `game.stall_time` of playing time, the
//!   referee drops the ball on the centre mark ([`Event::DropBall`]), and both teams keep out of
//!   the centre circle for `game.kick_off_time` (the kick-off's keep-out, for both teams).
//!   [`World::stalled_time`] sums the playing time in stretches of at least
//!   [`STALL_REPORT_SECONDS`] without a touch, counting each such stretch whole.
//!
//! Guarantees: no random draws (the rules never shift the seeded streams); counters only grow
//! within a game; the ball after a drop or a disallowed goal is at rest inside the field.

use nbh_runtime::Vec2;

use super::World;
use super::types::{BallState, Event, Events};
use crate::field::End;

/// A stretch without a touch counts as stalled once it lasts this long, s.
pub const STALL_REPORT_SECONDS: f64 = 20.0;

/// The referee's counters and the state of the kick-off shot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Referee {
    /// Playing ticks since the last touch or restart.
    pub untouched: u64,
    /// Playing ticks in stretches of at least [`STALL_REPORT_SECONDS`] without a touch.
    pub stalled: u64,
    pub drop_balls: u32,
    /// Goals that did not count, per team that would have scored.
    pub disallowed: [u32; 2],
    /// The ball has not been touched since the kick-off.
    pub kick_off_fresh: bool,
    /// The robot taking the kick-off shot, while it lasts.
    pub kick_off_shot: Option<usize>,
    /// The keep-out of the centre circle applies to both teams (a dropped ball).
    pub keep_out_both: bool,
}

impl World {
    /// Robot `i` touched the ball.
    pub(crate) fn touched(&mut self, i: usize) {
        self.last_touch = Some(i);
        self.referee.untouched = 0;
        let in_circle = self.ball.pos.norm() < self.field.centre_circle_radius + self.config.ball.radius;
        let r = &mut self.referee;
        if r.kick_off_fresh {
            r.kick_off_fresh = false;
            r.kick_off_shot = in_circle.then_some(i);
        } else if r.kick_off_shot.is_some_and(|j| j != i || !in_circle) {
            r.kick_off_shot = None;
        }
    }

    /// A kick-off starts (set → playing): the ball is fresh and untouched.
    pub(crate) fn kick_off_starts(&mut self) {
        self.referee.kick_off_fresh = true;
        self.referee.kick_off_shot = None;
        self.referee.keep_out_both = false;
        self.referee.untouched = 0;
    }

    /// True while a goal would come straight from the kick-off shot (and not count).
    pub(crate) fn goal_disallowed(&self) -> bool {
        self.referee.kick_off_shot.is_some()
    }

    /// The goal `team` would have scored into `end` does not count: a goal kick for the defenders.
    pub(crate) fn disallow_goal(&mut self, team: crate::Team, end: End, at: Vec2, events: &mut Events) {
        self.referee.disallowed[team.index()] += 1;
        let placed = self.goal_kick_spot(end, at);
        self.restart_at(placed);
        events.push(Event::NoGoal { team, placed });
    }

    /// The goal kick's spot: 1 m in front of `end`'s goal line, on the side the ball left.
    pub(crate) fn goal_kick_spot(&self, end: End, at: Vec2) -> Vec2 {
        let f = &self.field;
        let inset = self.config.ball.replace_inset;
        Vec2::new(end.sign() * (f.half_length - 1.0), at.y.signum() * f.half_goal_width.min(f.half_width - inset))
    }

    /// The ball is put at rest at `pos` by the referee: untouched, no kick-off shot.
    fn restart_at(&mut self, pos: Vec2) {
        self.ball = BallState { pos, vel: Vec2::zeros() };
        self.last_touch = None;
        self.referee.untouched = 0;
        self.referee.kick_off_fresh = false;
        self.referee.kick_off_shot = None;
    }

    /// One playing tick of the stall rule, after the ball moved.
    pub(crate) fn stall_rule(&mut self, events: &mut Events) {
        let r = &mut self.referee;
        r.untouched += 1;
        let report = self.timing.stall_report;
        if r.untouched == report {
            r.stalled += report;
        } else if r.untouched > report {
            r.stalled += 1;
        }
        if r.untouched >= self.timing.stall {
            r.drop_balls += 1;
            self.restart_at(Vec2::zeros());
            self.referee.keep_out_both = true;
            self.kick_off_until = Some(self.tick + self.timing.kick_off);
            events.push(Event::DropBall);
        }
    }

    /// Seconds of playing time since the ball was last touched (or put back by the referee).
    pub fn untouched_time(&self) -> f64 {
        self.referee.untouched as f64 * self.config.dt
    }

    /// Playing seconds in stretches of at least [`STALL_REPORT_SECONDS`] without a touch.
    pub fn stalled_time(&self) -> f64 {
        self.referee.stalled as f64 * self.config.dt
    }

    /// Balls dropped because nobody touched the ball for `game.stall_time`.
    pub fn drop_balls(&self) -> u32 {
        self.referee.drop_balls
    }

    /// Goals that did not count (straight from the kick-off shot), of (home, away).
    pub fn disallowed_goals(&self) -> [u32; 2] {
        self.referee.disallowed
    }
}
