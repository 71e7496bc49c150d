//! `--vision pixels`: the simulator's scene rendered, run through the vision pipeline and mapped
//! to the simulator's percepts, against the simulator's own camera model (noise-free, so its
//! percepts are the truth in the same conventions): whatever the pixels report is where the
//! truth says, by the documented tolerances (docs/vision.md, the golden tests'), with goals
//! own/opponent by the team's side, posts left/right as the goal's defender sees them, poles in
//! field order; a ball hidden behind a robot is not reported; and a short pixels match runs to
//! its end, the same for the same seed.

use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, play};
use nbh_app::teams::{PixelVision, Vision};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::{GameState, Percept, Percepts, SimConfig, World};

fn exact() -> SimConfig {
    let mut c = SimConfig::kid_size();
    let cam = &mut c.camera;
    (cam.noise_base, cam.noise_per_m, cam.bearing_noise, cam.miss_base, cam.miss_per_m, cam.velocity_noise) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    (cam.elevation_noise, cam.false_ball, cam.false_obstacle) = (0.0, 0.0, 0.0);
    c
}

/// A 2 v 2 world in play with the robots at `poses` (home 0, 1, away 2, 3) and the ball at `ball`.
fn world(config: &SimConfig, poses: [(f64, f64, f64); 4], ball: (f64, f64)) -> World {
    let mut w = World::new(config, 7, 2, 2).expect("world");
    w.set_game_state(GameState::Playing);
    for (i, (x, y, theta)) in poses.into_iter().enumerate() {
        assert!(w.place_robot(i, Pose2::new(x, y, theta)));
    }
    assert!(w.place_ball(Vec2::new(ball.0, ball.1), Vec2::zeros()));
    w
}

/// Robot `robot`'s pixel percepts after 0.17 s standing still (five frames: every camera seen),
/// and the camera model's percepts then.
fn look(w: &mut World, robot: usize) -> (Percepts, Percepts) {
    let mut vision = PixelVision::new(11);
    for tick in 0..14 {
        if tick % 2 == 0 {
            vision.frame(w, robot);
        }
        w.step(&[]);
    }
    (vision.frame(w, robot), w.percepts(robot))
}

/// Checks a pixel percept against the truth; returns whether it was seen.
fn agrees(what: &str, seen: Percept, truth: Percept, base: f64, per_m: f64) -> bool {
    if seen.conf <= 0.0 {
        return false;
    }
    assert!(truth.conf > 0.0, "{what}: reported at {:?} but the camera model does not see it", seen.pos);
    let error = (seen.pos - truth.pos).norm();
    let allowed = base + per_m * truth.pos.norm();
    eprintln!("{what} at {:.2} m: error {error:.3} m (allowed {allowed:.3})", truth.pos.norm());
    assert!(error <= allowed, "{what}: {:?} vs the truth {:?}: {error:.3} m > {allowed:.3} m", seen.pos, truth.pos);
    true
}

/// Every pixel percept of `robot` agrees with the truth; returns how many objects were seen.
/// Posts within 0.06 m + 4 % of their distance (the golden tests' tolerance), goal centres
/// within 0.15 m + 6 %; or, with `oblique`, 0.3 m + 15 %: a goal seen from the side shows its
/// side wall's foot beside the post's, which the post detector can take for it.
fn all_agree(w: &mut World, robot: usize, oblique: bool) -> usize {
    let (p, t) = look(w, robot);
    let (base, per_m) = if oblique { (0.3, 0.15) } else { (0.06, 0.04) };
    let mut seen = 0;
    seen += usize::from(agrees("ball", p.ball, t.ball, 0.03, 0.03));
    seen += usize::from(agrees("own goal", p.own_goal, t.own_goal, base + 0.09, per_m + 0.02));
    seen += usize::from(agrees("opponent goal", p.opponent_goal, t.opponent_goal, base + 0.09, per_m + 0.02));
    for (k, name) in ["own left post", "own right post", "opponent left post", "opponent right post"].iter().enumerate()
    {
        seen += usize::from(agrees(name, p.goalposts[k], t.goalposts[k], base, per_m));
    }
    for (k, name) in ["pole at -y", "pole at +y"].iter().enumerate() {
        seen += usize::from(agrees(name, p.landmark_poles[k], t.landmark_poles[k], 0.06, 0.04));
    }
    // The pixels give a robot's nearest point, the camera model its centre.
    let radius = w.config().robot.radius;
    seen += usize::from(agrees("obstacle", p.obstacle, t.obstacle, 0.06 + radius, 0.04));
    assert!(p.markers.iter().chain(&p.corner_poles).all(|m| m.conf == 0.0), "not identified without localization");
    seen
}

