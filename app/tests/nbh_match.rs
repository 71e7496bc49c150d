//! `nbh match`: a short game of the compiled `nimbro` team against `chaser` runs to its end with a valid score,
//! follows the GameController's sequence, is the same for the same seed, and writes a replay.

use std::process::Command;

fn play(seed: &str, replay: Option<&std::path::Path>) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_nbh"));
    cmd.args(["match", "--players", "1", "--half-minutes", "0.5", "--seed", seed]);
    if let Some(r) = replay {
        cmd.arg("--replay").arg(r);
    }
    let out = cmd.output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn a_short_match_runs_to_the_end() {
    let replay = std::env::temp_dir().join(format!("nbh-match-{}.html", std::process::id()));
    let (code, out) = play("7", Some(&replay));
    assert_eq!(code, 0, "{out}");
    let last = out.lines().last().unwrap_or("");
    let score = last
        .strip_prefix("result: nimbro ")
        .and_then(|r| r.strip_suffix(" chaser"))
        .unwrap_or_else(|| panic!("{last}"));
    let (h, a) = score.split_once(':').unwrap();
    assert!(h.parse::<u32>().is_ok() && a.parse::<u32>().is_ok(), "{last}");
    // The GameController's sequence, in order, for both halves.
    let mut at = 0;
    for step in [
        "INITIAL → READY",
        "READY → SET",
        "SET → PLAYING",
        "half time: PLAYING → FINISHED",
        "second half: FINISHED → INITIAL (sides switched)",
        "SET → PLAYING",
        "full time: PLAYING → FINISHED",
    ] {
        at = out[at..]
            .find(step)
            .map(|i| at + i + step.len())
            .unwrap_or_else(|| panic!("`{step}` missing or out of order:\n{out}"));
    }
    assert!(out.contains("open it in a web browser"), "says how to open the replay:\n{out}");
    let html = std::fs::read_to_string(&replay).unwrap();
    assert!(html.contains("replay-data") && html.contains("nimbro vs chaser"));
    assert_eq!(play("7", None).1.lines().last(), Some(last), "same seed, same game");
}

#[test]
fn mcap_holds_the_world_and_every_robots_traces() {
    let path = std::env::temp_dir().join(format!("nbh-match-{}.mcap", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["match", "--players", "1", "--half-minutes", "0.2", "--mcap"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let trace = nbh_runtime::trace::read_trace(&path).expect("the MCAP reads back");
    use nbh_runtime::trace::TraceTable;
    let paths: Vec<&str> = (0..trace.layer_count()).map(|l| trace.layer_path(l)).collect();
    // The world, then nimbro's 27 layers (team, player, 5 body parts, 20 joints), then chaser's one.
    assert_eq!(paths.len(), 1 + 27 + 1, "{paths:?}");
    assert_eq!(paths[0], "world");
    for layer in [
        "home1/team/tactics",
        "home1/team/player/soccer",
        "home1/team/player/trunk/skills",
        "home1/team/player/left_leg/knee/servo",
    ] {
        assert!(paths.contains(&layer), "{layer} missing: {paths:?}");
    }
    assert_eq!(paths.last(), Some(&"away1/player/soccer"));
    assert!(trace.row_count(0) > 1000, "one world row per tick");
    assert_eq!(trace.column(0, 0).0, "ball.x");
}

#[test]
fn match_traces_read_back_exactly_as_recorded() {
    use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, play};
    use nbh_runtime::trace::{McapOptions, McapSink, MemorySink, TraceStream, TraceTable, read_mcap};
    let sink = (
        McapSink::new(std::io::Cursor::new(Vec::new()), "nimbro vs chaser", McapOptions::default()).unwrap(),
        MemorySink::new(),
    );
    let stream = TraceStream::new(sink).unwrap();
    let options = MatchOptions {
        players: 1,
        solo: [false; 2],
        seed: 5,
        half_minutes: Some(0.1),
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: Some(stream.tap()),
        bus: BusMode::Direct,
        vision: VisionMode::default(),
    };
    let outcome = play(
        &nbh_sim::SimConfig::kid_size(),
        TeamName::parse("nimbro").unwrap(),
        TeamName::parse("chaser").unwrap(),
        &options,
    )
    .unwrap();
    let (mcap, memory) = stream.finish(outcome.traces.unwrap().recorders).unwrap();
    let (back, kept) = (read_mcap(&mcap.into_inner().into_inner()).unwrap(), memory.into_trace());
    assert_eq!(back.program, "nimbro vs chaser");
    assert_eq!(back.layer_count(), 1 + 27 + 1);
    assert_eq!(back.row_count(0) as u64, outcome.ticks, "one world row per tick");
    for l in 0..kept.layer_count() {
        assert_eq!((back.layer_path(l), back.layer_period_ticks(l)), (kept.layer_path(l), kept.layer_period_ticks(l)));
        assert_eq!(back.layers[l].columns, kept.layers[l].columns, "names and kinds");
        assert_eq!(back.layers[l].ticks, kept.layers[l].ticks, "{}", back.layer_path(l));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.layers[l].values), bits(&kept.layers[l].values), "{}", back.layer_path(l));
    }
    assert!(kept.layers[1].ticks.len() > 100, "the robots' layers were recorded");
}

