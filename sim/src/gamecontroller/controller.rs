//! The headless GameController's referee: the game state machine ([`Game`]) with the referee's
//! commands (start, goal, penalize, unpenalize, next state) and the control message it
//! broadcasts. The `nbh gamecontroller` command drives it with a wall clock and UDP; tests drive
//! it with logical ticks.
//!
//! Initial waits for `start` (as a referee starts each half); ready, set, playing and the
//! half-time break then run on the clock as in [`Game`]. A penalty is the HSL pick-up (code 5)
//! with 30 s shown counting down; the robot stays penalized until `unpenalize`.
//!
//! Guarantees: deterministic in ticks; a command that does not apply now is refused with a
//! message that says why and changes nothing; [`Command::parse`] never panics and names what it
//! expected.

use super::packet::{KICKING_TEAM_NONE, PLAYERS, Packet, RobotInfo, TeamInfo};
use super::state::{Game, GameState, Team, Transition};
use crate::config::GameConfig;

/// The penalty code `penalize` gives (HSL `PENALTY_PICK_UP`).
pub const PENALTY_PICK_UP: u8 = 5;
/// Seconds a penalty shows before the robot may return.
pub const PENALTY_SECONDS: f64 = 30.0;

/// A referee's command (one line on the GameController's standard input).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Initial → ready.
    Start,
    /// A goal for the team.
    Goal(Team),
    Penalize(Team, u8),
    Unpenalize(Team, u8),
    /// The next primary state (initial → ready → set → playing → finished).
    Next,
    /// Print the state.
    Status,
    Quit,
}

/// What the command language accepts, for error messages.
pub const COMMANDS: &str =
    "start | goal TEAM | penalize TEAM PLAYER | unpenalize TEAM PLAYER | next | status | quit (TEAM: its number)";

impl Command {
    /// Parses one line; `teams` are the (home, away) team numbers a TEAM may name.
    pub fn parse(line: &str, teams: [u8; 2]) -> Result<Command, String> {
        let words: Vec<&str> = line.split_whitespace().take(4).collect();
        let team = |word: Option<&&str>| -> Result<Team, String> {
            let word =
                word.ok_or_else(|| format!("`{line}` names no team; teams are {} and {}", teams[0], teams[1]))?;
            match word.parse::<u8>() {
                Ok(n) if n == teams[0] => Ok(Team::Home),
                Ok(n) if n == teams[1] => Ok(Team::Away),
                _ => Err(format!("`{word}` is not a team of this game; teams are {} and {}", teams[0], teams[1])),
            }
        };
        let player = |word: Option<&&str>| -> Result<u8, String> {
            let word = word.ok_or_else(|| format!("`{line}` names no player (1 to {PLAYERS})"))?;
            match word.parse::<u8>() {
                Ok(n) if (1..=PLAYERS as u8).contains(&n) => Ok(n),
                _ => Err(format!("`{word}` is not a player number (1 to {PLAYERS})")),
            }
        };
        let arity = |n: usize, command: Command| {
            if words.len() == n { Ok(command) } else { Err(format!("`{line}`: too many words; commands: {COMMANDS}")) }
        };
        match words.first().copied() {
            Some("start") => arity(1, Command::Start),
            Some("next") => arity(1, Command::Next),
            Some("status") => arity(1, Command::Status),
            Some("quit") => arity(1, Command::Quit),
            Some("goal") => arity(2, Command::Goal(team(words.get(1))?)),
            Some("penalize") => arity(3, Command::Penalize(team(words.get(1))?, player(words.get(2))?)),
            Some("unpenalize") => arity(3, Command::Unpenalize(team(words.get(1))?, player(words.get(2))?)),
            Some(other) => Err(format!("unknown command `{other}`; commands: {COMMANDS}")),
            None => Err(format!("an empty line; commands: {COMMANDS}")),
        }
    }
}

/// The game, the penalties and the broadcast counter of one headless GameController.
#[derive(Clone, Debug)]
pub struct Controller {
    game: Game,
    config: GameConfig,
    dt: f64,
    players: u8,
    /// Ticks of penalty shown left, by team (home, away) and player − 1; `None`: not penalized.
    penalties: [[Option<u64>; PLAYERS]; 2],
    packet_number: u8,
}

impl Controller {
    /// A game with `config`'s team numbers and durations, ticked every `dt` seconds.
    pub fn new(config: &GameConfig, dt: f64, players: u8) -> Controller {
        let mut config = config.clone();
        // Initial waits for the referee's `start`.
        config.initial_time = f64::MAX;
        Controller {
            game: Game::new(&config, dt),
            config,
            dt,
            players,
            penalties: [[None; PLAYERS]; 2],
            packet_number: 0,
        }
    }

