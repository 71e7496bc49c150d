//! `nbh tournament`: seeded games between two teams, sides swapped every other game, with the
//! statistics behavior engineers compare teams by.

use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::Args;
use nbh_app::game::{BusMode, MatchOptions, MatchOutcome, TeamName, VisionMode, play};
use nbh_sim::SimConfig;

#[derive(Args)]
pub struct TournamentArgs {
    /// Team A (the home side in even games).
    #[arg(long, default_value = "nimbro", value_parser = TeamName::parse)]
    home: TeamName,
    /// Team B.
    #[arg(long, default_value = "chaser", value_parser = TeamName::parse)]
    away: TeamName,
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
    /// Percepts from the simulator's camera model (`simulated`), or camera images rendered from
    /// the world and run through the vision pipeline (`pixels`).
    #[arg(long, default_value = "simulated", value_parser = VisionMode::parse)]
    vision: VisionMode,
}

/// Student's t quantile for a two-sided 95 % interval (normal beyond 30 degrees of freedom).
fn t95(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    if df == 0 { f64::INFINITY } else { T.get(df - 1).copied().unwrap_or(1.96) }
}

pub fn run(args: TournamentArgs) -> ExitCode {
    let (a, b) = (args.home, args.away);
    let bus = args.bus;
    if !(2..=100_000).contains(&args.games) || !(1..=64).contains(&args.jobs) || !(1..=11).contains(&args.players) {
        eprintln!("error: --games must be 2 to 100000, --jobs 1 to 64, --players 1 to 11");
        return ExitCode::from(2);
    }
    let config = SimConfig::kid_size();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let options = |k: usize| MatchOptions {
        players: args.players,
        seed: args.seed.wrapping_add(k as u64),
        half_minutes: args.half_minutes,
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: None,
        bus,
        vision: args.vision,
    };
    // Each game: (index, A's goals, B's goals, outcome seen from A).
    let results: Vec<Result<(usize, MatchOutcome, bool), String>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..args.jobs.min(args.games))
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= args.games {
                            break;
                        }
                        // Sides swap every other game.
                        let a_home = k.is_multiple_of(2);
                        let (home, away) = if a_home { (a, b) } else { (b, a) };
                        mine.push(play(&config, home, away, &options(k)).map(|o| (k, o, a_home)));
                        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                        eprint!("\rgames {d}/{}", args.games);
                    }
                    mine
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
    games.sort_by_key(|(k, _, _)| *k);
    let (mut wins, mut draws, mut losses) = (0, 0, 0);
    let (mut goals_a, mut goals_b) = (0u64, 0u64);
    let mut diffs = Vec::new();
    let (mut poss_a, mut poss_all) = (0u64, 0u64);
    let (mut falls_a, mut falls_b) = (0u64, 0u64);
    let (mut touch_a, mut touch_b) = (Vec::new(), Vec::new());
    // Home minus away goals, whoever plays home: shows a side bias (e.g. in same-team runs).
    let mut home_minus_away = 0i64;
    for (_, o, a_home) in &games {
        home_minus_away += i64::from(o.score[0]) - i64::from(o.score[1]);
        let (ia, ib) = if *a_home { (0, 1) } else { (1, 0) };
        let (ga, gb) = (o.score[ia], o.score[ib]);
        goals_a += u64::from(ga);
        goals_b += u64::from(gb);
        diffs.push(f64::from(ga) - f64::from(gb));
        match ga.cmp(&gb) {
            std::cmp::Ordering::Greater => wins += 1,
            std::cmp::Ordering::Equal => draws += 1,
            std::cmp::Ordering::Less => losses += 1,
        }
        poss_a += o.possession[ia];
        poss_all += o.possession[0] + o.possession[1];
        falls_a += u64::from(o.falls[ia]);
        falls_b += u64::from(o.falls[ib]);
        touch_a.extend(o.first_touch[ia]);
        touch_b.extend(o.first_touch[ib]);
    }
    let n = diffs.len() as f64;
    let mean = diffs.iter().sum::<f64>() / n;
    let var = diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let half = t95(diffs.len() - 1) * (var / n).sqrt();
    let avg = |v: &[f64]| if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
    println!(
        "tournament: {} vs {}, {} games, {} v {}, seeds {}..{}",
        a.name(),
        b.name(),
        games.len(),
        args.players,
        args.players,
        args.seed,
        args.seed.wrapping_add(games.len() as u64 - 1)
    );
    println!("{}: {wins} wins, {draws} draws, {losses} losses", a.name());
    println!("goals: {} {goals_a}, {} {goals_b}", a.name(), b.name());
    println!("goal difference: mean {mean:+.2}, 95% CI [{:+.2}, {:+.2}]", mean - half, mean + half);
    println!(
        "possession ({} touched the ball last): {:.1} %",
        a.name(),
        if poss_all == 0 { 0.0 } else { 100.0 * poss_a as f64 / poss_all as f64 }
    );
    println!("falls per game: {} {:.2}, {} {:.2}", a.name(), falls_a as f64 / n, b.name(), falls_b as f64 / n);
    println!("time to first touch: {} {:.1} s, {} {:.1} s", a.name(), avg(&touch_a), b.name(), avg(&touch_b));
    println!("by side: home − away goals, mean {:+.2} per game", home_minus_away as f64 / n);
    ExitCode::SUCCESS
}
