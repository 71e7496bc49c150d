//! Child processes of the multi-process tests (`nbh sim-server`, `nbh robot`, `nbh game
//! --processes`): each is killed and waited for when its guard drops, so a failing test leaves
//! nothing running; its output lines arrive on a channel; deadlines are generous (the tests run
//! next to other builds on two cores) and only bound how long a broken run takes.

use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A child that is killed and reaped when dropped; its stdout and stderr lines, tagged.
pub struct Proc {
    pub child: Child,
    pub lines: mpsc::Receiver<String>,
    /// Every line seen so far (by [`Proc::line_with`] and [`Proc::wait`]).
    pub seen: Vec<String>,
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn forward(from: impl Read + Send + 'static, tag: &'static str, to: mpsc::Sender<String>) {
    std::thread::spawn(move || {
        for line in BufReader::new(from).lines().map_while(Result::ok) {
            if to.send(format!("{tag}{line}")).is_err() {
                return;
            }
        }
    });
}

/// Starts `nbh ARGS`.
pub fn nbh(args: &[&str]) -> Proc {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn nbh");
    let (tx, lines) = mpsc::channel();
    forward(child.stdout.take().expect("stdout"), "", tx.clone());
    forward(child.stderr.take().expect("stderr"), "stderr: ", tx);
    Proc { child, lines, seen: Vec::new() }
}

impl Proc {
    /// The first line (from now) that contains `text`, within `within`.
    pub fn line_with(&mut self, text: &str, within: Duration) -> String {
        let end = Instant::now() + within;
        while let Some(left) = end.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(text) {
                        return line;
                    }
                }
                Err(_) => break,
            }
        }
        panic!("no line with `{text}` within {within:?}; seen:\n{}", self.seen.join("\n"));
    }

    /// Waits for the exit (within `within`, else panics) and collects the rest of the output.
    pub fn wait(&mut self, within: Duration) -> ExitStatus {
        let end = Instant::now() + within;
        loop {
            if let Some(status) = self.child.try_wait().expect("try_wait") {
                // The pipes close with the process: drain what is left.
                let drain_until = Instant::now() + Duration::from_secs(5);
                while let Some(left) = drain_until.checked_duration_since(Instant::now()) {
                    match self.lines.recv_timeout(left) {
                        Ok(line) => self.seen.push(line),
                        Err(_) => break,
                    }
                }
                return status;
            }
            while let Ok(line) = self.lines.try_recv() {
                self.seen.push(line);
            }
            assert!(Instant::now() < end, "still running after {within:?}; seen:\n{}", self.seen.join("\n"));
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// All output seen, one string.
    pub fn text(&self) -> String {
        self.seen.join("\n")
    }
}

/// A free UDP port on loopback (bound, read and released: the robots bind it next).
pub fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// A fresh directory under the target directory's temp space.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nbh-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The team key every test robot uses.
pub const KEY: &str = "00112233445566778899aabbccddeeff";

/// Writes the config of a robot on the sim server at `server` and returns its path.
pub fn sim_robot_config(dir: &Path, team: u8, player: u8, listen: u16, peers: &[u16], server: &str) -> PathBuf {
    let send_to: Vec<String> = peers.iter().map(|p| format!("\"127.0.0.1:{p}\"")).collect();
    let text = format!(
        "team = {team}\nplayer = {player}\nprogram = \"nimbro\"\nteam_key = \"{KEY}\"\n\
         [gamecontroller]\nlisten = \"127.0.0.1:0\"\n\
         [team_network]\nlisten = \"127.0.0.1:{listen}\"\nsend_to = [{}]\n\
         [hardware]\nkind = \"sim-server\"\naddress = \"{server}\"\n",
        send_to.join(", ")
    );
    let path = dir.join(format!("robot-{team}-{player}.toml"));
    std::fs::write(&path, text).expect("write config");
    path
}

/// The address in the server's `listening on ADDR,` line.
pub fn listening_address(line: &str) -> String {
    line.split("listening on ").nth(1).and_then(|r| r.split(',').next()).expect("address").to_string()
}