    /// The state machine.
    pub fn game(&self) -> &Game {
        &self.game
    }

    /// The team numbers (home, away).
    pub fn teams(&self) -> [u8; 2] {
        self.config.team_numbers
    }

    /// One tick of the clock.
    pub fn tick(&mut self) -> Option<Transition> {
        for slot in self.penalties.iter_mut().flatten().flatten() {
            *slot = slot.saturating_sub(1);
        }
        self.game.tick()
    }

    /// Applies a referee command (`Status` and `Quit` change nothing).
    pub fn apply(&mut self, command: Command) -> Result<Option<Transition>, String> {
        let state = self.game.state();
        match command {
            Command::Start if state == GameState::Initial => Ok(self.game.set_state(GameState::Ready)),
            Command::Start => Err(format!("`start` starts a half from initial; the game is in {}", state.label())),
            Command::Goal(team) if state == GameState::Playing => Ok(self.game.goal(team)),
            Command::Goal(_) => Err(format!("a goal counts only while playing; the game is in {}", state.label())),
            Command::Next => {
                let next = match state {
                    GameState::Initial => GameState::Ready,
                    GameState::Ready => GameState::Set,
                    GameState::Set => GameState::Playing,
                    GameState::Playing => GameState::Finished,
                    GameState::Finished => return Err("the half is finished; the break runs on its own".into()),
                };
                Ok(self.game.set_state(next))
            }
            Command::Penalize(team, player) => {
                let slot = &mut self.penalties[team.index()][usize::from(player - 1)];
                if slot.is_some() {
                    return Err(format!("player {player} of team {} is penalized already", self.number(team)));
                }
                *slot = Some((PENALTY_SECONDS / self.dt).round() as u64);
                Ok(None)
            }
            Command::Unpenalize(team, player) => match self.penalties[team.index()][usize::from(player - 1)].take() {
                Some(_) => Ok(None),
                None => Err(format!("player {player} of team {} is not penalized", self.number(team))),
            },
            Command::Status | Command::Quit => Ok(None),
        }
    }

    fn number(&self, team: Team) -> u8 {
        self.config.team_numbers[team.index()]
    }

    /// The control message to broadcast now; each call counts one broadcast.
    pub fn packet(&mut self) -> Packet {
        let g = &self.game;
        let order = [g.negative_x_team(), g.negative_x_team().other()];
        let mut teams = [TeamInfo::default(); 2];
        for (info, team) in teams.iter_mut().zip(order) {
            let t = team.index();
            info.team_number = self.config.team_numbers[t];
            info.field_player_colour = t as u8;
            info.goalkeeper_colour = 2 + t as u8;
            info.goalkeeper = 1;
            info.score = g.score()[t];
            info.message_budget = u16::MAX;
            for (record, penalty) in info.players.iter_mut().zip(&self.penalties[t]) {
                if let Some(left) = penalty {
                    let secs = (*left as f64 * self.dt).ceil().min(255.0) as u8;
                    *record =
                        RobotInfo { penalty: PENALTY_PICK_UP, secs_till_unpenalised: secs, ..RobotInfo::default() };
                }
            }
        }
        let secondary = match g.state() {
            GameState::Ready => self.config.ready_time - g.secs_in_state(),
            GameState::Set => self.config.set_time - g.secs_in_state(),
            _ => 0.0,
        };
        let kicking_team = match g.state() {
            GameState::Finished => KICKING_TEAM_NONE,
            _ => self.config.team_numbers[g.kick_off().index()],
        };
        let packet = Packet {
            packet_number: self.packet_number,
            players_per_team: self.players,
            competition_type: 0,
            stopped: false,
            game_phase: 0,
            state: g.state(),
            set_play: 0,
            first_half: g.first_half(),
            kicking_team,
            secs_remaining: g.secs_remaining().ceil().min(f64::from(i16::MAX)) as i16,
            secondary_time: secondary.max(0.0).ceil().min(f64::from(i16::MAX)) as i16,
            teams,
        };
        self.packet_number = self.packet_number.wrapping_add(1);
        packet
    }

