//! The simulator's step must be the programs' base period: a match, a penalty and `nbh match`
//! with any other `dt` stop before the first tick with an error naming both values.

use std::process::Command;

use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, penalty, play};
use nbh_sim::SimConfig;

fn team(name: &str) -> TeamName {
    TeamName::parse(name).expect("a team of behaviors/programs/")
}

fn options() -> MatchOptions {
    MatchOptions {
        players: 1,
        seed: 1,
        half_minutes: Some(0.1),
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: None,
        bus: BusMode::Direct,
        vision: VisionMode::Simulated,
    }
}

#[test]
fn a_match_with_another_step_than_12_ms_is_refused() {
    let mut config = SimConfig::kid_size();
    config.dt = 0.01;
    config.validate().unwrap(); // a valid simulator step, just not the programs'
    for (home, away, named) in [(team("nimbro"), team("chaser"), "nimbro"), (team("osaka"), team("nimbro"), "osaka")] {
        let e = play(&config, home, away, &options()).err().expect("refused");
        assert!(e.contains("`dt` = 0.01 s") && e.contains(&format!("team `{named}`")), "{e}");
        assert!(e.contains("(12 ms)") && e.contains("set `dt = 0.012`"), "{e}");
    }
    let e = penalty(&config, team("chaser"), team("nimbro"), 1, BusMode::Direct).expect_err("refused");
    assert!(e.contains("`dt` = 0.01 s") && e.contains("team `chaser`"), "{e}");
    // The programs' own period passes.
    config.dt = 0.012;
    assert!(penalty(&config, team("chaser"), team("nimbro"), 1, BusMode::Direct).is_ok());
}

#[test]
fn nbh_match_exits_2_on_a_step_that_is_not_the_base_period() {
    let path = std::env::temp_dir().join(format!("nbh-base-period-{}.toml", std::process::id()));
    std::fs::write(&path, "dt = 0.024\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["match", "--players", "1", "--half-minutes", "0.1", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("`dt` = 0.024 s") && stderr.contains("(12 ms)"), "{stderr}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("INITIAL → READY"), "no tick was played");
}
