//! Simulated time per wall time of whole games (issue 6's performance target: at least 1000x
//! real time for 2 v 2 with every robot's full compiled program, on one core), and how the
//! cost grows from 1 v 1 to 4 v 4. Prints the median over a few seeded games per size.
//!
//! Run: `cargo bench -p nbh --bench realtime` (pin to one core with `taskset -c 0` for the
//! one-core figure).

use std::time::Instant;

use nbh_app::game::{MatchOptions, TeamName, play};
use nbh_sim::SimConfig;

fn main() {
    let quick = std::env::args().any(|a| a == "--test");
    let config = SimConfig::kid_size();
    let (games, half_minutes) = if quick { (1, 0.2) } else { (5, 2.0) };
    println!("{:>6} {:>12} {:>12} {:>14}", "size", "game time", "wall (median)", "real-time factor");
    let mut base = None;
    for players in 1..=4 {
        let mut walls = Vec::new();
        let mut sim_seconds = 0.0;
        for seed in 0..games {
            let options = MatchOptions {
                players,
                seed,
                half_minutes: Some(half_minutes),
                replay_every: 0,
                verbose: false,
                realtime: false,
                record: false,
                bus: nbh_app::game::BusMode::Direct,
            };
            let start = Instant::now();
            let outcome = play(&config, TeamName::Chaser, TeamName::Chaser, &options).expect("game");
            walls.push(start.elapsed().as_secs_f64());
            sim_seconds = outcome.ticks as f64 * config.dt;
        }
        walls.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        let factor = sim_seconds / wall;
        let growth = base.map_or(String::from("-"), |b: f64| format!("cost {:.2}x of 1 v 1", b / factor));
        println!("{players} v {players} {sim_seconds:>10.1} s {wall:>10.3} s {factor:>10.0}x   {growth}");
        base.get_or_insert(factor);
    }
}