    /// One line that says where the game is.
    pub fn status(&self) -> String {
        let g = &self.game;
        let [home, away] = self.config.team_numbers;
        let secs = g.secs_remaining().ceil() as u64;
        let mut line = format!(
            "state {}, {} half, {}:{:02} left, score {home} {} : {} {away}, kick-off {}",
            g.state().label(),
            if g.first_half() { "first" } else { "second" },
            secs / 60,
            secs % 60,
            g.score()[0],
            g.score()[1],
            self.number(g.kick_off()),
        );
        for (t, team) in self.penalties.iter().enumerate() {
            for (p, left) in team.iter().enumerate() {
                if let Some(left) = left {
                    let secs = (*left as f64 * self.dt).ceil();
                    line += &format!(", penalized {}#{} ({secs} s)", self.config.team_numbers[t], p + 1);
                }
            }
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> Controller {
        let config = GameConfig { team_numbers: [12, 34], half_duration: 2.0, ..GameConfig::default() };
        Controller::new(&config, 0.1, 2)
    }

    fn ticks(c: &mut Controller, n: usize) -> Vec<Transition> {
        (0..n).filter_map(|_| c.tick()).collect()
    }

    #[test]
    fn initial_waits_for_start_then_the_clock_runs_the_half() {
        let mut c = controller();
        assert!(ticks(&mut c, 1000).is_empty(), "initial waits for start");
        let t = c.apply(Command::Start).unwrap();
        assert_eq!(t, Some(Transition { from: GameState::Initial, to: GameState::Ready }));
        // Ready 30 s and set 5 s (the defaults), then 2 s of playing.
        let seen: Vec<_> = ticks(&mut c, 300 + 50 + 20).iter().map(|t| t.to).collect();
        assert_eq!(seen, [GameState::Set, GameState::Playing, GameState::Finished]);
        assert_eq!(
            c.apply(Command::Goal(Team::Home)).unwrap_err(),
            "a goal counts only while playing; the game is in finished"
        );
        // The break (10 s), then the second half waits in initial again.
        let seen: Vec<_> = ticks(&mut c, 1000).iter().map(|t| t.to).collect();
        assert_eq!(seen, [GameState::Initial]);
        assert!(!c.game().first_half());
    }

    #[test]
    fn commands_change_the_packet() {
        let mut c = controller();
        c.apply(Command::Start).unwrap();
        c.apply(Command::Next).unwrap();
        c.apply(Command::Next).unwrap();
        assert_eq!(c.game().state(), GameState::Playing);
        assert_eq!(c.apply(Command::Goal(Team::Away)).unwrap().map(|t| t.to), Some(GameState::Ready));
        c.apply(Command::Penalize(Team::Home, 2)).unwrap();
        assert!(c.apply(Command::Penalize(Team::Home, 2)).unwrap_err().contains("already"));
        ticks(&mut c, 5);
        let p = c.packet();
        assert_eq!((p.packet_number, p.state, p.kicking_team), (0, GameState::Ready, 12));
        assert_eq!((p.teams[0].team_number, p.teams[0].score, p.teams[1].score), (12, 0, 1));
        assert_eq!(p.teams[0].players[1], RobotInfo { penalty: 5, secs_till_unpenalised: 30, ..RobotInfo::default() });
        assert_eq!(p.secondary_time, 30, "ready's remaining time");
        assert_eq!(c.packet().packet_number, 1);
        c.apply(Command::Unpenalize(Team::Home, 2)).unwrap();
        assert_eq!(c.packet().teams[0].players[1], RobotInfo::default());
        assert!(c.apply(Command::Unpenalize(Team::Home, 2)).unwrap_err().contains("not penalized"));
        assert!(
            c.status().starts_with("state ready, first half, 0:02 left, score 12 0 : 1 34, kick-off 12"),
            "{}",
            c.status()
        );
    }

    #[test]
    fn bad_command_lines_get_a_reason() {
        let teams = [12, 34];
        assert_eq!(Command::parse("  penalize 34 3 ", teams), Ok(Command::Penalize(Team::Away, 3)));
        assert_eq!(Command::parse("goal 12", teams), Ok(Command::Goal(Team::Home)));
        for (line, says) in [
            ("", "empty"),
            ("kick", "unknown command `kick`"),
            ("goal", "names no team"),
            ("goal 7", "`7` is not a team"),
            ("penalize 12", "names no player"),
            ("penalize 12 21", "`21` is not a player"),
            ("start now", "too many words"),
        ] {
            let e = Command::parse(line, teams).unwrap_err();
            assert!(e.contains(says), "{line}: {e}");
        }
        let long = "x".repeat(100_000);
        assert!(Command::parse(&long, teams).is_err());
    }
}
