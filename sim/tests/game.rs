//! The GameController sequence in the world: initial → ready → set → playing → finished, two
//! halves, kick-off alternation, nobody moves in set, ball back at the centre for the kick-off.

use nbh_runtime::{Vec2, Vec3};
use nbh_sim::gamecontroller::Transition;
use nbh_sim::world::Event;
use nbh_sim::{GameState, Packet, RobotCommand, SimConfig, Team, World};

fn short_game() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.game.initial_time = 0.24;
    c.game.ready_time = 1.2;
    c.game.set_time = 0.6;
    c.game.half_duration = 3.0;
    c.game.half_time_break = 0.48;
    c
}

#[test]
fn the_state_sequence_of_a_whole_game_is_respected() {
    let c = short_game();
    let mut w = World::new(&c, 3, 1, 1).unwrap();
    let mut transitions = Vec::new();
    let mut first_half_at = Vec::new();
    for _ in 0..5000 {
        for e in w.step(&[]).iter() {
            if let Event::State(Transition { to, .. }) = e {
                transitions.push(*to);
                first_half_at.push(w.game().first_half());
            }
        }
        if w.game().over() {
            break;
        }
    }
    use GameState::*;
    assert_eq!(transitions, [Ready, Set, Playing, Finished, Initial, Ready, Set, Playing, Finished]);
    assert_eq!(first_half_at, [true, true, true, true, false, false, false, false, false]);
    assert!(w.game().over());
    assert_eq!(w.game().kick_off(), Team::Away, "the second half's kick-off goes to the other team");
    // Remaining time is counted only in playing.
    assert_eq!(w.game().secs_remaining(), 0.0);
}

#[test]
fn nobody_moves_in_set_and_the_motion_is_counted() {
    let c = short_game();
    let mut w = World::new(&c, 4, 2, 2).unwrap();
    let walk = RobotCommand { walk: Vec3::new(0.3, 0.1, 0.5), ..Default::default() };
    let commands = [walk; 4];
    let mut in_set = 0;
    let mut moved_in_ready = false;
    let mut last = w.snapshot();
    for _ in 0..400 {
        w.step(&commands);
        // The state the robots acted in (transitions happen at the start of a step).
        let state = w.game().state();
        let now = w.snapshot();
        if state == GameState::Set {
            in_set += 1;
            for (a, b) in last.robots.iter().zip(&now.robots) {
                assert_eq!(a.pose, b.pose, "a robot moved in set");
            }
        }
        if state == GameState::Ready {
            moved_in_ready |= last.robots.iter().zip(&now.robots).any(|(a, b)| a.pose != b.pose);
        }
        if state == GameState::Initial {
            assert_eq!(last.robots, now.robots, "a robot moved in initial");
        }
        last = now;
    }
    assert!(in_set > 10, "the test saw set");
    assert!(moved_in_ready, "robots may walk in ready");
    for r in 0..4 {
        assert!(w.robot(r).unwrap().illegal_motion_ticks >= in_set);
    }
}

#[test]
fn kicks_are_ignored_outside_playing_and_the_ball_is_at_the_centre_for_kick_off() {
    let c = short_game();
    let mut w = World::new(&c, 5, 1, 0).unwrap();
    w.place_ball(Vec2::new(1.0, 1.0), Vec2::new(0.5, 0.0));
    let mut seen_set = false;
    while w.game().state() != GameState::Playing {
        let kick = nbh_sim::Kick { leg: nbh_hal::body::Side::Left, strength: 1.0, yaw: 0.0 };
        w.step(&[RobotCommand { kick: Some(kick), ..Default::default() }]);
        if w.game().state() != GameState::Playing {
            assert_eq!(w.robot(0).unwrap().activity, nbh_sim::Activity::Walking);
        }
        if w.game().state() == GameState::Set {
            seen_set = true;
            assert_eq!(w.ball().pos, Vec2::zeros());
        }
    }
    assert!(seen_set);
}

#[test]
fn the_world_sends_the_packets_a_gamecontroller_sends() {
    let c = short_game();
    let mut w = World::new(&c, 6, 2, 1).unwrap();
    let mut packets = Vec::new();
    for _ in 0..300 {
        if w.gc_broadcast_due() {
            let p = w.gc_packet();
            let bytes = p.encode();
            assert_eq!(Packet::decode(&bytes), Ok(p));
            packets.push(p);
        }
        w.step(&[]);
    }
    // 2 Hz: 300 ticks of 12 ms are 3.6 s → 8 broadcasts (at ticks 0, 42, ..., 294).
    assert_eq!(packets.len(), 8);
    assert!(packets.windows(2).all(|p| p[1].packet_number == p[0].packet_number.wrapping_add(1)));
    assert_eq!(packets[0].state, GameState::Initial);
    assert!(packets.iter().any(|p| p.state == GameState::Playing));
    let p = packets[0];
    assert_eq!((p.players_per_team, p.teams[0].team_number, p.teams[1].team_number), (2, 1, 2));
    assert_eq!(p.kicking_team, 1);
    assert!(p.first_half);
}

#[test]
fn a_removed_robot_is_reported_penalised_and_re_enters() {
    let mut c = short_game();
    c.game.removal_time = 2.0;
    let mut w = World::new(&c, 7, 1, 1).unwrap();
    assert!(w.remove_robot(1));
    assert!(!w.remove_robot(1), "already removed");
    assert!(!w.remove_robot(9));
    let p = w.gc_packet();
    assert_eq!(p.teams[1].players[0].penalty, 5);
    assert_eq!(p.teams[1].players[0].secs_till_unpenalised, 2);
    let mut back = false;
    for _ in 0..300 {
        back |= w.step(&[]).iter().any(|e| *e == Event::ReEntered { robot: 1 });
    }
    assert!(back);
    assert_eq!(w.gc_packet().teams[1].players[0].penalty, 0);
}
