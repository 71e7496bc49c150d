//! `nbh penalty`: penalty kicks of the home team's striker against the away team's goalie,
//! ending with `penalties: <k>/<n> scored`.

use std::process::ExitCode;

use clap::Args;
use nbh_app::game::{BusMode, PenaltyResult, VisionMode, penalty_with_vision};
use nbh_sim::SimConfig;

#[derive(Args)]
pub struct PenaltyArgs {
    /// The striker's team: a team's name, or a path to its `.nbh` files (a directory, files, or
    /// `PATH:Program`), checked and run by the interpreter.
    #[arg(long, default_value = "nimbro")]
    home: String,
    /// The goalie's team: a team's name, or a path to its `.nbh` files (a directory, files, or
    /// `PATH:Program`), checked and run by the interpreter.
    #[arg(long, default_value = "osaka")]
    away: String,
    /// Number of kicks (1 to 10,000).
    #[arg(long, default_value_t = 10)]
    kicks: usize,
    /// Seed of the first kick; kick k uses seed + k.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = nbh_app::cli::parse_seed)]
    seed: u64,
    /// Servo states of programs with joints: `direct` (from the targets) or `emulated` (through
    /// the Dynamixel bus master and emulator, byte by byte).
    #[arg(long, default_value = "direct", value_parser = BusMode::parse)]
    bus: BusMode,
    /// Percepts from the simulator's camera model (`simulated`), or camera images rendered from
    /// the world and run through the vision pipeline (`pixels`).
    #[arg(long, default_value = "simulated", value_parser = VisionMode::parse)]
    vision: VisionMode,
}

pub fn run(args: PenaltyArgs) -> ExitCode {
    let home = match nbh_app::cli::team(&args.home, "home") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let away = match nbh_app::cli::team(&args.away, "away") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let bus = args.bus;
    if !(1..=10_000).contains(&args.kicks) {
        eprintln!("error: --kicks must be between 1 and 10000, not {}", args.kicks);
        return ExitCode::from(2);
    }
    let config = SimConfig::kid_size();
    let mut scored = 0;
    for k in 0..args.kicks {
        match penalty_with_vision(&config, home, away, args.seed.wrapping_add(k as u64), bus, args.vision) {
            Ok(result) => {
                if result == PenaltyResult::Scored {
                    scored += 1;
                }
                println!("kick {}: {result:?}", k + 1);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    println!("penalties: {scored}/{} scored", args.kicks);
    ExitCode::SUCCESS
}
