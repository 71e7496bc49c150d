//! Physics: friction stopping distance, kick impulse, post bounce, fall and get-up timing,
//! dives, walking under the gait limits.

use nbh_hal::body::Side;
use nbh_runtime::{Pose2, Vec2, Vec3};
use nbh_sim::world::Event;
use nbh_sim::{Activity, Dive, GameState, Kick, RobotCommand, SimConfig, World};

fn playing(config: &SimConfig, home: usize, away: usize) -> World {
    let mut w = World::new(config, 1, home, away).unwrap();
    w.set_game_state(GameState::Playing);
    w
}

fn quiet() -> SimConfig {
    let mut c = SimConfig::kid_size();
    c.robot.odometry_noise = 0.0;
    c.robot.heading_noise = 0.0;
    c.kick.speed_noise = 0.0;
    c.kick.angle_noise = 0.0;
    c.contact.walk_falls_per_minute = 0.0;
    c.contact.turn_falls_per_minute = 0.0;
    c.contact.kick_fall_chance = 0.0;
    c
}

#[test]
fn ball_stops_by_friction_where_predicted() {
    let c = quiet();
    let mut w = playing(&c, 0, 0);
    let v0 = 2.0;
    w.place_ball(Vec2::new(-3.0, 0.0), Vec2::new(v0, 0.0));
    let mut ticks = 0;
    while w.ball().vel.norm() > 0.0 {
        w.step(&[]);
        ticks += 1;
        assert!(ticks < 10_000);
    }
    let a = c.ball.friction;
    let distance = w.ball().pos.x + 3.0;
    let predicted = v0 * v0 / (2.0 * a);
    assert!((distance - predicted).abs() <= v0 * c.dt, "{distance} vs {predicted}");
    let predicted_ticks = (v0 / (a * c.dt)).ceil() as i64;
    assert!((ticks - predicted_ticks).abs() <= 1, "{ticks} vs {predicted_ticks}");
}

#[test]
fn a_kick_gives_the_ball_its_strength_speed_after_the_contact_time() {
    let c = quiet();
    for (strength, expected) in
        [(0.0, c.kick.min_speed), (1.0, c.kick.max_speed), (0.5, 0.5 * (c.kick.min_speed + c.kick.max_speed))]
    {
        let mut w = playing(&c, 1, 0);
        w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
        // Ball in front of the left foot, exactly aligned.
        w.place_ball(Vec2::new(c.robot.radius + c.ball.radius + 0.01, c.kick.foot_offset), Vec2::zeros());
        let kick = RobotCommand { kick: Some(Kick { leg: Side::Left, strength, yaw: 0.0 }), ..Default::default() };
        let events = w.step(&[kick]);
        assert!(matches!(w.robot(0).unwrap().activity, Activity::Kicking { .. }), "{events:?}");
        let contact = (c.kick.contact_time / c.dt).round() as u64;
        let mut kicked_at = None;
        for t in 1..400u64 {
            let events = w.step(&[]);
            for e in events.iter() {
                if let Event::Kick { speed, .. } = e {
                    assert!((speed - expected).abs() < 1e-9, "{speed} vs {expected}");
                    kicked_at = Some(t);
                    // Straight ahead: the ball was met at the foot's centre and there is no noise.
                    let v = w.ball().vel;
                    assert!(v.x > 0.0 && v.y.abs() < 1e-9, "{v:?}");
                }
            }
        }
        assert_eq!(kicked_at, Some(contact));
        assert_eq!(w.robot(0).unwrap().activity, Activity::Walking);
    }
}

#[test]
fn kick_misses_without_ball_and_is_refused_while_walking() {
    let c = quiet();
    let mut w = playing(&c, 1, 0);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    w.place_ball(Vec2::new(2.0, 2.0), Vec2::zeros());
    let kick = Some(Kick { leg: Side::Right, strength: 1.0, yaw: 0.0 });
    w.step(&[RobotCommand { kick, ..Default::default() }]);
    let mut missed = false;
    for _ in 0..300 {
        missed |= w.step(&[]).iter().any(|e| matches!(e, Event::KickMissed { robot: 0 }));
    }
    assert!(missed);
    for _ in 0..50 {
        w.step(&[RobotCommand { walk: Vec3::new(0.2, 0.0, 0.0), ..Default::default() }]);
    }
    w.step(&[RobotCommand { walk: Vec3::new(0.2, 0.0, 0.0), kick, ..Default::default() }]);
    let r = w.robot(0).unwrap();
    assert_eq!(r.activity, Activity::Walking);
    assert_eq!(r.kicks_refused, 1);
}

