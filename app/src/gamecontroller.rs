//! `nbh gamecontroller`: a headless GameController. It runs the game states on a wall clock
//! ([`nbh_sim::gamecontroller::Controller`], ticked every 10 ms), broadcasts the HSL v19 control
//! message to UDP 3838 (loopback by default) every `--period-ms`, listens for the robots'
//! status messages on 3939, takes referee commands on standard input and prints every change of
//! state.
//!
//! Guarantees: std only, one thread for the clock and the sockets and one for standard input;
//! bounded inputs (a command line is at most 1 KiB, at most 64 status datagrams are read per
//! tick, a malformed one is counted and ignored); ends on `quit` or at the end of standard input
//! with exit code 0, and with 2 when a socket cannot be opened (the message says which).

use std::collections::BTreeMap;
use std::io::{BufRead, Read, Write};
use std::net::SocketAddr;
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use clap::Args;
use nbh_net::gamecontroller::{GAMECONTROLLER_DATA_PORT, GAMECONTROLLER_RETURN_PORT, StatusMessage};
use nbh_net::udp::Endpoint;
use nbh_sim::SimConfig;
use nbh_sim::gamecontroller::{Command, Controller};

/// The clock's tick.
const TICK: Duration = Duration::from_millis(10);
/// Status datagrams read per tick at most.
const RETURN_CAP: usize = 64;
/// The longest command line read, bytes.
const LINE_MAX: u64 = 1024;

#[derive(Args)]
pub struct GameControllerArgs {
    /// The two team numbers, home first: `--teams 12,34`.
    #[arg(long, value_parser = parse_teams)]
    teams: [u8; 2],
    /// Minutes per half (default: the simulator's 10).
    #[arg(long)]
    half_minutes: Option<f64>,
    /// Players per team, as the packet announces it.
    #[arg(long, default_value_t = 4)]
    players: u8,
    /// Where the control messages go (a broadcast address on a field network).
    #[arg(long, default_value_t = SocketAddr::from(([127, 0, 0, 1], GAMECONTROLLER_DATA_PORT)))]
    broadcast: SocketAddr,
    /// Where the robots' status messages arrive (port 0: any free port, printed at start).
    #[arg(long, default_value_t = SocketAddr::from(([127, 0, 0, 1], GAMECONTROLLER_RETURN_PORT)))]
    listen: SocketAddr,
    /// Milliseconds between two broadcasts (the GameController sends at 2 Hz).
    #[arg(long, default_value_t = 500)]
    period_ms: u64,
}

pub(crate) fn parse_teams(text: &str) -> Result<[u8; 2], String> {
    let bad = || format!("`{text}`: give two different team numbers (0 to 255) separated by a comma, e.g. 12,34");
    let (a, b) = text.split_once(',').ok_or_else(bad)?;
    let (a, b) = (a.trim().parse::<u8>().map_err(|_| bad())?, b.trim().parse::<u8>().map_err(|_| bad())?);
    if a == b {
        return Err(bad());
    }
    Ok([a, b])
}

/// What the GameController heard from one robot.
struct Heard {
    packets: u64,
    last: StatusMessage,
}

/// Reads bounded lines from standard input into `commands`; `None` at its end.
fn read_commands(commands: mpsc::SyncSender<Option<String>>) {
    let stdin = std::io::stdin();
    let mut lock = stdin.lock();
    loop {
        let mut line = String::new();
        match (&mut lock).take(LINE_MAX).read_line(&mut line) {
            Ok(0) | Err(_) => break,
            Ok(_) if !line.ends_with('\n') && line.len() as u64 == LINE_MAX => {
                // Skip the rest of an over-long line and say so.
                let mut rest = Vec::new();
                let _ = (&mut lock).take(1 << 20).read_until(b'\n', &mut rest);
                line = "<line too long>".into();
            }
            Ok(_) => {}
        }
        if commands.send(Some(line)).is_err() {
            return;
        }
    }
    let _ = commands.send(None);
}

