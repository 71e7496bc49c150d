//! The localizer on synthetic observations: odometry integration, outlier rejection, kidnap
//! recovery, single-landmark constraints, falls, and the paper's 6 × 4 m field.

use nbh_hal::body::odometry::compose;
use nbh_localize::{GoalColour, Landmark, Localizer, Map, Observation, Outcome, Params, PostSide};
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::{Pose2, Vec2};

use GoalColour::{Blue, Yellow};

/// Today's simulated field (9 × 6 m, 2.6 m goals, corner poles), yellow goal at −x.
fn kid_size() -> Map {
    let (hl, hw, py) = (4.5, 3.0, 1.35);
    Map::new(&[
        (Landmark::GoalCentre(Yellow), Vec2::new(-hl, 0.0)),
        (Landmark::GoalCentre(Blue), Vec2::new(hl, 0.0)),
        (Landmark::Post(Yellow, PostSide::Left), Vec2::new(-hl, py)),
        (Landmark::Post(Yellow, PostSide::Right), Vec2::new(-hl, -py)),
        (Landmark::Post(Blue, PostSide::Left), Vec2::new(hl, -py)),
        (Landmark::Post(Blue, PostSide::Right), Vec2::new(hl, py)),
        (Landmark::PenaltyMark(Yellow), Vec2::new(-3.0, 0.0)),
        (Landmark::PenaltyMark(Blue), Vec2::new(3.0, 0.0)),
        (Landmark::CentreMark, Vec2::zeros()),
        (Landmark::Pole { outer: Yellow, index: 0 }, Vec2::new(-hl, -hw)),
        (Landmark::Pole { outer: Yellow, index: 1 }, Vec2::new(-hl, hw)),
        (Landmark::Pole { outer: Blue, index: 0 }, Vec2::new(hl, -hw)),
        (Landmark::Pole { outer: Blue, index: 1 }, Vec2::new(hl, hw)),
    ])
    .expect("map")
}

/// The paper's 6 × 4 m field: two goals 1.5 m wide and two landmark poles on the extended centre
/// line 0.4 m outside the touch lines (no marks).
fn paper_field() -> Map {
    let (hl, py) = (3.0, 0.75);
    Map::new(&[
        (Landmark::GoalCentre(Yellow), Vec2::new(-hl, 0.0)),
        (Landmark::GoalCentre(Blue), Vec2::new(hl, 0.0)),
        (Landmark::Post(Yellow, PostSide::Left), Vec2::new(-hl, py)),
        (Landmark::Post(Yellow, PostSide::Right), Vec2::new(-hl, -py)),
        (Landmark::Post(Blue, PostSide::Left), Vec2::new(hl, -py)),
        (Landmark::Post(Blue, PostSide::Right), Vec2::new(hl, py)),
        (Landmark::Pole { outer: Yellow, index: 0 }, Vec2::new(0.0, 2.4)),
        (Landmark::Pole { outer: Blue, index: 0 }, Vec2::new(0.0, -2.4)),
    ])
    .expect("map")
}

/// A small seeded generator (xorshift64*, Box–Muller) for the noise of these tests.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        let (u, v) = (self.uniform().max(1e-12), self.uniform());
        sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// What a robot at `pose` sees of every landmark of `map` within `range`, with the simulator's
/// noise model (σ 0.02 m + 5 % of the range, 0.02 rad) when `noise` is given.
fn observe(map: &Map, pose: Pose2, range: f64, mut noise: Option<&mut Noise>) -> Vec<Observation> {
    let mut out = Vec::new();
    for &(landmark, at) in map.entries() {
        let d = at - pose.position();
        let distance = d.norm();
        if distance > range || distance < 0.2 {
            continue;
        }
        let bearing = wrap_angle(d.y.atan2(d.x) - pose.theta);
        let (dn, bn) = match noise.as_deref_mut() {
            Some(n) => (n.gauss(0.02 + 0.05 * distance), n.gauss(0.02)),
            None => (0.0, 0.0),
        };
        out.push(Observation { landmark, distance: distance + dn, bearing: bearing + bn, conf: 1.0 - 0.05 * distance });
    }
    out
}

fn error(a: Pose2, b: Pose2) -> (f64, f64) {
    ((a.position() - b.position()).norm(), wrap_angle(a.theta - b.theta).abs())
}

fn estimate(l: &Localizer) -> Pose2 {
    l.estimate().expect("a pose").pose
}

#[test]
fn exact_observations_start_the_filter_at_the_exact_pose() {
    let map = kid_size();
    for (k, truth) in
        [Pose2::new(0.0, 0.0, 0.0), Pose2::new(-3.7, 2.1, 2.5), Pose2::new(2.9, -1.4, -1.0)].iter().enumerate()
    {
        let mut l = Localizer::new(Params::default());
        assert_eq!(l.estimate(), None, "no pose before any landmark");
        let seen = observe(&map, *truth, 9.0, None);
        let n = seen.len();
        // Every pair but those in line with the robot (too little confidence to be made) agrees.
        let outcome = l.update(&map, &seen);
        assert!(
            matches!(outcome, Outcome::Initialised { inliers, outliers: 0 } if inliers >= n),
            "pose {k}: {outcome:?}"
        );
        let (dp, dt) = error(estimate(&l), *truth);
        assert!(dp < 1e-6 && dt < 1e-6, "pose {k}: off by {dp} m, {dt} rad");
        let e = l.estimate().unwrap();
        assert!(e.conf > 0.9, "pose {k}: confidence {} with covariance {}", e.conf, e.covariance);
    }
}