#[test]
fn ball_bounces_off_a_post() {
    let c = quiet();
    let mut w = playing(&c, 0, 0);
    let post = w.field().posts[2].pos; // away goal, at +x
    let v = 2.0;
    w.place_ball(Vec2::new(post.x - 1.0, post.y), Vec2::new(v, 0.0));
    let mut min_gap = f64::INFINITY;
    for _ in 0..200 {
        w.step(&[]);
        min_gap = min_gap.min((w.ball().pos - post).norm());
    }
    assert!(min_gap >= c.ball.radius + c.field.post_radius - 1e-9);
    let b = w.ball();
    assert!(b.vel.x <= 0.0, "bounced back: {b:?}");
    // Speed right after the bounce is restitution times the speed at impact; it rolls back.
    assert!(b.pos.x < post.x - 0.1);
    assert_eq!(w.score(), [0, 0]);
}

#[test]
fn ball_into_the_goal_scores_and_restarts_with_ready() {
    let c = quiet();
    let mut w = playing(&c, 0, 0);
    let hl = w.field().half_length;
    w.place_ball(Vec2::new(hl - 0.7, 0.0), Vec2::new(3.0, 0.0));
    let mut goal = false;
    for _ in 0..100 {
        goal |= w.step(&[]).iter().any(|e| *e == Event::Goal { team: nbh_sim::Team::Home });
    }
    assert!(goal);
    assert_eq!(w.score(), [1, 0]);
    assert_eq!(w.game().state(), GameState::Ready);
    assert_eq!(w.game().kick_off(), nbh_sim::Team::Away);
    assert_eq!(w.ball().pos, Vec2::zeros());
}

#[test]
fn ball_over_the_touch_line_is_placed_back() {
    let c = quiet();
    let mut w = playing(&c, 0, 0);
    let hw = w.field().half_width;
    w.place_ball(Vec2::new(1.0, hw - 0.2), Vec2::new(0.0, 1.5));
    let mut out = None;
    for _ in 0..200 {
        for e in w.step(&[]).iter() {
            if let Event::BallOut { placed, .. } = e {
                out = Some(*placed);
            }
        }
    }
    let placed = out.expect("ball out");
    assert!((placed.y - (hw - c.ball.replace_inset)).abs() < 1e-9);
    assert!(w.field().inside(w.ball().pos, 0.0));
}

fn fall_ticks(c: &SimConfig) -> u64 {
    ((c.contact.fall_time / c.dt).round()
        + (c.contact.down_time / c.dt).round()
        + (c.contact.getup_time / c.dt).round()) as u64
}

#[test]
fn a_hard_contact_makes_a_robot_fall_and_it_gets_up_after_the_configured_time() {
    let mut c = quiet();
    c.contact.safe_speed = 0.0;
    c.contact.fall_per_speed = 1e6; // certain fall on any closing speed
    let mut w = playing(&c, 1, 1);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    w.place_robot(1, Pose2::new(0.6, 0.0, std::f64::consts::PI));
    let walk = RobotCommand { walk: Vec3::new(0.3, 0.0, 0.0), ..Default::default() };
    let mut fell = [None, None];
    let mut up = [None, None];
    for t in 0..2000u64 {
        let commands = [walk, walk];
        for e in w.step(&commands).iter() {
            match e {
                Event::Fall { robot } => fell[*robot] = Some(t),
                Event::GetUpDone { robot } => up[*robot] = Some(t),
                _ => {}
            }
        }
        if up.iter().all(Option::is_some) {
            break;
        }
    }
    for r in 0..2 {
        let (f, u) = (fell[r].expect("fell"), up[r].expect("got up"));
        // Falling starts on the tick after the contact; the robot walks again after the sum.
        assert_eq!(u - f, fall_ticks(&c), "robot {r}");
        let state = w.robot(r).unwrap();
        assert_eq!(state.tilt, Vec2::zeros());
    }
}

#[test]
fn a_gentle_contact_never_makes_robots_fall() {
    let mut c = quiet();
    c.contact.safe_speed = 10.0;
    let mut w = playing(&c, 1, 1);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    w.place_robot(1, Pose2::new(0.6, 0.0, std::f64::consts::PI));
    let walk = RobotCommand { walk: Vec3::new(0.3, 0.0, 0.0), ..Default::default() };
    for _ in 0..500 {
        assert!(!w.step(&[walk, walk]).iter().any(|e| matches!(e, Event::Fall { .. })));
        let d = (w.robot(0).unwrap().pose.position() - w.robot(1).unwrap().pose.position()).norm();
        assert!(d >= 2.0 * c.robot.radius - 1e-9, "robots overlap: {d}");
    }
}

