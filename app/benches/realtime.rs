//! Simulated time per wall time of whole games (issue 6's performance target: at least 1000x
//! real time for 2 v 2 with every robot's full compiled program, on one core; at least 200x with
//! `--bus emulated`), and how the cost grows from 1 v 1 to 4 v 4. The game is the default match:
//! `nimbro` (the full robot: 20 joints, 5 body parts, player and team levels) against `chaser`.
//! Prints the median over a few seeded games per size (each game's wall time is the median of
//! three runs of it).
//!
//! Run: `cargo bench -p nbh --bench realtime` (pin to one core with `taskset -c 0` for the
//! one-core figure).

use std::time::Instant;

use nbh_app::game::{BusMode, MatchOptions, TeamName, play};
use nbh_sim::SimConfig;

fn team(name: &str) -> TeamName {
    TeamName::parse(name).expect("a team of behaviors/programs/")
}

/// Median wall time and the simulated seconds of `games` seeded games.
fn measure(config: &SimConfig, players: usize, bus: BusMode, games: u64, half_minutes: f64) -> (f64, f64) {
    let mut walls = Vec::new();
    let mut sim_seconds = Vec::new();
    for seed in 0..games {
        let options = MatchOptions {
            players,
            solo: [false; 2],
            seed,
            half_minutes: Some(half_minutes),
            replay_every: 0,
            verbose: false,
            realtime: false,
            record: None,
            bus,
            vision: nbh_app::game::VisionMode::Simulated,
        };
        // The same seeded game three times: its median wall time is robust to a burst of load
        // on a shared machine.
        let mut runs = Vec::new();
        let mut ticks = 0;
        for _ in 0..3 {
            let start = Instant::now();
            let outcome = play(config, team("nimbro"), team("chaser"), &options).expect("game");
            runs.push(start.elapsed().as_secs_f64());
            ticks = outcome.ticks;
        }
        runs.sort_by(f64::total_cmp);
        walls.push(runs[1]);
        sim_seconds.push(ticks as f64 * config.dt);
    }
    // Factor per game, then the median game.
    let mut factors: Vec<(f64, f64, f64)> = walls.iter().zip(&sim_seconds).map(|(&w, &s)| (s / w, w, s)).collect();
    factors.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (_, wall, sim) = factors[factors.len() / 2];
    (wall, sim)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--test");
    let config = SimConfig::kid_size();
    let (games, half_minutes) = if quick { (1, 0.2) } else { (5, 2.0) };
    println!("nimbro vs chaser, {games} games of 2 x {half_minutes} min per row (median game)");
    println!("{:>6} {:>9} {:>12} {:>12} {:>16}", "size", "bus", "game time", "wall", "real-time factor");
    let mut base = None;
    for (players, bus) in
        [(1, BusMode::Direct), (2, BusMode::Direct), (3, BusMode::Direct), (4, BusMode::Direct), (2, BusMode::Emulated)]
    {
        let (wall, sim) = measure(&config, players, bus, games, half_minutes);
        let factor = sim / wall;
        let growth = match (bus, base) {
            (BusMode::Direct, Some(b)) => format!("cost {:.2}x of 1 v 1", b / factor),
            _ => String::new(),
        };
        let name = if bus == BusMode::Direct { "direct" } else { "emulated" };
        println!("{players} v {players} {name:>9} {sim:>10.1} s {wall:>10.3} s {factor:>14.0}x   {growth}");
        if bus == BusMode::Direct {
            base.get_or_insert(factor);
        }
    }
}
