//! `nbh game --processes`, end to end on loopback (issue #16, part 5): a sim server and four
//! `nbh robot` processes play a half of 2 v 2; the robots follow the GameController that reaches
//! them over UDP (nobody asks to move in set once told), hear their teammates' roles over UDP,
//! the result is printed and no process is left running. A robot killed when the game goes to
//! set is noticed by the server (disconnected) and by its teammate (its mate goes silent). Deadlines are
//! generous; every child is killed by the game's own guard or by ours.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

mod support;

use std::time::Duration;

use support::processes::{nbh, temp_dir};

const GAME: Duration = Duration::from_secs(300);

/// The pids the game said it started.
fn started_pids(text: &str) -> Vec<libc::pid_t> {
    text.lines()
        .filter(|l| l.starts_with("game: started"))
        .filter_map(|l| l.split("(pid ").nth(1)?.trim_end_matches(')').parse().ok())
        .collect()
}

/// No process with this pid exists any more (the game reaped it).
fn gone(pid: libc::pid_t) -> bool {
    // SAFETY: signal 0 only checks whether the process exists.
    let rc = unsafe { libc::kill(pid, 0) };
    rc != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
}

fn line<'a>(text: &'a str, start: &str) -> &'a str {
    text.lines().find(|l| l.starts_with(start)).unwrap_or_else(|| panic!("no line `{start}…` in:\n{text}"))
}

#[test]
fn a_half_of_four_robot_processes_follows_the_gamecontroller_and_ends_cleanly() {
    let mut game =
        nbh(&["game", "--processes", "--players", "2", "--half-minutes", "0.1", "--halves", "1", "--seed", "3"]);
    let status = game.wait(GAME);
    let text = game.text();
    assert!(status.success(), "{text}");
    // 1 s initial, 30 s ready, 5 s set, 6 s of play.
    let result = line(&text, "result: ");
    assert!(result.contains("after 3500 ticks") && result.ends_with("(nimbro vs nimbro)"), "{result}");
    assert!(text.contains("[server] [  31.00 s] ready -> set") && text.contains("[server] [  36.00 s] set -> playing"));
    for name in ["home1", "home2", "away1", "away2"] {
        let served = line(&text, &format!("[server] robot {name}:"));
        // Lock-step: every tick's command came; once told of set (by UDP), nobody asked to move.
        assert!(
            served.contains("3500 commands, 0 ticks stalled, 0 ticks asking to move in set after being told"),
            "{served}"
        );
    }
    // Roles over UDP: each robot hears its teammate and the role it plays.
    for (name, who, mate, role) in [
        ("home1", "1#1", 2, "striker"),
        ("home2", "1#2", 1, "goalie"),
        ("away1", "2#1", 2, "striker"),
        ("away2", "2#2", 1, "goalie"),
    ] {
        let prefix = format!("[{name}] robot {who}: ");
        assert!(
            text.contains(&prefix) && text.contains(&format!("hears mate {mate} over UDP (plays {role})")),
            "{name}:\n{text}"
        );
        let heard =
            text.lines().find(|l| l.starts_with(&prefix) && l.contains("GameController packets")).expect("heard");
        assert!(heard.contains("(0 malformed)") && !heard.contains("accepted 0,"), "{heard}");
        assert!(text.contains(&format!("{prefix}the game ended ")), "{name}:\n{text}");
    }
    assert!(text.contains("game: every process stopped"));
    let pids = started_pids(&text);
    assert_eq!(pids.len(), 5, "{text}");
    assert!(pids.iter().all(|&p| gone(p)), "a process of the game is still running: {pids:?}");
}

#[test]
fn a_robot_killed_mid_game_is_noticed_by_its_teammate_and_the_server() {
    let mut game =
        nbh(&["game", "--processes", "--players", "2", "--half-minutes", "0.1", "--halves", "1", "--kill", "home2"]);
    let status = game.wait(GAME);
    let text = game.text();
    assert!(status.success(), "{text}");
    assert!(text.contains("game: killed home2"), "{text}");
    // The server: the connection closed, the robot stands from then on.
    let gone_line = line(&text, "[server] sim-server: home2 disconnected at tick");
    assert!(gone_line.contains("it stands from now on"), "{gone_line}");
    assert!(line(&text, "[server] robot home2:").contains("not connected at the end"));
    // Its teammate: the newest message of mate 2 grows old.
    assert!(
        text.lines().any(|l| l.starts_with("[home1]") && l.contains("mate 2 is silent: its newest message is 2.")),
        "{text}"
    );
    // The others play on to the end.
    for name in ["home1", "away1", "away2"] {
        assert!(line(&text, &format!("[server] robot {name}:")).contains("connected at the end"));
    }
    // A goal (the other team plays with one more) adds a ready and a set: the length varies.
    assert!(line(&text, "result: ").starts_with("result: home "), "{text}");
    assert!(started_pids(&text).iter().all(|&p| gone(p)));
}

/// The measure of "nobody moves in set" sees a program that ignores the GameController: an
/// interpreted team (given by path, loaded by the robot process) that always walks.
#[test]
fn a_robot_that_walks_through_set_is_counted() {
    let dir = temp_dir("restless");
    let lib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../behaviors/lib/robot.nbh");
    let program = format!(
        "use \"{}\";\n\nagent Walker {{\n    layer soccer period 24 ms {{\n        \
         actuator walk: vec3 = [0.0, 0.0, 0.0] -> walk;\n        \
         behavior Walk {{\n            activation = 1;\n            walk <- [0.1, 0.0, 0.0];\n        }}\n    }}\n}}\n\n\
         program Restless {{\n    period 12 ms;\n    root player: Walker;\n}}\n",
        lib.display()
    );
    std::fs::write(dir.join("restless.nbh"), program).unwrap();
    let home = dir.to_str().unwrap();
    let mut game =
        nbh(&["game", "--processes", "--players", "1", "--half-minutes", "0.05", "--halves", "1", "--home", home]);
    let status = game.wait(GAME);
    let text = game.text();
    assert!(status.success(), "{text}");
    let walker = line(&text, "[server] robot home1:");
    let moved: u64 =
        walker.split("stalled, ").nth(1).and_then(|r| r.split(' ').next()).and_then(|n| n.parse().ok()).unwrap();
    // Set lasts 5 s (417 ticks); the robot is told within a broadcast (0.5 s) and a grace.
    assert!(moved > 350, "{walker}");
    assert!(line(&text, "[server] robot away1:").contains("0 ticks asking to move in set after being told"));
}

/// SIGTERM to `nbh game` stops every process it started.
#[test]
fn a_game_stopped_by_sigterm_leaves_nothing_running() {
    let mut game = nbh(&["game", "--processes", "--players", "2", "--half-minutes", "1"]);
    game.line_with("kick-off with 4 of 4 robots", GAME);
    // SAFETY: a signal to our own child, which the guard reaps.
    unsafe { libc::kill(game.child.id() as libc::pid_t, libc::SIGTERM) };
    let status = game.wait(GAME);
    let text = game.text();
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(text.contains("stopped by SIGTERM") && text.contains("game: every process stopped"), "{text}");
    let pids = started_pids(&text);
    assert_eq!(pids.len(), 5, "{text}");
    assert!(pids.iter().all(|&p| gone(p)), "a process of the game is still running: {pids:?}");
}