#[test]
fn a_diving_goalie_blocks_a_shot_and_then_gets_up() {
    let c = quiet();
    let mut w = playing(&c, 1, 0);
    // Goalie on its goal line facing the field; a shot comes at its left.
    let hl = w.field().half_length;
    w.place_robot(0, Pose2::new(-hl + 0.2, 0.0, 0.0));
    w.place_ball(Vec2::new(-hl + 2.5, 0.4), Vec2::new(-3.0, 0.0));
    let dive = RobotCommand { dive: Some(Dive::Left), ..Default::default() };
    let mut blocked = false;
    let mut up = None;
    for t in 0..1000u64 {
        let events = w.step(if t == 0 { std::slice::from_ref(&dive) } else { &[] });
        blocked |= events.iter().any(|e| matches!(e, Event::Blocked { robot: 0 }));
        if events.iter().any(|e| matches!(e, Event::GetUpDone { robot: 0 })) {
            up = Some(t);
        }
    }
    assert!(blocked);
    assert_eq!(w.score(), [0, 0]);
    let dive_ticks = (c.dive.duration / c.dt).round() as u64;
    let rest = ((c.contact.down_time / c.dt).round() + (c.contact.getup_time / c.dt).round()) as u64;
    assert_eq!(up, Some(dive_ticks + rest));
}

#[test]
fn walking_follows_the_gait_limits() {
    let c = quiet();
    let mut w = playing(&c, 1, 0);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    let fast = RobotCommand { walk: Vec3::new(5.0, 0.0, 0.0), ..Default::default() };
    let mut max_speed: f64 = 0.0;
    for _ in 0..(10.0 / c.dt) as usize {
        w.step(&[fast]);
        let v = w.robot(0).unwrap().velocity;
        max_speed = max_speed.max(v.x);
    }
    let limit = nbh_hal::body::GaitParams::default().max_vx;
    let x = w.robot(0).unwrap().pose.x;
    assert!(x > 0.5 * limit * 10.0 * 0.5, "walked {x}");
    assert!(x < limit * 10.0 * 1.3, "walked {x}");
    assert!(max_speed > 0.0);
}

#[test]
fn a_robot_leaving_the_field_is_removed_and_re_enters() {
    let mut c = quiet();
    c.game.removal_time = 1.0;
    let mut w = playing(&c, 1, 0);
    w.place_robot(0, Pose2::new(0.0, 3.4, std::f64::consts::FRAC_PI_2));
    let walk = RobotCommand { walk: Vec3::new(0.3, 0.0, 0.0), ..Default::default() };
    let (mut removed, mut back) = (None, None);
    for t in 0..2000u64 {
        for e in w.step(&[walk]).iter() {
            match e {
                Event::Removed { robot: 0 } => removed = removed.or(Some(t)),
                Event::ReEntered { robot: 0 } => back = back.or(Some(t)),
                _ => {}
            }
        }
        if back.is_some() {
            break;
        }
    }
    let (r, b) = (removed.expect("removed"), back.expect("re-entered"));
    assert_eq!(b - r, (1.0 / c.dt).round() as u64 + 1);
    assert!(w.field().inside(w.robot(0).unwrap().pose.position(), 0.01));
}

#[test]
fn ball_bounces_off_a_standing_robot_with_the_robot_restitution() {
    let c = quiet();
    let mut w = playing(&c, 1, 0);
    w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
    w.place_ball(Vec2::new(1.0, 0.0), Vec2::new(-2.0, 0.0));
    let mut before = 0.0;
    let mut after = None;
    for _ in 0..200 {
        let v = w.ball().vel.x;
        w.step(&[]);
        if v < 0.0 && w.ball().vel.x > 0.0 && after.is_none() {
            before = -v;
            after = Some(w.ball().vel.x);
        }
    }
    let after = after.expect("bounced");
    // Friction of the impact step is applied before the bounce.
    let expected = c.ball.robot_restitution * (before - c.ball.friction * c.dt);
    assert!((after - expected).abs() < 1e-9, "{after} vs {expected}");
    assert_eq!(w.last_touch(), Some(0));
    assert!(w.ball().pos.x >= c.robot.radius + c.ball.radius - 1e-9);
}

