//! `nbh tournament`: seeded games between two teams, sides swapped every other game, with the
//! statistics behavior engineers compare teams by.
//!
//! Across machines: `--shard K/N` plays only the games k (0-based) with k % N == K − 1
//! (round-robin, so every shard gets early and late seeds alike) and `--out FILE.jsonl` writes
//! one JSON line per game with the tournament's setup and everything the statistics need
//! (written atomically: the file appears whole or not at all). `nbh tournament merge FILES...`
//! checks that the files are shards of one tournament (same setup, every game exactly once) and
//! prints the text one run would have printed.
//!
//! Measurement: `--config FILE` plays with a simulator config; a team argument may name a
//! variant, `TEAM:mute` (the team's robots' team messages never
//! arrive, so each decides alone, `MatchOptions::solo`); `--paired TEAM_B` plays TEAM_B against
//! the same `--away` on the same seeds and sides and reports the difference per seed of the goal
//! difference, its mean and 95 % CI. The report adds per-goal statistics (shot distance, goals
//! soon after a kick-off, time after the kick-off) and the referee's stalled time and drop balls
//! (`report.rs`); shard files carry all of it.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{Args, Subcommand};
use nbh_app::game::{BusMode, GoalRecord, MatchOptions, MatchOutcome, VisionMode, play};
use nbh_app::teams::TeamName;
use nbh_runtime::output::AtomicFile;
use nbh_sim::SimConfig;
use serde::{Deserialize, Serialize};

mod report;
use report::report;

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct TournamentArgs {
    #[command(subcommand)]
    command: Option<TournamentCommand>,
    #[command(flatten)]
    play: PlayArgs,
}

#[derive(Subcommand)]
enum TournamentCommand {
    /// Merge the `--out` files of a tournament's shards and print its statistics.
    Merge {
        /// The shards' JSON-lines files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

#[derive(Args)]
struct PlayArgs {
    /// Team A (the home side in even games): a team's name, or a path to its `.nbh` files (a directory, files, or
    /// `PATH:Program`), checked and run by the interpreter.
    #[arg(long, default_value = "nimbro")]
    home: String,
    /// Team B: a team's name, or a path to its `.nbh` files (a directory, files, or
    /// `PATH:Program`), checked and run by the interpreter.
    #[arg(long, default_value = "chaser")]
    away: String,
    /// Number of games (2 to 100,000).
    #[arg(long, default_value_t = 20)]
    games: usize,
    /// Games played at once.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Seed of the first game; game k uses seed + k.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = nbh_app::cli::parse_seed)]
    seed: u64,
    /// Players per team.
    #[arg(long, default_value_t = 2)]
    players: usize,
    /// Minutes per half.
    #[arg(long)]
    half_minutes: Option<f64>,
    /// Servo states of programs with joints: `direct` (from the targets) or `emulated` (through
    /// the Dynamixel bus master and emulator, byte by byte).
    #[arg(long, default_value = "direct", value_parser = BusMode::parse)]
    bus: BusMode,
    /// Play only shard K of N (`3/10`): the games k with k % N == K − 1. Needs `--out`.
    #[arg(long, value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// Write one JSON line per game to this file (for `nbh tournament merge`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Percepts from the simulator's camera model (`simulated`), or camera images rendered from
    /// the world and run through the vision pipeline (`pixels`).
    #[arg(long, default_value = "simulated", value_parser = VisionMode::parse)]
    vision: VisionMode,
    /// Simulator configuration (TOML, every key optional; see docs/sim.md).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Also play this team (or variant, e.g. `nimbro:mute`) against the same `--away` on the same
    /// seeds and sides, and report the difference per seed of the goal difference (paired).
    #[arg(long, value_name = "TEAM")]
    paired: Option<String>,
}

/// A team argument with its variant: `TEAM` or `TEAM:mute` (`solo`: the team's messages
/// never arrive, so each robot decides alone).
#[derive(Clone, Copy)]
struct Entry {
    team: TeamName,
    solo: bool,
}

impl Entry {
    fn parse(arg: &str, side: &str) -> Result<Entry, ExitCode> {
        let (base, solo) = match arg.strip_suffix(":mute") {
            Some(base) if !base.is_empty() => (base, true),
            _ => (arg, false),
        };
        Ok(Entry { team: nbh_app::cli::team(base, side)?, solo })
    }

    /// The name the report shows: the team's, with `:mute` for that variant.
    fn label(&self) -> String {
        format!("{}{}", self.team.name(), if self.solo { ":mute" } else { "" })
    }
}

/// FNV-1a of a config's TOML: shards of one tournament must have played with the same config.
fn config_id(config: &SimConfig) -> String {
    let hash = config
        .to_toml()
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3));
    format!("{hash:016x}")
}

