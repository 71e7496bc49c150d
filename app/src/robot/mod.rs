//! `nbh robot --config ROBOT.toml`: one robot's program as its own process (docs/robot.md).
//!
//! The config ([`config`]) is read and checked completely before anything is opened. Then the
//! program (a compiled team by name, or `.nbh` files for the interpreter) runs on its body:
//! - `sim-server`: the body simulated by `nbh sim-server` ([`sim_body`]); the server's ticks are
//!   the robot's clock (lock-step or paced by the server), each tick one SENSE in and one COMMAND
//!   out;
//! - `dynamixel`: servos on a serial port through the bus master, paced by the wall clock
//!   (`dxl_body`), with the camera of the config (`camera`: files, or V4L2 in `v4l2`).
//!
//! Either way the GameController's control messages and the team messages arrive over UDP and
//! the ports are filled by [`brain::RobotBrain`], the robot process's side of the one adapter; the
//! program's trace goes to the live monitor and the trace files asked for ([`trace`]).
//!
//! Guarantees: exits 0 at the end of the game or on Ctrl-C/SIGTERM (servos relaxed first on a
//! real bus), 1 when the body fails, 2 for a bad config or program; on exit it prints the ticks
//! run, the loop's timing (jitter and overruns on the wall clock; step times on a simulated
//! body) and what it heard.

pub mod brain;
mod camera;
pub mod config;
mod dxl_body;
pub mod signal;
mod sim_body;
mod trace;
#[cfg(feature = "v4l2")]
mod v4l2;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use nbh_net::team::TeamKey;
use nbh_net::udp::Endpoint;
use nbh_runtime::clock::JitterStats;

use brain::RobotBrain;
use config::{HardwareConfig, RobotConfig};
use sim_body::{Next, SimBody};
use trace::RobotTrace;

#[derive(Args, Debug)]
pub struct RobotArgs {
    /// The robot config (TOML; docs/robot.md §2).
    #[arg(long)]
    pub config: PathBuf,
    /// Serve the live monitor here (a loopback address; overrides the config's `monitor`).
    #[arg(long)]
    pub monitor: Option<SocketAddr>,
    /// Write the program's trace as MCAP here (overrides the config's `trace.mcap`).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Write the program's trace as CSV here (overrides the config's `trace.csv`).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Check the config and the program, then exit without opening anything.
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: RobotArgs) -> ExitCode {
    let mut config = match RobotConfig::load(&args.config) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(m) = args.monitor {
        if !m.ip().is_loopback() {
            eprintln!("error: --monitor {m}: the monitor serves loopback only (127.0.0.1 or ::1)");
            return ExitCode::from(2);
        }
        config.monitor = Some(m);
    }
    if args.mcap.is_some() {
        config.trace.mcap = args.mcap.clone();
    }
    if args.csv.is_some() {
        config.trace.csv = args.csv.clone();
    }
    if let Some(problem) = config.trace.problems().first() {
        eprintln!("error: {problem}");
        return ExitCode::from(2);
    }
    let team = match nbh_app::cli::team(&config.program, "program") {
        Ok(t) => t,
        Err(code) => return code,
    };
    let program = match team.program() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: the program `{}` cannot run: {e}", config.program);
            return ExitCode::from(2);
        }
    };
    // `secret()` was checked by `load`; the key derivation needs at least 16 bytes, also checked.
    let key = match config.secret().and_then(|s| TeamKey::derive(&s, config.team).map_err(|e| format!("{e:?}"))) {
        Ok(k) => k,
        Err(e) => {
            eprintln!("error: `team_key`: {e}");
            return ExitCode::from(2);
        }
    };
    if args.check {
        println!(
            "robot {}#{}: config and program `{}` are fine ({})",
            config.team,
            config.player,
            team.name(),
            args.config.display()
        );
        return ExitCode::SUCCESS;
    }
    if let Err(e) = signal::install() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let gc = match Endpoint::bind(config.gamecontroller.listen) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: `gamecontroller.listen` = {}: cannot bind: {e}", config.gamecontroller.listen);
            return ExitCode::from(1);
        }
    };
    let net = match Endpoint::bind(config.team_listen()) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: `team_network.listen` = {}: cannot bind: {e}", config.team_listen());
            return ExitCode::from(1);
        }
    };
    let schema = program.schema();
    let brain = RobotBrain::new(program, config.team, config.player, key, gc, net, config.team_send_to())
        .with_status(config.gamecontroller.status_to, config.gamecontroller.status_period_ms);
    // The trace files are created (and the monitor served) before the body is opened.
    let mut trace = match RobotTrace::start(&config.trace, config.monitor, team, schema) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let result = match &config.hardware {
        HardwareConfig::SimServer { address } => on_sim_server(&config, *address, brain, &mut trace),
        HardwareConfig::Dynamixel { .. } => dxl_body::run(&config, brain, &mut trace),
    };
    // Also after a failing body: the rows up to the failure are the ones worth reading.
    let result = match (result, trace.map(RobotTrace::finish)) {
        (Err(e), Some(Err(t))) => Err(format!("{e}; {t}")),
        (Err(e), _) | (Ok(()), Some(Err(e))) => Err(e),
        (Ok(()), _) => Ok(()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: robot {}#{}: {e}", config.team, config.player);
            ExitCode::from(1)
        }
    }
}

