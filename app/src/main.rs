//! `nbh`: the nbh application. One binary for everything a behavior engineer runs:
//! matches and tournaments in the simulator, Dynamixel tools, and the robot program itself.
#![deny(clippy::unwrap_used)] // code users run: an error names its cause (tests may unwrap, clippy.toml)

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod challenge;
mod dxl;
mod game_processes;
mod gamecontroller;
mod matches;
mod penalty;
mod robot;
mod run;
mod sim_link;
mod sim_server;
mod tournament;
mod vision;

#[derive(Parser)]
#[command(name = "nbh", version, about = "Hierarchical reactive behavior control for humanoid soccer robots")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// A technical challenge in the simulator: obstacles, slalom or passing.
    Challenge(challenge::ChallengeArgs),
    /// Dynamixel tools: emulate a servo chain, scan a bus, read, write and ping servos.
    Dxl(dxl::DxlArgs),
    /// A game of separate processes on loopback (`--processes`): a sim server and one `nbh robot`
    /// per player; prints the result and stops every process it started.
    Game(game_processes::GameArgs),
    /// A headless GameController on UDP: game states on a clock, referee commands on stdin.
    Gamecontroller(gamecontroller::GameControllerArgs),
    /// Play a match in the simulator and print the result.
    Match(matches::MatchArgs),
    /// Penalty kicks of the home striker against the away goalie.
    Penalty(penalty::PenaltyArgs),
    /// The simulator's world as the bodies of `nbh robot` processes (docs/robot.md).
    SimServer(sim_server::SimServerArgs),
    /// Play seeded games between two teams (sides swapped every other game) and print statistics.
    Tournament(tournament::TournamentArgs),
    /// One robot's program as its own process, on a simulated or a real body (docs/robot.md).
    Robot(robot::RobotArgs),
    /// Run a program (compiled, or `.nbh` files in the interpreter) on the virtual clock and
    /// write its trace (MCAP, CSV, plot).
    Run(run::RunArgs),
    /// The vision pipeline on image files: detect objects, fit a colour calibration.
    Vision(vision::VisionArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            let code = if error.use_stderr() { 2 } else { 0 };
            let _ = error.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Challenge(args) => challenge::run(args),
        Command::Dxl(args) => dxl::run(args),
        Command::Game(args) => game_processes::run(args),
        Command::Gamecontroller(args) => gamecontroller::run(args),
        Command::Match(args) => matches::run(args),
        Command::Penalty(args) => penalty::run(args),
        Command::Robot(args) => robot::run(args),
        Command::Run(args) => run::run(args),
        Command::SimServer(args) => sim_server::run(args),
        Command::Tournament(args) => tournament::run(args),
        Command::Vision(args) => vision::run(args),
    }
}