pub fn run(args: GameControllerArgs) -> ExitCode {
    if !(1..=20).contains(&args.players) || !(10..=10_000).contains(&args.period_ms) {
        eprintln!("error: --players must be 1 to 20 and --period-ms 10 to 10000");
        return ExitCode::from(2);
    }
    let mut config = SimConfig::kid_size().game;
    config.team_numbers = args.teams;
    if let Some(m) = args.half_minutes {
        if !(m.is_finite() && m > 0.0 && m <= 60.0) {
            eprintln!("error: --half-minutes must be more than 0 and at most 60, not {m}");
            return ExitCode::from(2);
        }
        config.half_duration = m * 60.0;
    }
    let out_addr =
        if args.broadcast.is_ipv4() { SocketAddr::from(([0, 0, 0, 0], 0)) } else { "[::]:0".parse().expect("address") };
    let (sender, mut listener) = match (Endpoint::bind(out_addr), Endpoint::bind(args.listen)) {
        (Ok(s), Ok(l)) => (s, l),
        (Err(e), _) => {
            eprintln!("error: cannot open a socket to broadcast to {}: {e}", args.broadcast);
            return ExitCode::from(2);
        }
        (_, Err(e)) => {
            eprintln!(
                "error: cannot listen for robots on {}: {e} (another GameController running? try --listen with another port)",
                args.listen
            );
            return ExitCode::from(2);
        }
    };
    let listening = listener.local_addr().map_or_else(|_| args.listen.to_string(), |a| a.to_string());
    let mut controller = Controller::new(&config, TICK.as_secs_f64(), args.players);
    let mut out = std::io::stdout();
    let _ = writeln!(
        out,
        "gamecontroller: teams {} and {}, broadcasting to {}, listening on {listening}",
        args.teams[0], args.teams[1], args.broadcast
    );
    let _ = writeln!(out, "{}", controller.status());
    let _ = out.flush();

    let (commands, incoming) = mpsc::sync_channel(64);
    // The reader thread ends with standard input; the process does not wait for it.
    std::thread::spawn(move || read_commands(commands));

    let period_ticks = (args.period_ms / TICK.as_millis() as u64).max(1);
    let mut heard: BTreeMap<(u8, u8), Heard> = BTreeMap::new();
    let mut malformed = 0u64;
    let mut send_errors = 0u64;
    let start = Instant::now();
    let mut tick = 0u64;
    loop {
        // Catch up with the wall clock, one tick at a time (a stall runs the ticks it missed).
        while start + TICK * (tick as u32).saturating_add(1) <= Instant::now() {
            tick += 1;
            if let Some(t) = controller.tick() {
                let _ = writeln!(out, "{} -> {}: {}", t.from.label(), t.to.label(), controller.status());
            }
            if tick.is_multiple_of(period_ticks)
                && sender.send_to(&controller.packet().encode(), args.broadcast).is_err()
            {
                send_errors += 1;
            }
        }
        listener.drain(RETURN_CAP, |bytes, from| match StatusMessage::decode(bytes) {
            Ok(status) => {
                let key = (status.team_num, status.player_num);
                let entry = heard.entry(key).or_insert_with(|| {
                    let _ = writeln!(out, "robot {}#{} heard from {from}", key.0, key.1);
                    Heard { packets: 0, last: status }
                });
                entry.packets += 1;
                entry.last = status;
            }
            Err(_) => malformed += 1,
        });
        while let Ok(line) = incoming.try_recv() {
            let Some(line) = line else { return ExitCode::SUCCESS };
            let line = line.trim();
            match Command::parse(line, args.teams) {
                Ok(Command::Quit) => return ExitCode::SUCCESS,
                Ok(Command::Status) => {
                    let _ = writeln!(out, "{}", controller.status());
                    for ((team, player), h) in &heard {
                        let l = &h.last;
                        let _ = writeln!(
                            out,
                            "robot {team}#{player}: {} status messages, fallen {}, pose {:.0} {:.0} {:.2}, ball age {:.1} s",
                            h.packets, l.fallen, l.pose[0], l.pose[1], l.pose[2], l.ball_age
                        );
                    }
                    let _ = writeln!(out, "malformed status messages: {malformed}, failed broadcasts: {send_errors}");
                }
                Ok(command) => match controller.apply(command) {
                    Ok(Some(t)) => {
                        let _ = writeln!(out, "{} -> {}: {}", t.from.label(), t.to.label(), controller.status());
                    }
                    Ok(None) => {
                        let _ = writeln!(out, "{}", controller.status());
                    }
                    Err(e) => {
                        let _ = writeln!(out, "refused: {e}");
                    }
                },
                Err(e) => {
                    let _ = writeln!(out, "refused: {e}");
                }
            }
        }
        let _ = out.flush();
        let next = start + TICK * (tick as u32).saturating_add(1);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
}

#[cfg(test)]
mod tests {
    use super::parse_teams;

    #[test]
    fn teams_are_two_different_numbers() {
        assert_eq!(parse_teams("12,34"), Ok([12, 34]));
        assert_eq!(parse_teams(" 1 , 2 "), Ok([1, 2]));
        for bad in ["12", "12,12", "12,x", "300,1", ""] {
            assert!(parse_teams(bad).unwrap_err().contains("two different team numbers"), "{bad}");
        }
    }
}