/// `K/N` with 1 ≤ K ≤ N ≤ 100,000.
fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{text}`: a shard is K/N with 1 ≤ K ≤ N ≤ 100000, e.g. 3/10");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n) = (k.trim().parse::<usize>().map_err(|_| bad())?, n.trim().parse::<usize>().map_err(|_| bad())?);
    if k == 0 || k > n || n > 100_000 {
        return Err(bad());
    }
    Ok((k, n))
}

/// What makes two runs the same tournament (every shard's lines carry it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Setup {
    pub home: String,
    pub away: String,
    pub games: usize,
    pub seed: u64,
    pub players: usize,
    pub half_minutes: Option<f64>,
    pub bus: String,
    /// The length of a half the games had, s.
    pub half_seconds: f64,
    /// [`config_id`] of the simulator config.
    pub config: String,
    /// The team (or variant) played against `away` on the same seeds (`--paired`).
    pub paired: Option<String>,
}

/// One game's line of a shard file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GameLine {
    /// [`FORMAT`].
    pub format: String,
    pub setup: Setup,
    /// The game's index, 0-based.
    pub game: usize,
    pub seed: u64,
    /// Team A played home.
    pub a_home: bool,
    /// Team A's game.
    pub result: GameResult,
    /// The paired team's game on the same seed and sides (`--paired`).
    pub paired: Option<GameResult>,
}

/// What the statistics need of one game; pairs are (home, away).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GameResult {
    /// Goals, possession ticks, falls and seconds to the first touch of (home, away).
    pub score: [u32; 2],
    pub possession: [u64; 2],
    pub falls: [u32; 2],
    pub first_touch: [Option<f64>; 2],
    /// The referee: stalled playing seconds, drop balls, goals disallowed (home, away).
    pub stalled_seconds: f64,
    pub drop_balls: u32,
    pub disallowed: [u32; 2],
    pub goals: Vec<GoalRecord>,
}

impl GameResult {
    fn of(o: MatchOutcome) -> GameResult {
        GameResult {
            score: o.score,
            possession: o.possession,
            falls: o.falls,
            first_touch: o.first_touch,
            stalled_seconds: o.stalled_seconds,
            drop_balls: o.drop_balls,
            disallowed: o.disallowed,
            goals: o.goals,
        }
    }
}

const FORMAT: &str = "nbh-tournament-game/2";
/// The largest shard file `merge` reads.
const MAX_FILE: u64 = 256 << 20;

/// Student's t quantile for a two-sided 95 % interval (normal beyond 30 degrees of freedom).
pub(crate) fn t95(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    if df == 0 { f64::INFINITY } else { T.get(df - 1).copied().unwrap_or(1.96) }
}

pub fn run(args: TournamentArgs) -> ExitCode {
    match args.command {
        Some(TournamentCommand::Merge { files }) => merge(&files),
        None => play_games(args.play),
    }
}

fn bus_name(bus: BusMode) -> &'static str {
    match bus {
        BusMode::Direct => "direct",
        BusMode::Emulated => "emulated",
    }
}

fn play_games(args: PlayArgs) -> ExitCode {
    let a = match Entry::parse(&args.home, "home") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let b = match Entry::parse(&args.away, "away") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let paired = match args.paired.as_deref().map(|p| Entry::parse(p, "paired")).transpose() {
        Ok(p) => p,
        Err(code) => return code,
    };
    let bus = args.bus;
    if !(2..=100_000).contains(&args.games) || !(1..=64).contains(&args.jobs) || !(1..=11).contains(&args.players) {
        eprintln!("error: --games must be 2 to 100000, --jobs 1 to 64, --players 1 to 11");
        return ExitCode::from(2);
    }
    let (shard, of) = args.shard.unwrap_or((1, 1));
    if args.shard.is_some() && args.out.is_none() {
        eprintln!("error: --shard needs --out FILE.jsonl (the shard's games, for `nbh tournament merge`)");
        return ExitCode::from(2);
    }
    let config = match &args.config {
        Some(path) => match SimConfig::load(path) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
        None => SimConfig::kid_size(),
    };
    if let Some(minutes) = args.half_minutes
        && !(minutes.is_finite() && minutes > 0.0 && minutes <= 60.0)
    {
        eprintln!("error: --half-minutes must be above 0 and at most 60, not {minutes}");
        return ExitCode::from(2);
    }
    // Opened before the first game, so a bad path fails at once.
    let mut out = match args.out.as_deref().map(AtomicFile::create).transpose() {
        Ok(out) => out,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let setup = Setup {
        home: a.label(),
        away: b.label(),
        games: args.games,
        seed: args.seed,
        players: args.players,
        half_minutes: args.half_minutes,
        bus: bus_name(bus).into(),
        half_seconds: args.half_minutes.map_or(config.game.half_duration, |m| m * 60.0),
        config: config_id(&config),
        paired: paired.map(|p| p.label()),
    };
    let mine: Vec<usize> = (0..args.games).filter(|k| k % of == shard - 1).collect();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let options = |k: usize, solo: [bool; 2]| MatchOptions {
        players: args.players,
        solo,
        seed: args.seed.wrapping_add(k as u64),
        half_minutes: args.half_minutes,
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: None,
        bus,
        vision: args.vision,
    };
    // Game k of `team` against B, sides swapped every other game.
    let game = |k: usize, team: Entry| {
        let (home, away) = if k.is_multiple_of(2) { (team, b) } else { (b, team) };
        play(&config, home.team, away.team, &options(k, [home.solo, away.solo])).map(GameResult::of)
    };
    let results: Vec<Result<GameLine, String>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..args.jobs.min(mine.len()))
            .map(|_| {
                scope.spawn(|| {
                    let mut lines = Vec::new();
                    while let Some(&k) = mine.get(next.fetch_add(1, Ordering::Relaxed)) {
                        let line = game(k, a).and_then(|result| {
                            let paired = paired.map(|p| game(k, p)).transpose()?;
                            Ok(GameLine {
                                format: FORMAT.into(),
                                setup: setup.clone(),
                                game: k,
                                seed: args.seed.wrapping_add(k as u64),
                                a_home: k.is_multiple_of(2),
                                result,
                                paired,
                            })
                        });
                        lines.push(line);
                        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                        eprint!("\rgames {d}/{}", mine.len());
                    }
                    lines
                })
            })
            .collect();
        workers.into_iter().flat_map(|w| w.join().unwrap_or_default()).collect()
    });
    eprintln!();
    let mut games = Vec::new();
    for r in results {
        match r {
            Ok(g) => games.push(g),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    games.sort_by_key(|g| g.game);
    if let Some(file) = out.as_mut() {
        let written = games.iter().try_for_each(|g| {
            let line = serde_json::to_string(g).expect("a game line serialises");
            writeln!(file, "{line}")
        });
        if let Err(e) = written {
            eprintln!("error: {}", file.error(e));
            return ExitCode::from(2);
        }
    }
    if let Some(file) = out
        && let Err(e) = file.commit()
    {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    if args.shard.is_some() {
        let path = args.out.as_deref().unwrap_or(Path::new("")).display();
        println!("shard {shard}/{of}: {} of {} games written to {path}", games.len(), args.games);
        println!("merge the shards' files with `nbh tournament merge FILES...`");
    } else {
        print!("{}", report(&setup, &games));
    }
    ExitCode::SUCCESS
}

/// Reads, checks and merges shard files; prints the statistics of the whole tournament.
fn merge(files: &[PathBuf]) -> ExitCode {
    match merged(files) {
        Ok((setup, games)) => {
            print!("{}", report(&setup, &games));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn merged(files: &[PathBuf]) -> Result<(Setup, Vec<GameLine>), String> {
    let mut first: Option<(Setup, String)> = None;
    let mut games: BTreeMap<usize, (GameLine, String)> = BTreeMap::new();
    for path in files {
        let size = std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?.len();
        if size > MAX_FILE {
            return Err(format!("{} has {size} bytes; a shard file is at most {MAX_FILE}", path.display()));
        }
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let at = format!("{}:{}", path.display(), n + 1);
            let g: GameLine = serde_json::from_str(line).map_err(|e| {
                format!("{at}: not a game line of `nbh tournament --out` ({e}); give only the shards' --out files")
            })?;
            if g.format != FORMAT {
                return Err(format!("{at}: format `{}`, this nbh reads `{FORMAT}`", g.format));
            }
            match &first {
                None => first = Some((g.setup.clone(), at.clone())),
                Some((setup, from)) if *setup != g.setup => {
                    return Err(format!(
                        "{at} is from another tournament than {from} ({:?} vs {:?}): merge only the shards of one run",
                        g.setup, setup
                    ));
                }
                Some(_) => {}
            }
            let s = &g.setup;
            if g.game >= s.games {
                return Err(format!("{at}: game {} is outside the tournament's {} games", g.game, s.games));
            }
            if g.seed != s.seed.wrapping_add(g.game as u64) || g.a_home != g.game.is_multiple_of(2) {
                return Err(format!(
                    "{at}: game {} has the wrong seed or sides: the file was edited or is corrupt",
                    g.game
                ));
            }
            if let Some((_, other)) = games.get(&g.game) {
                return Err(format!("game {} is in {other} and in {at} (the same shard given twice?)", g.game));
            }
            games.insert(g.game, (g, at));
        }
    }
    let Some((setup, _)) = first else {
        return Err("the files hold no games".into());
    };
    let missing: Vec<String> = (0..setup.games).filter(|k| !games.contains_key(k)).map(|k| k.to_string()).collect();
    if !missing.is_empty() {
        let shown = missing.iter().take(10).cloned().collect::<Vec<_>>().join(", ");
        return Err(format!(
            "{} of the {} games are missing (games {shown}{}): a shard did not finish or its file was not given",
            missing.len(),
            setup.games,
            if missing.len() > 10 { ", ..." } else { "" }
        ));
    }
    Ok((setup, games.into_values().map(|(g, _)| g).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_k_of_n() {
        assert_eq!(parse_shard("3/10"), Ok((3, 10)));
        assert_eq!(parse_shard("1/1"), Ok((1, 1)));
        for bad in ["0/3", "4/3", "3", "a/b", "1/100001", ""] {
            assert!(parse_shard(bad).unwrap_err().contains("K/N"), "{bad}");
        }
    }

    fn line(game: usize) -> GameLine {
        GameLine {
            format: FORMAT.into(),
            setup: Setup {
                home: "a".into(),
                away: "b".into(),
                games: 3,
                seed: 10,
                players: 2,
                half_minutes: Some(0.5),
                bus: "direct".into(),
                half_seconds: 30.0,
                config: config_id(&SimConfig::kid_size()),
                paired: None,
            },
            game,
            seed: 10 + game as u64,
            a_home: game.is_multiple_of(2),
            result: GameResult {
                score: [game as u32, 1],
                possession: [3, 4],
                falls: [1, 0],
                first_touch: [Some(1.25), None],
                stalled_seconds: 12.0,
                drop_balls: 1,
                disallowed: [0, 1],
                goals: Vec::new(),
            },
            paired: None,
        }
    }

    fn write(name: &str, lines: &[GameLine]) -> PathBuf {
        let path = std::env::temp_dir().join(format!("nbh-merge-{}-{name}.jsonl", std::process::id()));
        let text: String = lines.iter().map(|g| serde_json::to_string(g).unwrap() + "\n").collect();
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn merge_checks_that_the_shards_belong_together() {
        let a = write("a", &[line(0), line(2)]);
        let b = write("b", &[line(1)]);
        let (setup, games) = merged(&[b.clone(), a.clone()]).unwrap();
        assert_eq!(games.iter().map(|g| g.game).collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!(report(&setup, &games).lines().next(), Some("tournament: a vs b, 3 games, 2 v 2, seeds 10..12"));
        let e = merged(std::slice::from_ref(&a)).unwrap_err();
        assert!(e.contains("1 of the 3 games are missing (games 1)"), "{e}");
        let e = merged(&[a.clone(), b.clone(), b.clone()]).unwrap_err();
        assert!(e.contains("game 1 is in") && e.contains("given twice"), "{e}");
        let mut other = line(1);
        other.setup.seed = 11;
        other.seed = 12;
        let c = write("c", &[other]);
        assert!(merged(&[a.clone(), c.clone()]).unwrap_err().contains("another tournament"));
        let mut edited = line(1);
        edited.seed = 99;
        let d = write("d", &[edited]);
        assert!(merged(&[a.clone(), d.clone()]).unwrap_err().contains("wrong seed"));
        let junk = std::env::temp_dir().join(format!("nbh-merge-{}-junk.jsonl", std::process::id()));
        std::fs::write(&junk, "{\"x\": 1}\n").unwrap();
        assert!(merged(std::slice::from_ref(&junk)).unwrap_err().contains(":1: not a game line"));
        assert!(merged(&[PathBuf::from("/no/such/shard.jsonl")]).unwrap_err().contains("cannot read"));
        for p in [a, b, c, d, junk] {
            let _ = std::fs::remove_file(p);
        }
    }
}
