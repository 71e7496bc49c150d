//! `nbh game --processes`: a whole game of separate processes on loopback (docs/robot.md §4):
//! one `nbh sim-server` (the world, and the GameController over UDP) and one `nbh robot` per
//! player, each with a config written for it (team number 1 home, 2 away; team messages between
//! teammates over UDP on ports reserved for them). Their output is printed with the process's
//! name in front; at the end the result.
//!
//! Guarantees: every child is started from this executable (`current_exe`), and every child is
//! killed and waited for on every path out of [`run`] (a guard that does it on drop, also on
//! Ctrl-C/SIGTERM, a failed start and a panic); robots that outlive the server's end by more
//! than [`GRACE`] are killed. Exit 0 when the server reported a result, 1 otherwise, 2 on bad
//! arguments.

use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use clap::Args;

use crate::robot::signal;

/// How long robots may take to exit after the server ended the game.
pub const GRACE: Duration = Duration::from_secs(10);
/// How long the server may take to say where it listens.
const START: Duration = Duration::from_secs(30);

#[derive(Args, Debug)]
pub struct GameArgs {
    /// Run every robot and the simulator as separate processes (the only mode of `nbh game`;
    /// a match in one process is `nbh match`).
    #[arg(long)]
    pub processes: bool,
    /// Robots per team (1 to 5).
    #[arg(long, default_value_t = 2)]
    pub players: usize,
    /// Minutes per half (default: the simulator's 10).
    #[arg(long)]
    pub half_minutes: Option<f64>,
    /// Halves to play: 2, or 1 (the game ends at half time).
    #[arg(long, default_value_t = 2)]
    pub halves: u8,
    #[arg(long, default_value_t = 1, value_parser = nbh_app::cli::parse_seed)]
    pub seed: u64,
    /// The home team: a compiled team's name or a path of `.nbh` files.
    #[arg(long, default_value = "nimbro")]
    pub home: String,
    #[arg(long, default_value = "nimbro")]
    pub away: String,
    /// Pace the world on the wall clock instead of lock-step.
    #[arg(long)]
    pub realtime: bool,
    /// Fault injection for tests: kill this robot's process (`home2`, ...) when the game first
    /// goes to set.
    #[arg(long, hide = true)]
    pub kill: Option<String>,
}

/// The children of one game; killed and reaped when dropped.
struct Children {
    procs: Vec<(String, Child)>,
}

impl Drop for Children {
    fn drop(&mut self) {
        for (_, child) in &mut self.procs {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Children {
    fn child(&mut self, name: &str) -> Option<&mut Child> {
        self.procs.iter_mut().find(|(n, _)| n == name).map(|(_, c)| c)
    }

    /// Starts `exe ARGS` as `name`; its output lines go to `lines` with the name in front.
    fn start(&mut self, exe: &Path, name: &str, args: &[String], lines: &mpsc::Sender<String>) -> Result<u32, String> {
        let mut child = Command::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot start {name}: {e}"))?;
        let pid = child.id();
        let out = child.stdout.take();
        let err = child.stderr.take();
        self.procs.push((name.to_string(), child));
        for (stream, tag) in
            [(out.map(|s| Box::new(s) as Box<dyn Read + Send>), ""), (err.map(|s| Box::new(s) as _), "stderr: ")]
        {
            let Some(stream) = stream else { continue };
            let (lines, prefix) = (lines.clone(), format!("[{name}] {tag}"));
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    if lines.send(format!("{prefix}{line}")).is_err() {
                        return;
                    }
                }
            });
        }
        Ok(pid)
    }
}

/// A string as a TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Reserves a UDP port on loopback (bound and released: the robot binds it next).
fn free_port() -> Result<u16, String> {
    let socket = UdpSocket::bind("127.0.0.1:0").map_err(|e| format!("no free UDP port: {e}"))?;
    Ok(socket.local_addr().map_err(|e| e.to_string())?.port())
}

/// The public team secret of a simulated game of processes (a simulation has nothing to
/// protect; a robot on a field takes its own from its config).
const GAME_KEY: &str = "6e62682070726f63657373206761";