#[test]
fn unwritable_outputs_fail_before_the_game_starts() {
    for flag in ["--mcap", "--replay"] {
        let out = Command::new(env!("CARGO_BIN_EXE_nbh")).args(["match", flag, "/no/such/dir/x.out"]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(stderr.contains("/no/such/dir/x.out") && stderr.contains("directory exists"), "{stderr}");
        assert!(!stdout.contains("INITIAL → READY") && !stdout.contains("result:"), "no game was played: {stdout}");
    }
}

#[test]
fn bad_arguments_exit_2() {
    for args in [
        &["match", "--home", "nosuchteam"][..],
        &["match", "--players", "0"],
        &["match", "--half-minutes", "-1"],
        &["match", "--config", "/nonexistent.toml"],
        &["match", "--bus", "can"],
        &["match", "--vision", "photons"],
        &["penalty", "--away", "nosuchteam"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_nbh")).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn a_short_tournament_prints_its_statistics() {
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args([
            "tournament",
            "--home",
            "chaser",
            "--away",
            "chaser",
            "--games",
            "4",
            "--jobs",
            "2",
            "--players",
            "1",
            "--half-minutes",
            "0.5",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", String::from_utf8_lossy(&out.stderr));
    for line in [
        "tournament: chaser vs chaser, 4 games",
        "wins",
        "goal difference: mean ",
        "95% CI [",
        "possession",
        "falls per game",
        "time to first touch",
        "by side: home − away goals, mean ",
    ] {
        assert!(text.contains(line), "missing `{line}`:\n{text}");
    }
    // Seeded: the same call gives the same statistics, whatever the number of jobs.
    let again = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args([
            "tournament",
            "--home",
            "chaser",
            "--away",
            "chaser",
            "--games",
            "4",
            "--jobs",
            "1",
            "--players",
            "1",
            "--half-minutes",
            "0.5",
        ])
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&again.stdout), text);
    let bad = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["tournament", "--home", "chaser", "--away", "x"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn penalties_end_with_the_score_line() {
    let run =
        || Command::new(env!("CARGO_BIN_EXE_nbh")).args(["penalty", "--kicks", "5", "--seed", "3"]).output().unwrap();
    let out = run();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(out.status.code(), Some(0), "{text}");
    let last = text.lines().last().unwrap_or("");
    let counts =
        last.strip_prefix("penalties: ").and_then(|r| r.strip_suffix(" scored")).unwrap_or_else(|| panic!("{last}"));
    let (k, n) = counts.split_once('/').unwrap();
    assert_eq!(n, "5");
    assert!(k.parse::<u32>().unwrap() <= 5);
    assert_eq!(text.lines().filter(|l| l.starts_with("kick ")).count(), 5);
    assert_eq!(String::from_utf8_lossy(&run().stdout), text, "seeded");
    let bad = Command::new(env!("CARGO_BIN_EXE_nbh")).args(["penalty", "--kicks", "0"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn a_match_with_the_emulated_dynamixel_bus_runs_to_the_end() {
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["match", "--players", "1", "--half-minutes", "0.1", "--bus", "emulated", "--seed", "3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().last().is_some_and(|l| l.starts_with("result: nimbro ")), "{stdout}");
}
