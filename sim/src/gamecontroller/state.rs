//! The GameController state machine: initial → ready → set → playing → (goal → ready → set →
//! playing)* → finished at the end of each half; two halves with a break; the kick-off goes to
//! the team that conceded, and alternates between halves. The teams switch sides at half time:
//! home defends −x in the first half (and the break after it) and +x in the second.
//!
//! Guarantees: timing is counted in whole ticks (deterministic, no wall clock); the playing clock
//! runs only while playing; at most one transition per tick; robots may walk only in ready and
//! playing and kick or dive only in playing ([`GameState::may_walk`], [`GameState::may_kick`]).

use serde::{Deserialize, Serialize};

use crate::config::GameConfig;

pub use nbh_net::gamecontroller::GameState;

/// A side of the match. Home robots come first in the world's robot list; which goal a team
/// defends depends on the half ([`Game::defends_negative_x`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Team {
    #[default]
    Home,
    Away,
}

impl Team {
    /// 0 for home, 1 for away.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The other team.
    pub fn other(self) -> Team {
        match self {
            Team::Home => Team::Away,
            Team::Away => Team::Home,
        }
    }
}

/// A change of the game state (returned by [`Game::tick`] and [`Game::goal`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    pub from: GameState,
    pub to: GameState,
}

/// The state of the game: what the GameController knows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Game {
    state: GameState,
    first_half: bool,
    kick_off: Team,
    score: [u8; 2],
    /// Ticks spent in the current state.
    in_state: u64,
    /// Ticks of playing time left in this half.
    remaining: u64,
    over: bool,
    ticks: Ticks,
}

/// The configured durations in ticks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Ticks {
    dt: f64,
    half: u64,
    initial: u64,
    ready: u64,
    set: u64,
    break_: u64,
}

/// Seconds to whole ticks (rounded to nearest).
pub(crate) fn to_ticks(seconds: f64, dt: f64) -> u64 {
    (seconds / dt).round().max(0.0) as u64
}

impl Game {
    /// A game in initial, first half, home kicks off.
    pub fn new(config: &GameConfig, dt: f64) -> Game {
        let ticks = Ticks {
            dt,
            half: to_ticks(config.half_duration, dt),
            initial: to_ticks(config.initial_time, dt),
            ready: to_ticks(config.ready_time, dt),
            set: to_ticks(config.set_time, dt),
            break_: to_ticks(config.half_time_break, dt),
        };
        Game {
            state: GameState::Initial,
            first_half: true,
            kick_off: Team::Home,
            score: [0, 0],
            in_state: 0,
            remaining: ticks.half,
            over: false,
            ticks,
        }
    }

    /// The primary state.
    pub fn state(&self) -> GameState {
        self.state
    }

    /// True during the first half (and before it).
    pub fn first_half(&self) -> bool {
        self.first_half
    }

    /// True if `team` defends the goal at −x now: home in the first half and the break after it,
    /// away from the start of the second half (the teams switch sides at half time).
    pub fn defends_negative_x(&self, team: Team) -> bool {
        (team == Team::Home) == self.first_half
    }

    /// +1 if `team` attacks towards +x now, −1 if towards −x.
    pub fn attack_sign(&self, team: Team) -> f64 {
        if self.defends_negative_x(team) { 1.0 } else { -1.0 }
    }

    /// The team that defends the goal at −x now (listed first in the GameController's packet).
    pub fn negative_x_team(&self) -> Team {
        if self.first_half { Team::Home } else { Team::Away }
    }

    /// The team that kicks off next (or is kicking off).
    pub fn kick_off(&self) -> Team {
        self.kick_off
    }

    /// Goals of (home, away).
    pub fn score(&self) -> [u8; 2] {
        self.score
    }

    /// Seconds of playing time left in this half.
    pub fn secs_remaining(&self) -> f64 {
        self.remaining as f64 * self.ticks.dt
    }

    /// Seconds spent in the current state.
    pub fn secs_in_state(&self) -> f64 {
        self.in_state as f64 * self.ticks.dt
    }

    /// Both halves are played.
    pub fn over(&self) -> bool {
        self.over
    }

    /// Sets the state directly (a referee's button, or a technical challenge that starts in
    /// playing); the state timer restarts.
    pub fn set_state(&mut self, state: GameState) -> Option<Transition> {
        self.enter(state)
    }

    fn enter(&mut self, to: GameState) -> Option<Transition> {
        let from = self.state;
        self.state = to;
        self.in_state = 0;
        (from != to).then_some(Transition { from, to })
    }

    /// Advances one tick: counts the clock and makes the timed transitions.
    pub fn tick(&mut self) -> Option<Transition> {
        self.in_state += 1;
        let t = self.ticks;
        match self.state {
            GameState::Initial if self.in_state >= t.initial => self.enter(GameState::Ready),
            GameState::Ready if self.in_state >= t.ready => self.enter(GameState::Set),
            GameState::Set if self.in_state >= t.set => self.enter(GameState::Playing),
            GameState::Playing => {
                self.remaining = self.remaining.saturating_sub(1);
                if self.remaining == 0 {
                    self.over = !self.first_half;
                    self.enter(GameState::Finished)
                } else {
                    None
                }
            }
            GameState::Finished if !self.over && self.first_half && self.in_state >= t.break_ => {
                // Second half: the team that did not kick off the first half kicks off.
                self.first_half = false;
                self.kick_off = Team::Away;
                self.remaining = t.half;
                self.enter(GameState::Initial)
            }
            _ => None,
        }
    }

    /// A goal for `team` (counted only while playing): the other team kicks off after ready and set.
    pub fn goal(&mut self, team: Team) -> Option<Transition> {
        if self.state != GameState::Playing {
            return None;
        }
        let s = &mut self.score[team.index()];
        *s = s.saturating_add(1);
        self.kick_off = team.other();
        self.enter(GameState::Ready)
    }
}