#[allow(clippy::too_many_arguments)]
fn write_config(
    dir: &Path,
    name: &str,
    team: u8,
    player: u8,
    program: &str,
    listen: u16,
    peers: &[u16],
    server: SocketAddr,
) -> Result<PathBuf, String> {
    let send_to: Vec<String> = peers.iter().map(|p| format!("\"127.0.0.1:{p}\"")).collect();
    // A team of one has nobody to tell; its messages go to its own port (and are dropped as own).
    let send_to = if send_to.is_empty() { vec![format!("\"127.0.0.1:{listen}\"")] } else { send_to };
    let text = format!(
        "# {name}, written by `nbh game --processes`\nteam = {team}\nplayer = {player}\nprogram = {}\n\
         team_key = \"{GAME_KEY}{GAME_KEY}\"\n\n[gamecontroller]\nlisten = \"127.0.0.1:0\"\n\n\
         [team_network]\nlisten = \"127.0.0.1:{listen}\"\nsend_to = [{}]\n\n\
         [hardware]\nkind = \"sim-server\"\naddress = \"{server}\"\n",
        toml_string(program),
        send_to.join(", ")
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

pub fn run(args: GameArgs) -> ExitCode {
    if !args.processes {
        eprintln!("error: `nbh game` needs `--processes` (a game in one process is `nbh match`)");
        return ExitCode::from(2);
    }
    if !(1..=5).contains(&args.players) {
        eprintln!("error: --players must be 1 to 5, not {}", args.players);
        return ExitCode::from(2);
    }
    for (arg, side) in [(&args.home, "home"), (&args.away, "away")] {
        if let Err(code) = nbh_app::cli::team(arg, side) {
            return code;
        }
    }
    if let Err(e) = signal::install() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let mut children = Children { procs: Vec::new() };
    let dir = std::env::temp_dir().join(format!("nbh-game-{}", std::process::id()));
    let outcome = play(&args, &dir, &mut children);
    drop(children);
    let _ = std::fs::remove_dir_all(&dir);
    match outcome {
        Ok(result) => {
            println!("game: every process stopped");
            println!("{result}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            println!("game: every process stopped");
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Starts the server and the robots, prints their output until the server ends, and returns the
/// result line.
fn play(args: &GameArgs, dir: &Path, children: &mut Children) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot make {}: {e}", dir.display()))?;
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let (lines_in, lines) = mpsc::channel::<String>();
    let mut server_args: Vec<String> =
        ["sim-server", "--listen", "127.0.0.1:0", "--players"].map(String::from).to_vec();
    server_args.push(args.players.to_string());
    server_args.extend(["--seed".into(), args.seed.to_string(), "--halves".into(), args.halves.to_string()]);
    if let Some(m) = args.half_minutes {
        server_args.extend(["--half-minutes".into(), m.to_string()]);
    }
    if args.realtime {
        server_args.push("--realtime".into());
    }
    let pid = children.start(&exe, "server", &server_args, &lines_in)?;
    println!("game: started the sim server (pid {pid})");
    let started = Instant::now();
    let address = loop {
        let left = START.checked_sub(started.elapsed()).ok_or("the sim server did not start within 30 s")?;
        let line = lines.recv_timeout(left).map_err(|_| "the sim server did not start")?;
        println!("{line}");
        if let Some(rest) = line.split("listening on ").nth(1) {
            let addr = rest.split(',').next().unwrap_or_default();
            break addr.parse::<SocketAddr>().map_err(|e| format!("the sim server's address `{addr}`: {e}"))?;
        }
    };
    let n = args.players;
    let ports: Vec<u16> = (0..2 * n).map(|_| free_port()).collect::<Result<_, _>>()?;
    for i in 0..2 * n {
        let (side, team, program) = if i < n { ("home", 1, &args.home) } else { ("away", 2, &args.away) };
        let name = format!("{side}{}", i % n + 1);
        let mates: Vec<u16> = (0..2 * n).filter(|&j| j != i && (j < n) == (i < n)).map(|j| ports[j]).collect();
        let config = write_config(dir, &name, team, (i % n + 1) as u8, program, ports[i], &mates, address)?;
        let robot_args = ["robot".to_string(), "--config".into(), config.display().to_string()];
        let pid = children.start(&exe, &name, &robot_args, &lines_in)?;
        println!("game: started {name} (pid {pid})");
    }
    drop(lines_in);
    let mut result = None;
    let mut killed = false;
    let mut server_done: Option<Instant> = None;
    loop {
        if signal::stopping() {
            return Err(format!("stopped by {}", signal::name()));
        }
        match lines.recv_timeout(Duration::from_millis(50)) {
            Ok(line) => {
                println!("{line}");
                if line.starts_with("[server] result: ") {
                    result = Some(line.trim_start_matches("[server] ").to_string());
                }
                if line.starts_with("[server]") && line.contains("-> set") && !killed {
                    killed = true;
                    if let Some(name) = &args.kill {
                        let child = children.child(name).ok_or_else(|| format!("--kill {name}: no such robot"))?;
                        let _ = child.kill();
                        let _ = child.wait();
                        println!("game: killed {name} (pid {}) as --kill asked", child.id());
                    }
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            // Every child closed its output: all have ended.
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        if server_done.is_none()
            && let Some(server) = children.child("server")
            && let Ok(Some(status)) = server.try_wait()
        {
            if !status.success() {
                return Err(format!("the sim server failed ({status})"));
            }
            server_done = Some(Instant::now());
        }
        if server_done.is_some_and(|t| t.elapsed() > GRACE) {
            println!("game: robots still running {} s after the end are stopped", GRACE.as_secs());
            break;
        }
    }
    let result = result.ok_or("the sim server ended without a result")?;
    Ok(format!("{result} ({} vs {})", args.home, args.away))
}

#[cfg(test)]
mod tests {
    use super::toml_string;

    #[test]
    fn programs_are_written_as_toml_strings() {
        assert_eq!(toml_string("nimbro"), "\"nimbro\"");
        assert_eq!(toml_string("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
        let parsed: toml::Value = toml::from_str(&format!("x = {}", toml_string("dir/with \"quotes\"\t"))).unwrap();
        assert_eq!(parsed["x"].as_str(), Some("dir/with \"quotes\"\t"));
    }
}