#[test]
fn odometry_moves_the_estimate_and_the_uncertainty_grows() {
    let map = kid_size();
    let start = Pose2::new(-2.0, 1.0, 0.3);
    let mut l = Localizer::new(Params::default());
    l.update(&map, &observe(&map, start, 9.0, None));
    // A square of 0.5 m sides, walked in 0.02 m steps with a quarter turn at each corner.
    let mut truth = start;
    let mut last_var = l.estimate().unwrap().covariance.trace();
    for side in 0..4 {
        for _ in 0..25 {
            let step = Pose2::new(0.02, 0.0, 0.0);
            truth = compose(truth, step);
            l.predict(step, 0.012);
        }
        let turn = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        truth = compose(truth, turn);
        l.predict(turn, 0.012);
        let var = l.estimate().unwrap().covariance.trace();
        assert!(var > last_var, "side {side}: the uncertainty grows with the motion");
        last_var = var;
    }
    let (dp, dt) = error(estimate(&l), truth);
    assert!(dp < 1e-9 && dt < 1e-9, "odometry integrates exactly: {dp} m {dt} rad");
    assert!((estimate(&l).x - start.x).abs() < 1e-9, "back at the start");
    assert!(l.estimate().unwrap().conf < 0.9);
}

#[test]
fn a_misread_landmark_among_good_ones_is_left_out() {
    let map = kid_size();
    let truth = Pose2::new(1.0, -0.5, 0.4);
    let good: Vec<Observation> = observe(&map, truth, 9.0, None)
        .into_iter()
        .filter(|o| matches!(o.landmark, Landmark::Post(..) | Landmark::CentreMark))
        .collect();
    assert_eq!(good.len(), 5);
    // The blue goal's centre reported 1.5 m off its place (a post of another goal read as it).
    let wrong = observe(&map, Pose2::new(truth.x, truth.y - 1.5, truth.theta), 9.0, None)
        .into_iter()
        .find(|o| o.landmark == Landmark::GoalCentre(Blue))
        .unwrap();
    let mut seen = good.clone();
    seen.push(wrong);
    let mut l = Localizer::new(Params::default());
    // The 10 pairs of good landmarks agree; the 5 pairs with the wrong one are left out.
    assert_eq!(l.update(&map, &seen), Outcome::Initialised { inliers: 10, outliers: 5 });
    let (dp, dt) = error(estimate(&l), truth);
    assert!(dp < 1e-6 && dt < 1e-6, "{dp} m {dt} rad");
    // The same with noise, 50 times: the misread landmark costs nothing against the good ones alone.
    let mut noise = Noise(7);
    let (mut worst, mut worst_without) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
    for _ in 0..50 {
        let mut seen: Vec<Observation> = observe(&map, truth, 9.0, Some(&mut noise))
            .into_iter()
            .filter(|o| matches!(o.landmark, Landmark::Post(..) | Landmark::CentreMark))
            .collect();
        let mut without = Localizer::new(Params::default());
        without.update(&map, &seen);
        let (dp, dt) = error(estimate(&without), truth);
        worst_without = (worst_without.0.max(dp), worst_without.1.max(dt));
        seen.push(wrong);
        let mut l = Localizer::new(Params::default());
        l.update(&map, &seen);
        let (dp, dt) = error(estimate(&l), truth);
        worst = (worst.0.max(dp), worst.1.max(dt));
    }
    println!("worst error of one update with noise: {worst:?} with the misread landmark, {worst_without:?} without");
    assert!(worst.0 <= worst_without.0 + 1e-9 && worst.1 <= worst_without.1 + 1e-9, "{worst:?} vs {worst_without:?}");
    assert!(worst.0 < 0.35 && worst.1 < 0.06, "{worst:?}");
}

#[test]
fn a_robot_carried_elsewhere_is_found_again_after_three_updates() {
    let map = kid_size();
    let mut noise = Noise(3);
    let mut l = Localizer::new(Params::default());
    let here = Pose2::new(-2.0, 0.0, 0.0);
    for _ in 0..40 {
        l.update(&map, &observe(&map, here, 9.0, Some(&mut noise)));
    }
    assert!(error(estimate(&l), here).0 < 0.1);
    let confident = l.estimate().unwrap().conf;
    // Carried to the other half and turned, without odometry.
    let there = Pose2::new(2.5, 1.5, 2.0);
    let outcomes: Vec<Outcome> = (0..3).map(|_| l.update(&map, &observe(&map, there, 9.0, Some(&mut noise)))).collect();
    assert!(matches!(outcomes[0], Outcome::Rejected { count: 1 }), "{outcomes:?}");
    assert!(matches!(outcomes[1], Outcome::Rejected { count: 2 }), "{outcomes:?}");
    assert_eq!(outcomes[2], Outcome::Reinitialised);
    let (dp, dt) = error(estimate(&l), there);
    assert!(dp < 0.2 && dt < 0.1, "{dp} m {dt} rad");
    // While the disagreement stood, the confidence was halved; after the restart it recovers.
    for _ in 0..20 {
        l.update(&map, &observe(&map, there, 9.0, Some(&mut noise)));
    }
    assert!(error(estimate(&l), there).0 < 0.15 && l.estimate().unwrap().conf > 0.5 * confident);
}

