//! The side switch at half time: home defends −x in the first half and +x in the second. Start
//! poses, goal attribution, own/opponent percepts, the packet's team order, re-entry and the
//! kick-off placement all follow, and the game stays deterministic.

use nbh_runtime::{Pose2, Vec2, Vec3};
use nbh_sim::world::Event;
use nbh_sim::{GameState, RobotCommand, SimConfig, Team, World};

fn short_game() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.game.initial_time = 0.24;
    c.game.ready_time = 1.2;
    c.game.set_time = 0.6;
    c.game.half_duration = 3.0;
    c.game.half_time_break = 0.48;
    c
}

/// Steps with `commands` until the second half has started (the game is back in initial).
fn to_second_half(w: &mut World, commands: &[RobotCommand]) {
    for _ in 0..5000 {
        if !w.game().first_half() {
            return;
        }
        w.step(commands);
    }
    panic!("the second half did not start");
}

fn mirrored(p: Pose2) -> Pose2 {
    Pose2::new(-p.x, -p.y, nbh_hal::body::gait::wrap_angle(p.theta + std::f64::consts::PI))
}

fn same_pose(a: Pose2, b: Pose2) -> bool {
    (a.x - b.x).abs() < 1e-9
        && (a.y - b.y).abs() < 1e-9
        && nbh_hal::body::gait::wrap_angle(a.theta - b.theta).abs() < 1e-9
}

#[test]
fn after_half_time_the_robots_walk_over_and_are_placed_mirrored_only_when_illegal_at_set() {
    let c = short_game();
    let mut w = World::new(&c, 1, 3, 3).unwrap();
    let first: Vec<Pose2> = (0..6).map(|i| w.robot(i).unwrap().pose).collect();
    assert!(w.defends_negative_x(Team::Home) && !w.defends_negative_x(Team::Away));
    assert!(first[..3].iter().all(|p| p.x < 0.0) && first[3..].iter().all(|p| p.x > 0.0));
    // The two teams' start poses are each other's turned by π about the centre mark.
    for k in 0..3 {
        assert!(same_pose(first[3 + k], mirrored(first[k])), "robot {k}: {:?} {:?}", first[k], first[3 + k]);
    }
    // Robots walk around in the first half; nobody is placed at the side switch itself.
    let walk = RobotCommand { walk: Vec3::new(0.2, 0.05, 0.3), ..Default::default() };
    let mut before = Vec::new();
    for _ in 0..5000 {
        if w.game().state() == GameState::Finished {
            before = (0..6).map(|i| w.robot(i).unwrap().pose).collect();
        }
        if !w.game().first_half() {
            break;
        }
        w.step(&[walk; 6]);
    }
    assert!(!w.defends_negative_x(Team::Home) && w.defends_negative_x(Team::Away));
    assert_eq!((w.attack_sign(Team::Home), w.attack_sign(Team::Away)), (-1.0, 1.0));
    for (i, p) in before.iter().enumerate() {
        assert!(same_pose(w.robot(i).unwrap().pose, *p), "robot {i} was moved at the side switch");
    }
    // They stand through ready, still in their first-half halves: illegal for the new side, so
    // the referee places each at its start pose of the new side at set.
    assert!(before[..3].iter().all(|p| p.x < 0.0) && before[3..].iter().all(|p| p.x > 0.0), "{before:?}");
    while w.game().state() != GameState::Set {
        w.step(&[]);
    }
    for (i, p) in first.iter().enumerate() {
        let now = w.robot(i).unwrap().pose;
        assert!(same_pose(now, mirrored(*p)), "robot {i}: {now:?}, first half {p:?}");
    }
}

#[test]
fn a_goal_into_the_positive_x_goal_counts_for_the_team_attacking_it() {
    let c = short_game();
    let mut w = World::new(&c, 2, 0, 0).unwrap();
    to_second_half(&mut w, &[]);
    w.set_game_state(GameState::Playing);
    let hl = w.field().half_length;
    w.place_ball(Vec2::new(hl - 0.7, 0.0), Vec2::new(3.0, 0.0));
    let mut goals = Vec::new();
    for _ in 0..100 {
        for e in w.step(&[]).iter() {
            if let Event::Goal { team } = e {
                goals.push(*team);
            }
        }
    }
    assert_eq!(goals, [Team::Away], "in the second half away attacks +x");
    assert_eq!(w.score(), [0, 1]);
    assert_eq!(w.game().kick_off(), Team::Home, "the team that conceded kicks off");
}

