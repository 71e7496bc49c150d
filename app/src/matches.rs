//! `nbh match`: plays one game in the simulator and prints what happens, ending with
//! `result: <home> <h>:<a> <away>`.
//!
//! Outputs (`--mcap`, `--replay`) are opened before the game starts, so a bad path fails at once
//! (exit 2), and written through `AtomicFile`s: they appear whole when the game is over, or not at
//! all. The MCAP trace streams to its temporary file during the game (`TraceStream`), in bounded
//! memory.

use std::io::Write;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use nbh_app::game::{BusMode, MatchOptions, VisionMode, play};
use nbh_app::monitor::match_monitor;
use nbh_runtime::output::AtomicFile;
use nbh_runtime::trace::{McapOptions, McapSink, TraceStream};
use nbh_sim::SimConfig;

#[derive(Args)]
pub struct MatchArgs {
    /// Home team (defends −x): a team's name, or a path to its `.nbh` files (a directory, files, or
    /// `PATH:Program`), checked and run by the interpreter.
    #[arg(long, default_value = "nimbro")]
    home: String,
    /// Away team: a team's name, or a path to its `.nbh` files (a directory, files, or
    /// `PATH:Program`), checked and run by the interpreter.
    #[arg(long, default_value = "chaser")]
    away: String,
    /// Players per team (1 to 11).
    #[arg(long, default_value_t = 2)]
    players: usize,
    /// Seed of the simulator's noise; the same seed plays the same game.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = nbh_app::cli::parse_seed)]
    seed: u64,
    /// Minutes per half (default: the configuration's, 10 minutes).
    #[arg(long)]
    half_minutes: Option<f64>,
    /// Simulator configuration (TOML, every key optional; see docs/sim.md).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Play at wall-clock speed instead of as fast as possible.
    #[arg(long)]
    realtime: bool,
    /// Write the world state and every robot's behavior traces as MCAP (Foxglove, PlotJuggler).
    #[arg(long, value_name = "FILE.mcap")]
    mcap: Option<PathBuf>,
    /// Write a self-contained HTML replay of the game.
    #[arg(long, value_name = "FILE.html")]
    replay: Option<PathBuf>,
    /// Servo states of programs with joints: `direct` (from the targets) or `emulated` (through
    /// the Dynamixel bus master and emulator, byte by byte).
    #[arg(long, default_value = "direct", value_parser = BusMode::parse)]
    bus: BusMode,
    /// Serve a live view of every robot's layers (activations, inhibition in effect, actuators)
    /// at this address, e.g. `127.0.0.1:8080` (port 0: any free port); open it in a browser.
    /// Best with `--realtime`.
    #[arg(long, value_name = "ADDR")]
    monitor: Option<SocketAddr>,
    /// Percepts from the simulator's camera model (`simulated`), or camera images rendered from
    /// the world and run through the vision pipeline (`pixels`, 32 frames per second per robot).
    #[arg(long, default_value = "simulated", value_parser = VisionMode::parse)]
    vision: VisionMode,
}

pub fn run(args: MatchArgs) -> ExitCode {
    let home = match nbh_app::cli::team(&args.home, "home") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let away = match nbh_app::cli::team(&args.away, "away") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let vision = args.vision;
    let bus = args.bus;
    if !(1..=11).contains(&args.players) {
        eprintln!("error: --players must be between 1 and 11, not {}", args.players);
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
    let open = |path: &Option<PathBuf>| path.as_deref().map(AtomicFile::create).transpose();
    let (mcap_file, replay_file) = match (open(&args.mcap), open(&args.replay)) {
        (Ok(m), Ok(r)) => (m, r),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let program = format!("{} vs {}", home.name(), away.name());
    let mcap = match mcap_file.map(|file| McapSink::new(file, &program, McapOptions::default())).transpose() {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (monitor, monitor_sink) =
        match args.monitor.map(|addr| match_monitor(addr, home, away, args.players)).transpose() {
            Ok(Some((m, s))) => (Some(m), Some(s)),
            Ok(None) => (None, None),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        };
    let stream = if mcap.is_some() || monitor_sink.is_some() {
        // A live view wants fresh rows: slabs of 4 ticks (48 ms) reach it about 20 times a second.
        let slab_ticks = if monitor_sink.is_some() { 4 } else { nbh_runtime::trace::DEFAULT_SLAB_TICKS };
        match TraceStream::with_slab_ticks((mcap, monitor_sink), slab_ticks) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    } else {
        None
    };
    if let Some(m) = &monitor {
        println!("monitor: {} (open it in a web browser)", m.url());
        if !args.realtime {
            println!("note: without --realtime the match runs faster than the eye can follow");
        }
    }
    let options = MatchOptions {
        players: args.players,
        solo: [false; 2],
        seed: args.seed,
        half_minutes: args.half_minutes,
        replay_every: if args.replay.is_some() { 4 } else { 0 },
        verbose: true,
        realtime: args.realtime,
        record: stream.as_ref().map(TraceStream::tap),
        bus,
        vision,
    };
    println!("match: {} vs {}, {} v {}, seed {}", home.name(), away.name(), args.players, args.players, args.seed);
    let outcome = match play(&config, home, away, &options) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let (Some(mut file), Some(replay)) = (replay_file, &outcome.replay) {
        let html = nbh_app::replay::html(replay);
        if let Err(e) = file.write_all(html.as_bytes()).map_err(|e| file.error(e)).and_then(|()| file.commit()) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        let path = args.replay.as_deref().unwrap_or(Path::new(""));
        println!(
            "replay: {} (one self-contained HTML file: open it in a web browser, e.g. `xdg-open {}`; \
             space plays and pauses, the slider seeks)",
            path.display(),
            path.display()
        );
    }
    for (team, name) in [(0, home.name()), (1, away.name())] {
        println!(
            "{name}: {} kicks ({} swings missed the ball), {} falls",
            outcome.kicks[team], outcome.missed[team], outcome.falls[team]
        );
    }
    if bus == BusMode::Emulated {
        println!(
            "servo bus: {} failed cycles ({}), {} ({})",
            outcome.bus_failures[0],
            home.name(),
            outcome.bus_failures[1],
            away.name()
        );
    }
    if let Some(stream) = stream {
        let recorders = outcome.traces.map(|t| t.recorders).unwrap_or_default();
        let written = stream
            .finish(recorders)
            .map_err(|e| e.to_string())
            .and_then(|(mcap, _)| mcap.map(|sink| sink.into_inner().commit().map_err(|e| e.to_string())).transpose());
        match written {
            Ok(Some(())) => println!("mcap: {}", args.mcap.as_deref().unwrap_or(Path::new("")).display()),
            Ok(None) => {}
            Err(e) => {
                eprintln!("error: cannot write the MCAP trace: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if let Some(m) = &monitor {
        println!("monitor: answered {} requests", m.served());
    }
    println!(
        "referee: {:.1} s stalled (stretches of {} s or more without a touch), {} drop balls, {} goals disallowed \
         (straight from the kick-off shot)",
        outcome.stalled_seconds,
        nbh_sim::STALL_REPORT_SECONDS,
        outcome.drop_balls,
        outcome.disallowed[0] + outcome.disallowed[1]
    );
    println!("result: {} {}:{} {}", home.name(), outcome.score[0], outcome.score[1], away.name());
    ExitCode::SUCCESS
}
