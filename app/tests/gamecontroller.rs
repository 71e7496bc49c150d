//! `nbh gamecontroller` on loopback with ephemeral ports: it broadcasts HSL v19 control messages
//! that follow the referee's commands, hears a robot's status message, counts a malformed one,
//! refuses a bad command with a reason, and ends on `quit`. Deadlines are generous (10 s for
//! what takes milliseconds) and the child is killed if the test fails.

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use nbh_net::gamecontroller::{GameState, Packet, StatusMessage};

const DEADLINE: Duration = Duration::from_secs(10);

/// Kills the child when the test ends early.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The next control message that satisfies `want`.
fn packet_where(robot: &UdpSocket, want: impl Fn(&Packet) -> bool) -> Packet {
    let end = Instant::now() + DEADLINE;
    let mut buf = [0u8; 1024];
    while Instant::now() < end {
        if let Ok(n) = robot.recv(&mut buf)
            && let Ok(p) = Packet::decode(&buf[..n])
            && want(&p)
        {
            return p;
        }
    }
    panic!("no such control message within {DEADLINE:?}");
}

/// Stdout lines until one contains `text`.
fn line_with(lines: &mpsc::Receiver<String>, text: &str) -> String {
    let end = Instant::now() + DEADLINE;
    while let Some(left) = end.checked_duration_since(Instant::now()) {
        match lines.recv_timeout(left) {
            Ok(line) if line.contains(text) => return line,
            Ok(_) => {}
            Err(_) => break,
        }
    }
    panic!("no output line with `{text}` within {DEADLINE:?}");
}

#[test]
fn a_headless_gamecontroller_follows_the_referee_on_loopback() {
    let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
    robot.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    let to_robot = robot.local_addr().unwrap().to_string();
    let child = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["gamecontroller", "--teams", "12,34", "--half-minutes", "1", "--period-ms", "20"])
        .args(["--broadcast", &to_robot, "--listen", "127.0.0.1:0"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut gc = Guard(child);
    let mut stdin = gc.0.stdin.take().unwrap();
    let stdout = gc.0.stdout.take().unwrap();
    let (tx, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let first = line_with(&lines, "listening on ");
    let listen: SocketAddr = first.rsplit("listening on ").next().unwrap().trim().parse().unwrap();

    let p = packet_where(&robot, |_| true);
    assert_eq!((p.state, p.teams[0].team_number, p.teams[1].team_number), (GameState::Initial, 12, 34));
    assert_eq!(p.secs_remaining, 60);

    let status = StatusMessage {
        player_num: 3,
        team_num: 12,
        fallen: true,
        pose: [100.0, 0.0, 0.5],
        ball_age: 2.0,
        ball: [0.0; 2],
    };
    robot.send_to(&status.encode(), listen).unwrap();
    robot.send_to(b"not a status message", listen).unwrap();
    line_with(&lines, "robot 12#3 heard from");

    let mut say = |line: &str| writeln!(stdin, "{line}").unwrap();
    say("start");
    line_with(&lines, "initial -> ready");
    packet_where(&robot, |p| p.state == GameState::Ready);
    say("next");
    say("next");
    line_with(&lines, "set -> playing");
    packet_where(&robot, |p| p.state == GameState::Playing);
    say("goal 34");
    let p = packet_where(&robot, |p| p.state == GameState::Ready);
    assert_eq!((p.teams[1].score, p.kicking_team), (1, 12), "away scored; home kicks off");
    say("penalize 12 2");
    let p = packet_where(&robot, |p| p.teams[0].players[1].penalty != 0);
    let r = p.teams[0].players[1];
    assert!(r.penalty == 5 && (25..=30).contains(&r.secs_till_unpenalised), "{r:?}");
    say("kick 12");
    assert!(line_with(&lines, "refused").contains("unknown command `kick`"));
    say("status");
    line_with(&lines, "robot 12#3: 1 status messages, fallen true");
    line_with(&lines, "malformed status messages: 1");
    say("quit");
    let end = Instant::now() + DEADLINE;
    while Instant::now() < end {
        if let Some(code) = gc.0.try_wait().unwrap() {
            assert!(code.success());
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("`quit` did not end the GameController within {DEADLINE:?}");
}

#[test]
fn a_port_in_use_is_a_clear_error() {
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["gamecontroller", "--teams", "1,2", "--listen", &addr, "--broadcast", "127.0.0.1:9"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot listen for robots on") && err.contains("--listen"), "{err}");
}
