//! Determinism: the same seed gives byte-identical trajectories (physics, sensors, network),
//! different seeds give different ones.

use nbh_hal::body::Side;
use nbh_runtime::Vec3;
use nbh_sim::network::SimNetwork;
use nbh_sim::{Kick, RobotCommand, SimConfig, World};

/// A scripted 2 v 2 match segment: every robot walks towards the ball and kicks when close.
/// Returns the JSON of every snapshot, percept, IMU reading and delivered message, plus the
/// final world.
fn run(seed: u64, ticks: usize) -> (Vec<u8>, World) {
    let config = SimConfig::kid_size();
    let mut world = World::new(&config, seed, 2, 2).unwrap();
    let mut net = SimNetwork::new(&config.network, config.dt, seed, 2, 2);
    let mut log = Vec::new();
    for t in 0..ticks {
        let mut commands = [RobotCommand::default(); 4];
        for (i, c) in commands.iter_mut().enumerate() {
            let p = world.percepts(i);
            let imu = world.imu(i);
            if p.ball.conf > 0.0 {
                let b = p.ball.pos;
                c.walk = Vec3::new(0.25 * b.x.clamp(-1.0, 1.0), 0.1 * b.y.clamp(-1.0, 1.0), 0.8 * b.y.atan2(b.x));
                if b.norm() < 0.3 {
                    c.walk = Vec3::zeros();
                    c.kick = Some(Kick { leg: Side::Left, strength: 0.8, yaw: 0.0 });
                }
            } else {
                c.walk = Vec3::new(0.0, 0.0, 0.6);
            }
            log.extend(serde_json::to_vec(&(p, imu)).unwrap());
            if t % 10 == 0 {
                net.send(i, t as u64, &[i as u8, t as u8]).unwrap();
            }
            while let Some(m) = net.receive(i, t as u64) {
                log.extend(&m.bytes);
            }
        }
        let events = world.step(&commands);
        log.extend(serde_json::to_vec(&events.iter().collect::<Vec<_>>()).unwrap());
        log.extend(serde_json::to_vec(&world.snapshot()).unwrap());
    }
    (log, world)
}

#[test]
fn same_seed_gives_byte_identical_results() {
    let (a, wa) = run(42, 6000);
    let (b, wb) = run(42, 6000);
    assert!(a == b, "trajectories differ");
    assert_eq!(wa, wb);
    // The script does something: the game reached playing and robots moved.
    assert!(wa.game().state() != nbh_sim::GameState::Initial);
}

#[test]
fn different_seeds_differ() {
    let (a, wa) = run(1, 4000);
    let (b, wb) = run(2, 4000);
    assert!(a != b);
    assert_ne!(wa, wb);
    assert_ne!(wa.snapshot(), wb.snapshot());
}