#[test]
fn disagreeing_measurements_that_disagree_among_themselves_do_not_restart_the_filter() {
    let map = kid_size();
    let mut l = Localizer::new(Params::default());
    let here = Pose2::new(0.5, 0.5, 1.0);
    l.update(&map, &observe(&map, here, 9.0, None));
    for (k, elsewhere) in
        [Pose2::new(3.0, 2.0, 0.0), Pose2::new(-3.0, -2.0, 2.0), Pose2::new(2.0, -2.0, -2.0)].iter().enumerate()
    {
        let outcome = l.update(&map, &observe(&map, *elsewhere, 9.0, None));
        assert_eq!(outcome, Outcome::Rejected { count: 1 }, "measurement {k}");
        assert!(l.estimate().unwrap().conf < 0.5, "a standing disagreement halves the confidence");
    }
    assert!(error(estimate(&l), here).0 < 1e-6);
}

#[test]
fn one_landmark_at_a_time_corrects_the_heading_and_range() {
    let map = kid_size();
    let truth = Pose2::new(0.0, 0.0, 0.0);
    let mut l = Localizer::new(Params::default());
    l.update(&map, &observe(&map, truth, 9.0, None));
    // After a fall, odometry claims a turn of 0.3 rad the robot did not make.
    l.fell();
    l.predict(Pose2::new(0.0, 0.0, 0.3), 0.5);
    assert!((estimate(&l).theta - 0.3).abs() < 1e-9);
    let blue = Landmark::GoalCentre(Blue);
    let one: Vec<Observation> = observe(&map, truth, 9.0, None).into_iter().filter(|o| o.landmark == blue).collect();
    let mut outcomes = Vec::new();
    for _ in 0..10 {
        outcomes.push(l.update(&map, &one));
    }
    assert!(outcomes.iter().all(|o| *o == Outcome::Single { used: 1 }), "{outcomes:?}");
    assert!(estimate(&l).theta.abs() < 0.03, "heading back to {}", estimate(&l).theta);
    // Nothing known is seen: nothing changes.
    let before = l.estimate();
    assert_eq!(l.update(&map, &[]), Outcome::Nothing);
    assert_eq!(l.estimate(), before);
}

#[test]
fn falls_and_time_without_landmarks_lower_the_confidence() {
    let map = kid_size();
    let mut l = Localizer::new(Params::default());
    let here = Pose2::new(1.0, 1.0, 0.0);
    let mut noise = Noise(11);
    for _ in 0..20 {
        l.update(&map, &observe(&map, here, 9.0, Some(&mut noise)));
    }
    let seeing = l.estimate().unwrap().conf;
    assert!(seeing > 0.9, "{seeing}");
    l.fell();
    let fallen = l.estimate().unwrap().conf;
    assert!(fallen < 0.5 * seeing, "a fall: {seeing} → {fallen}");
    let mut l = Localizer::new(Params::default());
    l.update(&map, &observe(&map, here, 9.0, None));
    // Standing blind for 10 s (updates every 24 ms with nothing seen), then walking blind 2 m.
    for _ in 0..417 {
        l.predict(Pose2::default(), 0.024);
        l.update(&map, &[]);
    }
    let standing = l.estimate().unwrap().conf;
    assert!(standing < 0.6 && standing > 0.3, "after 10 s blind: {standing}");
    for _ in 0..100 {
        l.predict(Pose2::new(0.02, 0.0, 0.0), 0.024);
    }
    let walking = l.estimate().unwrap().conf;
    assert!(walking < standing, "after walking 2 m blind: {walking}");
    l.reset();
    assert_eq!(l.estimate(), None);
}

#[test]
fn the_paper_field_with_two_centre_line_poles_is_localised_everywhere() {
    let map = paper_field();
    let mut noise = Noise(5);
    let mut worst = (0.0f64, 0.0f64);
    for i in -5..=5 {
        for j in -3..=3 {
            for k in 0..4 {
                let truth = Pose2::new(0.5 * f64::from(i), 0.5 * f64::from(j), -3.0 + 1.6 * f64::from(k));
                let mut l = Localizer::new(Params::default());
                for _ in 0..10 {
                    l.update(&map, &observe(&map, truth, 7.0, Some(&mut noise)));
                }
                let (dp, dt) = error(estimate(&l), truth);
                worst = (worst.0.max(dp), worst.1.max(dt));
            }
        }
    }
    assert!(worst.0 < 0.2 && worst.1 < 0.08, "worst over the paper's field: {worst:?}");
}