/// Prints what the robot heard and said (at exit).
fn report_heard(name: &str, brain: &RobotBrain) {
    let h = brain.heard();
    let counts = brain.mates().receiver.as_ref().map(|r| r.counts()).unwrap_or_default();
    println!(
        "{name}: GameController packets {} ({} malformed), status messages sent {} ({} failed); team messages sent {} \
         ({} failed), accepted {}, dropped {}",
        h.gc_packets,
        h.gc_malformed,
        h.status_sent,
        h.status_errors,
        h.messages_sent,
        h.send_errors,
        counts.accepted,
        counts.dropped()
    );
}

fn on_sim_server(
    config: &RobotConfig,
    address: SocketAddr,
    mut brain: RobotBrain,
    trace: &mut Option<RobotTrace>,
) -> Result<(), String> {
    let name = format!("robot {}#{}", config.team, config.player);
    let gc_port = brain_gc_port(&brain)?;
    let (mut body, welcome) = SimBody::connect(address, config.team, config.player, gc_port, brain.wants())?;
    let period = brain.program().schema().base_period_us;
    if u64::from(welcome.base_period_us) != period {
        return Err(format!(
            "the sim server steps {} µs, the program's base period is {period} µs",
            welcome.base_period_us
        ));
    }
    println!(
        "{name}: `{}` on the sim server at {address} (world robot {}, {} v {})",
        config.program, welcome.robot, welcome.players, welcome.players
    );
    let mut steps = JitterStats::new();
    let mut ticks = 0u64;
    let outcome = loop {
        let frame = match body.next()? {
            Next::Frame(f) => f,
            Next::End { score, ticks } => {
                break format!("the game ended {}:{} after {ticks} ticks", score[0], score[1]);
            }
            Next::Stopped => break format!("stopped by {}", signal::name()),
        };
        let started = Instant::now();
        let command = brain.tick(&frame, trace.as_mut().map(RobotTrace::recorder));
        steps.record_exec(started.elapsed().as_nanos() as u64);
        body.command(frame.tick, command, brain.outputs(), brain.wants())?;
        ticks += 1;
    };
    let r = steps.report();
    println!(
        "{name}: {outcome}; {ticks} ticks, {} frames skipped to catch up, step time max {} µs",
        body.skipped, r.max_exec_us
    );
    report_heard(&name, &brain);
    Ok(())
}

fn brain_gc_port(brain: &RobotBrain) -> Result<u16, String> {
    brain.gc_port().map_err(|e| format!("the GameController socket: {e}"))
}