#[test]
fn what_the_pixels_report_is_where_the_simulator_has_it() {
    let c = exact();
    let mut total = 0;
    // Home attacks +x in the first half: from behind the centre, the blue (+x) opponent goal and
    // the ball; its left post as its defender sees it is the one at −y.
    let mut w = world(&c, [(-1.0, 0.1, 0.0), (-2.5, 1.5, 0.0), (2.0, 1.4, 3.1), (2.6, 1.5, 3.1)], (0.4, -0.2));
    let (p, t) = look(&mut w, 0);
    assert!(p.ball.conf > 0.0 && p.opponent_goal.conf > 0.0 && p.goalposts[2].conf > 0.0, "{p:?}");
    assert!(p.goalposts[2].pos.y < p.goalposts[3].pos.y || p.goalposts[3].conf == 0.0);
    assert!(t.goalposts[2].pos.y < 0.0);
    total += all_agree(&mut w, 0, false);
    // The home goalkeeper turned to its own (yellow, −x) goal.
    let mut w = world(&c, [(-1.2, -0.2, 3.0), (-2.5, 1.5, 0.0), (2.0, 1.4, 3.1), (2.6, -1.5, 3.1)], (1.0, 1.0));
    total += all_agree(&mut w, 0, false);
    let (p, _) = look(&mut w, 0);
    assert!(p.own_goal.conf > 0.0 && p.goalposts[0].conf > 0.0 && p.goalposts[1].conf > 0.0, "{p:?}");
    // Facing the own goal from the field, its defender's left post is on the robot's right.
    assert!(p.goalposts[0].pos.y < p.goalposts[1].pos.y, "{:?}", p.goalposts);
    // An away robot facing −x: the yellow goal is its opponent's.
    let mut w = world(&c, [(-2.6, 1.5, 0.0), (-2.5, -1.6, 0.0), (1.2, 0.3, 3.1), (2.6, 1.5, 3.1)], (0.0, 0.0));
    let (p, _) = look(&mut w, 2);
    assert!(p.opponent_goal.conf > 0.0 && p.opponent_goal.pos.x > 2.0, "ahead: {p:?}");
    total += all_agree(&mut w, 2, false);
    // Facing the pole at +y, and another robot close in front.
    let mut w = world(&c, [(-1.0, 0.5, 1.0), (-0.2, 0.7, 0.0), (2.0, -1.4, 3.1), (2.6, 1.5, 3.1)], (2.0, -1.0));
    let (p, _) = look(&mut w, 0);
    assert!(p.landmark_poles[1].conf > 0.0 && p.obstacle.conf > 0.0, "{p:?}");
    total += all_agree(&mut w, 0, false);
    // A landmark pole 1 m away near the image's side (slanted by the fisheye): not a goal (the
    // goals are seen from the side).
    let mut w = world(&c, [(-0.45, -1.5, 0.0), (-2.5, 1.5, 0.0), (2.0, 1.4, 3.1), (2.6, 1.5, 3.1)], (1.5, 0.0));
    total += all_agree(&mut w, 0, true);
    assert!(total >= 16, "{total} objects seen in the five views");
}

#[test]
fn a_ball_behind_a_robot_is_not_reported() {
    let c = exact();
    // Robot 1 stands between robot 0 and the ball.
    let mut w = world(&c, [(-1.5, 0.0, 0.0), (-0.7, 0.0, 0.0), (2.0, 1.4, 3.1), (2.6, -1.5, 3.1)], (0.0, 0.0));
    let (p, t) = look(&mut w, 0);
    assert_eq!(t.ball.conf, 0.0, "the camera model agrees: hidden");
    assert_eq!(p.ball.conf, 0.0, "{:?}", p.ball);
    assert!(p.obstacle.conf > 0.0);
}

fn short() -> SimConfig {
    let mut c = SimConfig::kid_size();
    (c.game.initial_time, c.game.ready_time, c.game.set_time, c.game.half_time_break) = (0.5, 3.0, 1.0, 1.0);
    c
}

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
        vision: VisionMode::Pixels,
    }
}

#[test]
fn a_pixels_match_runs_to_its_end_the_same_for_a_seed() {
    let c = short();
    let (nimbro, chaser) = (TeamName::parse("nimbro").unwrap(), TeamName::parse("chaser").unwrap());
    let a = play(&c, nimbro, chaser, &options(5)).expect("the match runs");
    assert!(a.ticks as f64 * c.dt > 2.0 * 15.0, "two halves: {} ticks", a.ticks);
    assert!(a.first_touch.iter().any(Option::is_some), "someone found the ball");
    let b = play(&c, nimbro, chaser, &options(5)).expect("the match runs");
    let summary =
        |o: &nbh_app::game::MatchOutcome| (o.score, o.ticks, o.kicks, o.missed, o.falls, o.possession, o.first_touch);
    assert_eq!(summary(&a), summary(&b));
    let other = play(&c, nimbro, chaser, &options(6)).expect("the match runs");
    assert_ne!(summary(&other), summary(&a), "another seed plays another game");
    assert_eq!(VisionMode::parse("pixels"), Ok(VisionMode::Pixels));
    assert!(VisionMode::parse("x").unwrap_err().contains("`simulated` or `pixels`"));
}
