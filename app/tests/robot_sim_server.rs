//! `nbh robot` on `nbh sim-server`, end to end on loopback: a robot joins over TCP, hears the
//! server's GameController over UDP, plays a short half in lock-step (one command per tick,
//! none missing) and exits when the game ends; a config with errors is refused before anything
//! is opened; a robot the server does not have is refused with the reason; a robot that stalls
//! (SIGSTOP) is treated as standing still and picked up again (SIGCONT); a robot serves its live
//! monitor and writes its trace files, also when it is stopped by SIGTERM, and refuses a trace
//! path it cannot write before it connects. Every process is killed by its guard if a test
//! fails; ports are ephemeral.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

mod support;

use std::time::Duration;

use nbh_runtime::trace::{TraceTable, read_trace};
use support::processes::{free_udp_port, listening_address, nbh, sim_robot_config, temp_dir};

const LONG: Duration = Duration::from_secs(240);
const SHORT: Duration = Duration::from_secs(30);

fn ticks_of(result: &str) -> u64 {
    result.split(" after ").nth(1).and_then(|r| r.split(' ').next()).and_then(|t| t.parse().ok()).expect("ticks")
}

#[test]
fn a_robot_a_side_plays_a_half_on_the_sim_server_in_lock_step() {
    let dir = temp_dir("one-robot");
    let mut server =
        nbh(&["sim-server", "--players", "1", "--half-minutes", "0.05", "--halves", "1", "--join-seconds", "60"]);
    let address = listening_address(&server.line_with("listening on", SHORT));
    let (home, away) = (free_udp_port(), free_udp_port());
    // Robot 1 sends its status messages here (robot 2 to the server's host on port 3939).
    let gc = std::net::UdpSocket::bind("127.0.0.1:0").expect("status socket");
    let config = sim_robot_config(&dir, 1, 1, home, &[away], &address);
    let text = std::fs::read_to_string(&config).expect("config");
    let status_to = format!("status_to = \"{}\"\n[team_network]", gc.local_addr().unwrap());
    std::fs::write(&config, text.replace("[team_network]", &status_to)).expect("config");
    let mut robot = nbh(&["robot", "--config", config.to_str().unwrap()]);
    // One robot a side: the server waits for both seats before the kick-off.
    let mut other =
        nbh(&["robot", "--config", sim_robot_config(&dir, 2, 1, away, &[home], &address).to_str().unwrap()]);
    let result = server.line_with("result: ", LONG);
    assert!(server.wait(SHORT).success(), "{}", server.text());
    assert!(robot.wait(SHORT).success(), "{}", robot.text());
    assert!(other.wait(SHORT).success(), "{}", other.text());
    let ticks = ticks_of(&result);
    // Initial 1 s, ready 30 s, set 5 s, 3 s of play: 39 s of 12 ms ticks.
    assert_eq!(ticks, 3250, "{result}");
    let text = server.text();
    for name in ["home1", "away1"] {
        let line = text.lines().find(|l| l.starts_with(&format!("robot {name}:"))).expect("robot line");
        assert!(line.contains(&format!("{ticks} commands, 0 ticks stalled, 0 ticks asking to move in set")), "{line}");
    }
    for (r, who) in [(&robot, "robot 1#1"), (&other, "robot 2#1")] {
        let out = r.text();
        assert!(out.contains(&format!("{who}: the game ended 0:0 after {ticks} ticks")), "{out}");
        // The server broadcasts every 0.5 s: 78 packets in 39 s, all well formed.
        let heard = out.lines().find(|l| l.contains("GameController packets")).expect("heard");
        let packets: u64 = heard.split("packets ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        assert!(packets >= 70 && heard.contains("(0 malformed)"), "{heard}");
        // A status message every 0.5 s from the first control message on.
        let sent: u64 =
            heard.split("status messages sent ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        assert!((70..=80).contains(&sent) && heard.contains("(0 failed)"), "{heard}");
    }
    // What robot 1 told the GameController: who it is, a pose on the field (mm) and the ball.
    gc.set_nonblocking(true).expect("non-blocking");
    let mut buffer = [0u8; 64];
    let mut statuses = Vec::new();
    while let Ok((n, _)) = gc.recv_from(&mut buffer) {
        statuses.push(nbh_net::gamecontroller::StatusMessage::decode(&buffer[..n]).expect("a status message"));
    }
    assert!((70..=80).contains(&statuses.len()), "{} status messages", statuses.len());
    for s in &statuses {
        assert_eq!((s.team_num, s.player_num), (1, 1));
        assert!(s.pose[0].abs() <= 3500.0 && s.pose[1].abs() <= 2500.0 && s.pose[2].abs() <= 3.15, "{s:?}");
        assert!(s.ball_age >= 0.0 || s.ball_age == -1.0, "{s:?}");
    }
    assert!(statuses.iter().any(|s| s.ball_age >= 0.0 && s.ball_age < 1.0), "the ball was never seen");
}

#[test]
fn a_config_with_errors_is_refused_before_anything_is_opened() {
    let dir = temp_dir("bad-config");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "team = 1\nplayer = 0\nprogram = \"nimbro\"\nteam_key = \"00\"\n[hardware]\nkind = \"sim-server\"\naddress = \"127.0.0.1:1\"\n",
    )
    .unwrap();
    let mut robot = nbh(&["robot", "--config", path.to_str().unwrap()]);
    let status = robot.wait(SHORT);
    assert_eq!(status.code(), Some(2), "{}", robot.text());
    let text = robot.text();
    assert!(text.contains("`player` = 0: must be 1 to 20") && text.contains("`team_key` has 2 hex digits"), "{text}");
    assert!(!text.contains("cannot reach"), "nothing was opened: {text}");
    let mut unknown = nbh(&["robot", "--config", dir.join("missing.toml").to_str().unwrap()]);
    assert_eq!(unknown.wait(SHORT).code(), Some(2));
    assert!(unknown.text().contains("cannot read the robot config"), "{}", unknown.text());
}

#[test]
fn the_server_refuses_a_robot_it_does_not_have_and_says_why() {
    let dir = temp_dir("refused");
    let mut server = nbh(&["sim-server", "--players", "1", "--join-seconds", "60"]);
    let address = listening_address(&server.line_with("listening on", SHORT));
    let mut robot =
        nbh(&["robot", "--config", sim_robot_config(&dir, 1, 5, free_udp_port(), &[9], &address).to_str().unwrap()]);
    assert_eq!(robot.wait(SHORT).code(), Some(1), "{}", robot.text());
    assert!(robot.text().contains("refused this robot: no player 5 in team 1"), "{}", robot.text());
    server.line_with("refused a robot: no player 5", SHORT);
}

#[test]
fn a_robot_that_stalls_stands_and_is_picked_up_again() {
    let dir = temp_dir("stall");
    let mut server = nbh(&[
        "sim-server",
        "--players",
        "1",
        "--half-minutes",
        "0.05",
        "--halves",
        "1",
        "--join-seconds",
        "1",
        "--wait-ms",
        "100",
    ]);
    let address = listening_address(&server.line_with("listening on", SHORT));
    let mut robot =
        nbh(&["robot", "--config", sim_robot_config(&dir, 1, 1, free_udp_port(), &[9], &address).to_str().unwrap()]);
    server.line_with("without away1", SHORT);
    server.line_with("initial -> ready", LONG);
    let pid = robot.child.id() as libc::pid_t;
    // SAFETY: signals to our own child, which the guard reaps.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    server.line_with("home1 stalled at tick", SHORT);
    std::thread::sleep(Duration::from_millis(500));
    unsafe { libc::kill(pid, libc::SIGCONT) };
    server.line_with("home1 answers again", SHORT);
    let result = server.line_with("result: ", LONG);
    assert!(server.wait(SHORT).success());
    assert!(robot.wait(SHORT).success(), "{}", robot.text());
    let line = server.text().lines().find(|l| l.starts_with("robot home1:")).map(String::from).expect("home1");
    let stalled: u64 = line.split(", ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(stalled >= 1, "{line}");
    // The robot skipped the frames queued while it was stopped, and said so.
    let skipped = robot.text().lines().find(|l| l.contains("frames skipped")).map(String::from).expect("robot end");
    assert!(!skipped.contains(", 0 frames skipped"), "{skipped}");
    let _ = result;
}

/// GET `path` from the monitor at `addr`; the body.
fn get(addr: &str, path: &str) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).expect("connect");
    write!(s, "GET {path} HTTP/1.1\r\nHost: test\r\n\r\n").expect("send");
    let mut text = String::new();
    s.read_to_string(&mut text).expect("answer");
    text.split_once("\r\n\r\n").expect("head and body").1.to_string()
}

