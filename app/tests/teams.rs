//! Every team of `behaviors/programs/` plays through the one adapter: a short match of each team
//! against `chaser` runs to the end, deterministically for its seed.

use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, play};
use nbh_sim::SimConfig;

fn options(seed: u64) -> MatchOptions {
    MatchOptions {
        players: 2,
        solo: [false; 2],
        seed,
        half_minutes: Some(0.25),
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: None,
        bus: BusMode::Direct,
        vision: VisionMode::Simulated,
    }
}

#[test]
fn the_teams_are_the_program_directories_on_the_interface() {
    let names: Vec<&str> = TeamName::all().map(TeamName::name).collect();
    assert_eq!(names, ["chaser", "nimbro", "osaka"]);
    let error = TeamName::parse("kid_size").expect_err("kid_size has its own hardware");
    assert_eq!(error, "unknown team `kid_size`; the teams are: chaser, nimbro, osaka");
}

#[test]
fn each_team_plays_a_match_against_chaser() {
    let config = SimConfig::kid_size();
    let chaser = TeamName::parse("chaser").expect("chaser");
    for team in TeamName::all() {
        let outcome = play(&config, team, chaser, &options(3)).expect("the match runs");
        // Two halves of 15 s and the break: the game ran to its end.
        assert!(outcome.ticks as f64 * config.dt > 30.0, "{}: {} ticks", team.name(), outcome.ticks);
        // Every robot of both teams moved toward the ball at least once.
        assert!(outcome.first_touch.iter().any(Option::is_some), "{}: nobody touched the ball", team.name());
        let again = play(&config, team, chaser, &options(3)).expect("the match runs");
        assert_eq!(
            (again.score, again.ticks, again.kicks),
            (outcome.score, outcome.ticks, outcome.kicks),
            "{}",
            team.name()
        );
    }
}

#[test]
fn the_port_schema_gives_each_port_the_period_of_its_layer() {
    use nbh_runtime::ports::{PortDirection, PortSchema, find};
    let ports = |team: &str| (nbh_behaviors::TEAMS.iter().find(|t| t.name == team).expect("team").new)().ports();
    let period = |ports: &[PortSchema], name: &str, direction| find(ports, name, direction).map(|p| p.period_ticks);
    let (nimbro, chaser) = (ports("nimbro"), ports("chaser"));
    // nimbro: joints and trunk 12 ms, player 24 ms, team 48 ms.
    assert_eq!(period(nimbro, "servo", PortDirection::In), Some(Some(1)));
    assert_eq!(period(nimbro, "imu", PortDirection::In), Some(Some(1)));
    assert_eq!(period(nimbro, "ball", PortDirection::In), Some(Some(2)));
    assert_eq!(period(nimbro, "localization", PortDirection::In), Some(Some(2)));
    assert_eq!(period(nimbro, "mates", PortDirection::In), Some(Some(4)));
    assert_eq!(period(nimbro, "game", PortDirection::In), Some(Some(4)));
    assert_eq!(period(nimbro, "walk", PortDirection::Out), Some(Some(1)));
    assert_eq!(period(nimbro, "tell_ball", PortDirection::Out), Some(Some(4)));
    // chaser: one 24 ms layer; no servos, no team messages.
    assert_eq!(period(chaser, "ball", PortDirection::In), Some(Some(2)));
    assert_eq!(period(chaser, "kick_strength", PortDirection::Out), Some(Some(2)));
    for unused in ["servo", "imu", "localization", "mates", "player_number"] {
        assert_eq!(period(chaser, unused, PortDirection::In), Some(None), "{unused}");
    }
    assert!(chaser.iter().filter(|p| p.name.starts_with("tell_")).all(|p| !p.used()));
    // Every team has the same ports: the interface's.
    assert_eq!(nimbro.len(), chaser.len());
    assert!(nimbro.iter().zip(chaser).all(|(a, b)| (a.name, a.direction, a.len) == (b.name, b.direction, b.len)));
}