#[test]
fn own_and_opponent_goal_percepts_flip_at_half_time() {
    let mut c = short_game();
    c.camera.noise_base = 0.0;
    c.camera.noise_per_m = 0.0;
    c.camera.bearing_noise = 0.0;
    c.camera.miss_base = 0.0;
    c.camera.miss_per_m = 0.0;
    c.camera.elevation_noise = 0.0;
    let mut w = World::new(&c, 3, 1, 0).unwrap();
    let look = |w: &mut World| {
        w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
        w.percepts(0)
    };
    let hl = w.field().half_length;
    let p = look(&mut w);
    assert!((p.own_goal.pos - Vec2::new(-hl, 0.0)).norm() < 1e-9);
    assert!((p.opponent_goal.pos - Vec2::new(hl, 0.0)).norm() < 1e-9);
    let first_marks = p.markers;
    to_second_half(&mut w, &[]);
    let p = look(&mut w);
    assert!((p.own_goal.pos - Vec2::new(hl, 0.0)).norm() < 1e-9, "{:?}", p.own_goal);
    assert!((p.opponent_goal.pos - Vec2::new(-hl, 0.0)).norm() < 1e-9);
    assert!((p.markers[0].pos - first_marks[2].pos).norm() < 1e-9, "own penalty mark is now at +x");
    // The posts of the goal the robot defends, left and right as seen by their defender: facing
    // the goal from the centre, the defender's left post is on the robot's right.
    assert!(p.goalposts[0].pos.y < 0.0 && p.goalposts[1].pos.y > 0.0);
    assert!(p.goalposts[0].pos.x > hl - 0.5 && p.goalposts[2].pos.x < 0.5 - hl);
}

#[test]
fn the_packet_lists_the_negative_x_team_first_and_says_which_half() {
    let mut c = short_game();
    c.game.removal_time = 100.0;
    let mut w = World::new(&c, 4, 1, 2).unwrap();
    let p = w.gc_packet();
    assert!(p.first_half);
    assert_eq!((p.teams[0].team_number, p.teams[1].team_number), (1, 2));
    to_second_half(&mut w, &[]);
    assert!(w.remove_robot(2), "away player 2");
    let p = w.gc_packet();
    assert!(!p.first_half);
    assert_eq!((p.teams[0].team_number, p.teams[1].team_number), (2, 1), "away defends −x now");
    assert_eq!((p.teams[0].field_player_colour, p.teams[1].field_player_colour), (1, 0), "colours stay");
    assert_eq!(p.teams[0].players[1].penalty, 5, "the record follows the team");
    assert_eq!(p.teams[1].players[1].penalty, 0);
    assert_eq!(p.kicking_team, 2, "away kicks off the second half");
}

#[test]
fn a_removed_robot_re_enters_in_its_own_half_of_the_second_half() {
    let mut c = short_game();
    c.game.removal_time = 0.5;
    let mut w = World::new(&c, 5, 1, 0).unwrap();
    to_second_half(&mut w, &[]);
    assert!(w.remove_robot(0));
    let mut back = false;
    for _ in 0..100 {
        back |= w.step(&[]).iter().any(|e| *e == Event::ReEntered { robot: 0 });
    }
    assert!(back);
    let p = w.robot(0).unwrap().pose;
    assert!(p.x > 0.0, "home's own half is +x now: {p:?}");
}

#[test]
fn robots_in_illegal_kick_off_positions_are_placed_at_set() {
    let c = short_game();
    let mut w = World::new(&c, 6, 2, 2).unwrap();
    let start: Vec<Pose2> = (0..4).map(|i| w.robot(i).unwrap().pose).collect();
    // Home kicks off. Home 1 stands in the opponent half; away 1 (defending) inside the centre
    // circle; home 2 in the centre circle, legal for the kicking team; away 2 stays put.
    w.place_robot(0, Pose2::new(1.0, 0.5, 0.0));
    w.place_robot(2, Pose2::new(0.3, 0.0, std::f64::consts::PI));
    w.place_robot(1, Pose2::new(-0.3, 0.2, 0.0));
    while w.game().state() != GameState::Set {
        w.step(&[]);
    }
    assert!(same_pose(w.robot(0).unwrap().pose, start[0]), "placed back");
    assert!(same_pose(w.robot(2).unwrap().pose, start[2]), "placed out of the centre circle");
    assert!(same_pose(w.robot(1).unwrap().pose, Pose2::new(-0.3, 0.2, 0.0)), "legal: not moved");
    assert!(same_pose(w.robot(3).unwrap().pose, start[3]));
}

/// Two halves of scripted walking and kicking; every snapshot as JSON.
fn scripted(seed: u64) -> (Vec<u8>, World) {
    let c = short_game();
    let mut w = World::new(&c, seed, 2, 2).unwrap();
    let mut log = Vec::new();
    while !w.game().over() {
        let mut commands = [RobotCommand::default(); 4];
        for (i, command) in commands.iter_mut().enumerate() {
            let p = w.percepts(i);
            if p.ball.conf > 0.0 {
                let b = p.ball.pos;
                command.walk = Vec3::new(0.25, 0.0, 0.8 * b.y.atan2(b.x));
            } else {
                command.walk = Vec3::new(0.0, 0.0, 0.6);
            }
            log.extend(serde_json::to_vec(&p).unwrap());
        }
        let events = w.step(&commands);
        log.extend(serde_json::to_vec(&events.iter().collect::<Vec<_>>()).unwrap());
        log.extend(serde_json::to_vec(&w.snapshot()).unwrap());
        log.extend(w.gc_packet().encode());
    }
    (log, w)
}

#[test]
fn a_game_with_the_side_switch_is_deterministic() {
    let (a, wa) = scripted(7);
    let (b, wb) = scripted(7);
    assert!(a == b, "trajectories differ");
    assert_eq!(wa, wb);
    assert!(!wa.game().first_half() && wa.game().over());
    let (c, _) = scripted(8);
    assert!(a != c);
}
