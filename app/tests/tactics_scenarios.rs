//! Scenario tests of `nimbro`'s team level (issue 15, part 4: the tactics of the paper's section
//! 8): robots of one team in the simulator, with the team network between them; each test
//! asserts the roles the robots play (their `role` outputs, as the replay shows them).

use nbh_app::game::{BusMode, Robots, TeamName};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{GameState, RobotCommand, SimConfig, World};

/// A world in playing with `n` robots of `team` (home) and none away.
fn setup(team: &str, seed: u64, n: usize) -> (World, Robots) {
    let config = SimConfig::kid_size();
    let mut world = World::new(&config, seed, n, 0).expect("world");
    world.set_game_state(GameState::Playing);
    let team = TeamName::parse(team).expect("a team");
    let robots = Robots::new(&config, &vec![team; n], seed, BusMode::Direct, n).expect("robots");
    (world, robots)
}

/// Runs `seconds`, calling `each` after every tick with the robots' roles.
fn run(world: &mut World, robots: &mut Robots, seconds: f64, mut each: impl FnMut(&World, &[&str])) {
    let mut commands = vec![RobotCommand::default(); world.robot_count()];
    let ticks = (seconds / world.config().dt) as u64;
    for _ in 0..ticks {
        robots.think(world, &mut commands);
        world.step(&commands);
        let roles: Vec<&str> = (0..world.robot_count()).map(|i| robots.role(i)).collect();
        each(world, &roles);
    }
}

#[test]
fn the_field_player_at_the_ball_claims_it_and_its_teammate_defends() {
    for seed in [1, 2] {
        // A goalie and two field players; the ball just in front of player 2 (robot 1).
        let (mut world, mut robots) = setup("nimbro", seed, 3);
        world.place_robot(0, Pose2::new(-2.6, 0.0, 0.0));
        world.place_robot(1, Pose2::new(0.6, 0.6, 0.0));
        world.place_robot(2, Pose2::new(0.0, -0.8, 0.0));
        world.place_ball(Vec2::new(1.0, 0.6), Vec2::zeros());
        let (mut claimed, mut both_defend) = (0, 0);
        run(&mut world, &mut robots, 6.0, |_, roles| {
            claimed += usize::from(roles[1] == "striker" && roles[2] == "defender");
            both_defend += usize::from(roles[1] == "defender" && roles[2] == "defender");
            assert_eq!(roles[0], "goalie", "player 1 keeps the goal");
        });
        // Claims travel in team messages (every 96 ms, with latency and loss): most of 6 s.
        assert!(claimed > 250, "seed {seed}: player 2 controlled the ball in {claimed} of 500 ticks");
        assert_eq!(both_defend, 0, "seed {seed}: both field players defended at once");
    }
}

#[test]
fn the_goalkeeper_turns_field_player_for_a_ball_close_to_it() {
    let (mut world, mut robots) = setup("nimbro", 3, 2);
    world.remove_robot(1);
    world.place_robot(0, Pose2::new(-2.6, 0.0, 0.0));
    world.place_ball(Vec2::new(-0.5, 0.0), Vec2::zeros());
    let mut before = Vec::new();
    run(&mut world, &mut robots, 2.0, |_, roles| before.push(roles[0].to_string()));
    assert!(before.iter().skip(50).all(|r| r == "goalie"), "a far ball: the goalkeeper keeps the goal");
    // The ball comes within 0.9 m: it clears (plays striker), while it tells its team `goalie`.
    world.place_ball(Vec2::new(-2.0, 0.2), Vec2::zeros());
    let mut cleared = false;
    run(&mut world, &mut robots, 10.0, |w, roles| {
        cleared |= (w.ball().pos - Vec2::new(-2.0, 0.2)).norm() > 0.3;
        assert_eq!(roles[0], "goalie", "the role it tells stays goalie");
    });
    assert!(cleared, "the goalkeeper did not play the ball within 10 s");
}

#[test]
fn the_lineup_of_field_players_has_no_goalkeeper_and_variants_are_checked() {
    let (mut world, mut robots) = setup("nimbro+field", 4, 2);
    world.place_ball(Vec2::new(1.0, 0.0), Vec2::zeros());
    let mut goalie = false;
    run(&mut world, &mut robots, 3.0, |_, roles| goalie |= roles.contains(&"goalie"));
    assert!(!goalie, "nimbro+field: every robot is a field player");
    let team = TeamName::parse("nimbro+solo+field").expect("two variants");
    assert_eq!(team.name(), "nimbro+solo+field");
    assert!(team.config().solo && team.config().lineup == nbh_runtime::robot::Lineup::Field);
    assert!(TeamName::parse("nimbro").expect("nimbro") != team);
    let err = TeamName::parse("nimbro+fast").expect_err("an unknown variant is refused");
    assert!(err.contains("unknown variant `+fast`") && err.contains("`+solo`"), "{err}");
}
