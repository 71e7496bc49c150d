//! The example team of docs/teams.md (`behaviors/examples/striker/`), loaded from its directory
//! and interpreted, scores against `chaser` in the simulator on a fixed seed: a short 1 v 1
//! game, played with the library's pieces (the world, the one interface adapter, the
//! GameController's packets), as `nbh match` plays one.

use std::path::PathBuf;

use nbh_app::game::{BusMode, TeamName};
use nbh_app::teams::{Brain, BrainSetup, CameraModel, Hardware, InterfaceBrain};
use nbh_interp::{InterfaceProgram, Source, load};
use nbh_sim::{Packet, RobotCommand, SimConfig, SimNetwork, World};

/// Plays a game of `half_minutes` per half, 1 v 1, and returns the score (home, away).
fn play(seed: u64, half_minutes: f64) -> [u8; 2] {
    let mut config = SimConfig::kid_size();
    config.game.half_duration = half_minutes * 60.0;
    config.validate().unwrap();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../behaviors/examples/striker");
    let loaded = load(&Source { paths: vec![dir], program: None }, nbh_compiler::diagnostics::Color::Never)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(loaded.warnings.is_empty(), "{}", loaded.warnings);
    let setup = |robot| BrainSetup { robot, seed, bus: BusMode::Direct, dt: config.dt };
    let striker = InterfaceProgram::new(loaded.plan.clone()).unwrap();
    let mut brains: Vec<Box<dyn Brain>> = vec![
        Box::new(InterfaceBrain::new(Box::new(striker), &setup(0)).unwrap()),
        TeamName::parse("chaser").unwrap().brain(&setup(1)).unwrap(),
    ];
    let mut world = World::new(&config, seed, 1, 1).unwrap();
    let mut network = SimNetwork::new(&config.network, config.dt, seed, 1, 1);
    let mut vision = CameraModel;
    let mut packet: Option<Packet> = None;
    let mut commands = vec![RobotCommand::default(); 2];
    let limit = ((config.game.half_duration * 2.0 + config.game.half_time_break) / config.dt * 4.0) as u64;
    while !world.game().over() {
        assert!(world.tick() < limit, "the game did not end");
        if world.gc_broadcast_due() || packet.is_none() {
            packet = Packet::decode(&world.gc_packet().encode()).ok();
        }
        let mut hw =
            Hardware { world: &mut world, vision: &mut vision, packet: packet.as_ref(), network: &mut network };
        for (i, brain) in brains.iter_mut().enumerate() {
            commands[i] = brain.think(&mut hw, i, None);
        }
        world.step(&commands);
    }
    world.game().score()
}

#[test]
fn the_example_team_from_its_directory_scores_against_chaser() {
    // The default game: two halves of 10 minutes (seed 1 ends 2:2).
    let score = play(1, 10.0);
    assert!(score[0] >= 1, "the example team scored no goal: {}:{} against chaser", score[0], score[1]);
}
