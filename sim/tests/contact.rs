//! The contact model: a contact is one event from the moment two robots touch until they
//! separate, so a robot that keeps pushing another gets one fall draw, not one per tick.

use nbh_runtime::{Pose2, Vec3};
use nbh_sim::world::Event;
use nbh_sim::{GameState, RobotCommand, SimConfig, World};

fn pushing_world(fall_per_speed: f64) -> (SimConfig, World) {
    let mut c = SimConfig::kid_size();
    c.robot.odometry_noise = 0.0;
    c.robot.heading_noise = 0.0;
    c.contact.safe_speed = 0.0;
    c.contact.fall_per_speed = fall_per_speed;
    let mut w = World::new(&c, 11, 1, 1).unwrap();
    w.set_game_state(GameState::Playing);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    w.place_robot(1, Pose2::new(0.5, 0.0, std::f64::consts::PI));
    (c, w)
}

#[test]
fn robots_pushing_each_other_get_one_fall_draw_per_contact() {
    // Certain falls: one contact makes each robot fall once. While they lie and get up and push
    // on, they stay in contact, so there is no new draw.
    let (c, mut w) = pushing_world(1e6);
    let walk = RobotCommand { walk: Vec3::new(0.1, 0.0, 0.0), ..Default::default() };
    let mut falls = 0;
    let mut touching = 0;
    for _ in 0..1500 {
        let f = w.step(&[walk, walk]).iter().filter(|e| matches!(e, Event::Fall { .. })).count();
        falls += f;
        let d = (w.robot(0).unwrap().pose.position() - w.robot(1).unwrap().pose.position()).norm();
        touching += usize::from(d < 2.0 * c.robot.radius + 0.01);
    }
    assert!(touching > 600, "the robots kept pushing: {touching} ticks in contact, {falls} falls");
    assert_eq!(falls, 2, "falls from one long contact");
}

#[test]
fn robots_that_separate_and_meet_again_get_a_new_draw() {
    // Certain falls: every new contact makes both fall, so two meetings give four falls. Robot 1
    // stands; robot 0 walks into it, backs off and comes again.
    let (_, mut w) = pushing_world(1e6);
    let forward = RobotCommand { walk: Vec3::new(0.2, 0.0, 0.0), ..Default::default() };
    let back = RobotCommand { walk: Vec3::new(-0.1, 0.0, 0.0), ..Default::default() };
    let mut falls = 0;
    for phase in 0..4 {
        // Meet, wait for the get-up, back off; then meet again.
        let command = if phase % 2 == 0 { forward } else { back };
        for _ in 0..600 {
            falls +=
                w.step(&[command, RobotCommand::default()]).iter().filter(|e| matches!(e, Event::Fall { .. })).count();
        }
    }
    assert_eq!(falls, 4);
}
