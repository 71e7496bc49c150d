//! The speed of a `--vision pixels` match: 2 v 2 `nimbro` against `chaser` on the default field,
//! every robot rendering 32 camera frames per second through the vision pipeline. Prints the
//! simulated time per second of the process's CPU time (one core: the match runs on one thread)
//! and per second of wall time, the ticks per second, and the frames rendered. Asserts nothing.
//!
//! Run: `cargo bench -p nbh --bench pixels_match` (`-- --halves MINUTES`, default 1; `--seed S`).
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::time::Instant;

use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, play};
use nbh_app::teams::pixels::FPS;
use nbh_sim::SimConfig;

fn cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into `t`, which lives for the call.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    let halves: f64 = arg("--halves").and_then(|h| h.parse().ok()).unwrap_or(1.0);
    let seed: u64 = arg("--seed").and_then(|s| s.parse().ok()).unwrap_or(1);
    let config = SimConfig::kid_size();
    let team = |n: &str| TeamName::parse(n).expect("team");
    for vision in [VisionMode::Simulated, VisionMode::Pixels] {
        let options = MatchOptions {
            players: 2,
            solo: [false; 2],
            seed,
            half_minutes: Some(halves),
            replay_every: 0,
            verbose: false,
            realtime: false,
            record: None,
            bus: BusMode::Direct,
            vision,
        };
        let (wall, cpu) = (Instant::now(), cpu_seconds());
        let outcome = play(&config, team("nimbro"), team("chaser"), &options).expect("the match runs");
        let (wall, cpu) = (wall.elapsed().as_secs_f64(), cpu_seconds() - cpu);
        let sim = outcome.ticks as f64 * config.dt;
        let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        println!(
            "{vision:?}: {sim:.0} s simulated ({} ticks, {halves} min halves, seed {seed}) in {cpu:.1} s CPU, {wall:.1} s wall: \
             {:.1}x real time per CPU second, {:.1}x per wall second, {:.0} ticks/s; score {}:{} (load average {})",
            outcome.ticks,
            sim / cpu,
            sim / wall,
            outcome.ticks as f64 / cpu,
            outcome.score[0],
            outcome.score[1],
            load.split_whitespace().next().unwrap_or("?"),
        );
        if vision == VisionMode::Pixels {
            let frames = sim * FPS * 4.0;
            println!(
                "  about {frames:.0} frames rendered and read: {:.3} ms CPU per frame, match included",
                1e3 * cpu / frames
            );
        }
    }
}