#[test]
fn an_off_centre_kick_is_slower_and_goes_off_to_the_side() {
    let c = quiet();
    let kick_with_offset = |offset: f64| {
        let mut w = playing(&c, 1, 0);
        w.place_robot(0, Pose2::new(0.0, 0.0, 0.0));
        let y = c.kick.foot_offset + offset;
        let x = ((c.robot.radius + c.ball.radius + 0.01).powi(2) - y * y).max(0.0).sqrt() + 0.01;
        w.place_ball(Vec2::new(x, y), Vec2::zeros());
        let kick = Some(Kick { leg: Side::Left, strength: 1.0, yaw: 0.0 });
        w.step(&[RobotCommand { kick, ..Default::default() }]);
        for _ in 0..400 {
            for e in w.step(&[]).iter() {
                if let Event::Kick { speed, .. } = e {
                    return Some((*speed, w.ball().vel.y.atan2(w.ball().vel.x)));
                }
            }
        }
        None
    };
    let (v0, a0) = kick_with_offset(0.0).unwrap();
    let half = 0.5 * c.kick.tolerance;
    let (v1, a1) = kick_with_offset(half).unwrap();
    assert!((v1 - v0 * (1.0 - 0.5 * 0.25)).abs() < 1e-9, "{v1} vs {v0}");
    assert!((a1 - a0 - 0.5 * c.kick.max_deflection).abs() < 1e-9, "{a1}");
    let (_, a2) = kick_with_offset(-half).unwrap();
    assert!((a2 + 0.5 * c.kick.max_deflection).abs() < 1e-9, "{a2}");
    assert_eq!(kick_with_offset(1.5 * c.kick.tolerance), None, "outside the tolerance the kick misses");
}

#[test]
fn a_ball_the_defenders_put_over_their_goal_line_gives_a_corner() {
    let c = quiet();
    let mut w = playing(&c, 1, 0);
    // The home defender (robot 0) kicks the ball over its own goal line, beside the goal.
    let (hl, hw) = (w.field().half_length, w.field().half_width);
    let (x, y) = (-hl + 1.5, hw - 0.8);
    assert!(y > w.field().half_goal_width + 0.2, "beside the goal");
    w.place_robot(0, Pose2::new(x, y, std::f64::consts::PI));
    // Facing −x, the left foot is at −y.
    w.place_ball(Vec2::new(x - 0.21, y - c.kick.foot_offset), Vec2::zeros());
    let kick = Some(Kick { leg: Side::Left, strength: 1.0, yaw: 0.0 });
    w.step(&[RobotCommand { kick, ..Default::default() }]);
    let mut placed = None;
    for _ in 0..400 {
        for e in w.step(&[]).iter() {
            if let Event::BallOut { placed: p, .. } = e {
                placed = Some(*p);
            }
        }
    }
    let p = placed.expect("out");
    let corner = Vec2::new(-(hl - c.ball.replace_inset), hw - c.ball.replace_inset);
    assert!((p - corner).norm() < 1e-9, "{p:?}");
}

#[test]
fn placing_with_non_finite_values_is_refused() {
    let c = quiet();
    let mut w = playing(&c, 1, 0);
    let before = w.snapshot();
    assert!(!w.place_ball(Vec2::new(f64::NAN, 0.0), Vec2::zeros()));
    assert!(!w.place_ball(Vec2::zeros(), Vec2::new(0.0, f64::INFINITY)));
    assert!(!w.place_robot(0, Pose2::new(0.0, f64::NAN, 0.0)));
    assert!(!w.place_robot(5, Pose2::new(0.0, 0.0, 0.0)));
    assert_eq!(w.snapshot(), before);
    assert!(w.place_robot(0, Pose2::new(1.0, 0.0, 7.0)));
    assert!((w.robot(0).unwrap().pose.theta - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    // Non-finite commands stand in for zero (the gait counts them), they do not poison the state.
    let bad = RobotCommand { walk: Vec3::new(f64::NAN, 0.0, f64::INFINITY), gaze: f64::NAN, ..Default::default() };
    for _ in 0..100 {
        w.step(&[bad]);
    }
    let r = w.robot(0).unwrap();
    assert!(r.pose.x.is_finite() && r.pose.y.is_finite() && r.pose.theta.is_finite() && r.gaze.is_finite());
}