#[test]
fn a_robot_serves_its_live_monitor_while_it_plays() {
    let dir = temp_dir("monitor");
    let mut server =
        nbh(&["sim-server", "--players", "1", "--half-minutes", "0.05", "--halves", "1", "--join-seconds", "1"]);
    let address = listening_address(&server.line_with("listening on", SHORT));
    let config = sim_robot_config(&dir, 1, 1, free_udp_port(), &[9], &address);
    let (mcap, csv) = (dir.join("robot.mcap"), dir.join("robot.csv"));
    let mut robot = nbh(&[
        "robot",
        "--config",
        config.to_str().unwrap(),
        "--monitor",
        "127.0.0.1:0",
        "--mcap",
        mcap.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let url = robot.line_with("monitor: http://", SHORT);
    let addr = url.trim_start_matches("monitor: http://").split('/').next().unwrap().to_string();
    let structure: serde_json::Value = serde_json::from_str(&get(&addr, "/structure")).expect("structure");
    let table = &structure["tables"][0];
    let layers = table["layers"].as_array().expect("layers");
    let soccer = layers.iter().position(|l| l["path"] == "team/player/soccer").expect("nimbro's soccer layer");
    assert!(table["graph"].as_array().is_some_and(|g| !g.is_empty()), "the team's inhibition graph");
    // Rows arrive while the robot plays: some tick of the soccer layer, not yet finished.
    let mut seen = None;
    for _ in 0..400 {
        let live: serde_json::Value = serde_json::from_str(&get(&addr, "/live")).expect("live");
        if let Some(tick) = live["tables"][0][soccer]["tick"].as_u64() {
            assert_eq!(live["finished"], false);
            seen = Some(tick);
            break;
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    assert!(seen.is_some(), "no live row within 10 s");
    assert!(get(&addr, "/").contains("<html"), "the page");
    server.line_with("result: ", LONG);
    assert!(robot.wait(SHORT).success(), "{}", robot.text());
    assert!(robot.text().contains("monitor: answered"), "{}", robot.text());
    // The trace files hold every tick the robot ran, the same rows in both formats.
    let ticks = ticks_of(robot.text().lines().find(|l| l.contains("the game ended")).expect("the end"));
    assert!(robot.text().contains(&format!("wrote {}", mcap.display())), "{}", robot.text());
    let (from_mcap, from_csv) = (read_trace(&mcap).expect("the MCAP"), read_trace(&csv).expect("the CSV"));
    let skills = from_mcap.layers.iter().position(|l| l.path == "team/player/trunk/skills").expect("a 12 ms layer");
    assert_eq!(from_mcap.row_count(skills), ticks as usize, "one row per tick of a base-period layer");
    assert_eq!(from_mcap.row_at(skills, 0).0, 0);
    assert_eq!(from_mcap.row_at(skills, ticks as usize - 1).0, ticks - 1);
    for l in 0..from_mcap.layer_count() {
        let rows = |t: &nbh_runtime::trace::Trace| -> Vec<(u64, Vec<u64>)> {
            (0..t.row_count(l))
                .map(|r| t.row_at(l, r))
                .map(|(k, v)| (k, v.iter().map(|x| x.to_bits()).collect()))
                .collect()
        };
        assert_eq!(rows(&from_mcap), rows(&from_csv), "layer {}", from_mcap.layer_path(l));
    }
}

#[test]
fn a_trace_file_the_robot_cannot_write_is_refused_before_it_connects() {
    let dir = temp_dir("trace-path");
    // Nothing listens at this address: a robot that got as far as its body would fail there.
    let config = sim_robot_config(&dir, 1, 1, free_udp_port(), &[9], "127.0.0.1:9");
    let bad = dir.join("no-such-directory").join("robot.mcap");
    let mut robot = nbh(&["robot", "--config", config.to_str().unwrap(), "--mcap", bad.to_str().unwrap()]);
    let status = robot.wait(SHORT);
    assert_eq!(status.code(), Some(2), "{}", robot.text());
    assert!(robot.text().contains("no-such-directory"), "{}", robot.text());
    assert!(!robot.text().contains("sim server"), "it went on to its body: {}", robot.text());
}

#[test]
fn sigterm_ends_a_robot_on_the_sim_server_cleanly() {
    let dir = temp_dir("sim-term");
    let mut server =
        nbh(&["sim-server", "--players", "1", "--half-minutes", "0.05", "--halves", "1", "--join-seconds", "1"]);
    let address = listening_address(&server.line_with("listening on", SHORT));
    let config = sim_robot_config(&dir, 1, 1, free_udp_port(), &[9], &address);
    let mcap = dir.join("stopped.mcap");
    let mut robot = nbh(&["robot", "--config", config.to_str().unwrap(), "--mcap", mcap.to_str().unwrap()]);
    server.line_with("initial -> ready", LONG);
    // SAFETY: a signal to our own child, which the guard reaps.
    unsafe { libc::kill(robot.child.id() as libc::pid_t, libc::SIGTERM) };
    assert!(robot.wait(SHORT).success(), "{}", robot.text());
    assert!(robot.text().contains("robot 1#1: stopped by SIGTERM;"), "{}", robot.text());
    // The trace up to the signal is complete (a footer, every row readable).
    let trace = read_trace(&mcap).expect("the trace of a robot stopped by SIGTERM");
    assert!(trace.row_count(0) > 0, "rows before the signal");
    server.line_with("home1 disconnected at tick", SHORT);
    // The game goes on without it, and ends.
    server.line_with("result: ", LONG);
}

#[test]
fn a_bad_frame_closes_only_its_own_connection() {
    use std::io::{Read, Write};
    let dir = temp_dir("bad-frame");
    let mut server =
        nbh(&["sim-server", "--players", "1", "--half-minutes", "0.05", "--halves", "1", "--join-seconds", "1"]);
    let address = listening_address(&server.line_with("listening on", SHORT));
    let mut robot =
        nbh(&["robot", "--config", sim_robot_config(&dir, 1, 1, free_udp_port(), &[9], &address).to_str().unwrap()]);
    server.line_with("home1 joined", SHORT);
    // A frame longer than the cap: the server closes this connection without reading it.
    let mut junk = std::net::TcpStream::connect(&address).expect("connect");
    junk.set_read_timeout(Some(SHORT)).unwrap();
    junk.write_all(&[0xff, 0xff, 0xff, 0x7f, 1, 2, 3]).unwrap();
    let mut rest = Vec::new();
    let read = junk.read_to_end(&mut rest);
    assert!(
        matches!(&read, Ok(0)) || read.as_ref().is_err_and(|e| e.kind() == std::io::ErrorKind::ConnectionReset),
        "closed"
    );
    // The robot plays on to the end, every tick answered.
    let result = server.line_with("result: ", LONG);
    assert!(server.wait(SHORT).success(), "{}", server.text());
    assert!(robot.wait(SHORT).success(), "{}", robot.text());
    let ticks = ticks_of(&result);
    let home = server.text().lines().find(|l| l.starts_with("robot home1:")).map(String::from).expect("home1");
    assert!(home.starts_with(&format!("robot home1: {ticks} commands, 0 ticks stalled")), "{home}");
}
