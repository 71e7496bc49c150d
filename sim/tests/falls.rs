//! Falls without a contact: walking fast and turning make a robot fall at the configured rates
//! (which grow with the square of the speed's share of the gait's limits), a standing robot
//! never falls, and a kick makes the kicker fall with its configured chance.

use nbh_hal::body::Side;
use nbh_runtime::{Pose2, Vec2, Vec3};
use nbh_sim::world::Event;
use nbh_sim::{Activity, GameState, Kick, RobotCommand, SimConfig, World};

/// A long field (30 m), no contact falls, no odometry noise.
fn long_field() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.field.length = 30.0;
    c.field.width = 20.0;
    c.robot.odometry_noise = 0.0;
    c.robot.heading_noise = 0.0;
    c.contact.walk_falls_per_minute = 0.0;
    c.contact.turn_falls_per_minute = 0.0;
    c.contact.kick_fall_chance = 0.0;
    c
}

/// Robot 0 follows `command` for `seconds`; returns the falls and the falls the configured rates
/// predict from the gait's velocity of each tick.
fn falls_while(c: &SimConfig, seed: u64, command: RobotCommand, seconds: f64) -> (u32, f64) {
    let mut w = World::new(c, seed, 1, 0).unwrap();
    w.set_game_state(GameState::Playing);
    w.place_robot(0, Pose2::new(-14.0, 0.0, 0.0));
    let params = *nbh_hal::body::GaitEngine::new(c.dt).params();
    let (mut falls, mut expected) = (0, 0.0);
    for _ in 0..(seconds / c.dt) as usize {
        falls += w.step(&[command]).iter().filter(|e| matches!(e, Event::Fall { .. })).count() as u32;
        if w.robot(0).unwrap().activity == Activity::Walking {
            let v = w.gait_output(0).unwrap().velocity;
            let speed = (v.x.abs() / params.max_vx).max(v.y.abs() / params.max_vy).min(1.0);
            let turn = (v.z.abs() / params.max_vtheta).min(1.0);
            let (walk, turning) = (c.contact.walk_falls_per_minute, c.contact.turn_falls_per_minute);
            expected += c.dt / 60.0 * (walk * speed * speed + turning * turn * turn);
        }
        // Back to the start before the far line (the gait ramps up again).
        if w.robot(0).unwrap().pose.x > 13.0 {
            w.place_robot(0, Pose2::new(-14.0, 0.0, 0.0));
        }
    }
    (falls, expected)
}

#[test]
fn walking_fast_falls_at_the_configured_rate() {
    let mut c = long_field();
    c.contact.walk_falls_per_minute = 10.0;
    let full = RobotCommand { walk: Vec3::new(0.3, 0.0, 0.0), ..Default::default() };
    let (falls, expected) = falls_while(&c, 4, full, 300.0);
    // Down 4.8 s after each fall: about 30 falls in 300 s.
    assert!(expected > 20.0, "mostly at full speed: {expected}");
    assert!((f64::from(falls) - expected).abs() < 3.0 * expected.sqrt(), "{falls} falls, {expected:.1} expected");
    // Half the speed: a quarter of the rate per walking second (more of the 300 s are walked).
    let half = RobotCommand { walk: Vec3::new(0.15, 0.0, 0.0), ..Default::default() };
    let (slow, slow_expected) = falls_while(&c, 4, half, 300.0);
    assert!(slow_expected < 0.5 * expected, "{slow_expected} vs {expected}");
    assert!((f64::from(slow) - slow_expected).abs() < 3.0 * slow_expected.sqrt() + 1.0, "{slow} vs {slow_expected:.1}");
}

#[test]
fn turning_falls_sideways_at_the_configured_rate_and_standing_never_falls() {
    let mut c = long_field();
    c.contact.turn_falls_per_minute = 20.0;
    c.contact.walk_falls_per_minute = 60.0;
    let turn = RobotCommand { walk: Vec3::new(0.0, 0.0, 1.2), ..Default::default() };
    let (falls, expected) = falls_while(&c, 5, turn, 300.0);
    assert!((f64::from(falls) - expected).abs() < 3.0 * expected.sqrt(), "{falls} falls, {expected:.1} expected");
    assert!(falls > 20);
    assert_eq!(falls_while(&c, 5, RobotCommand::default(), 300.0).0, 0, "standing never falls");
}

#[test]
fn a_kick_makes_the_kicker_fall_with_its_chance_after_the_ball_is_kicked() {
    for (chance, falls_expected) in [(1.0, true), (0.0, false)] {
        let mut c = long_field();
        c.contact.kick_fall_chance = chance;
        let mut w = World::new(&c, 2, 1, 0).unwrap();
        w.set_game_state(GameState::Playing);
        w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
        w.place_ball(Vec2::new(c.robot.radius + c.ball.radius + 0.01, c.kick.foot_offset), Vec2::zeros());
        let kick = RobotCommand { kick: Some(Kick { leg: Side::Left, strength: 1.0, yaw: 0.0 }), ..Default::default() };
        let mut events = w.step(&[kick]).iter().copied().collect::<Vec<_>>();
        for _ in 0..300 {
            events.extend(w.step(&[]).iter().copied());
        }
        let kicked = events.iter().position(|e| matches!(e, Event::Kick { .. })).expect("the kick met the ball");
        let fell = events.iter().position(|e| matches!(e, Event::Fall { robot: 0 }));
        assert_eq!(fell.is_some(), falls_expected, "{events:?}");
        if let Some(fell) = fell {
            assert_eq!(fell, kicked + 1, "it falls at the contact, after the kick: {events:?}");
            assert!(w.ball().pos.x > 2.0, "the ball was kicked all the same");
        }
    }
}
