//! One localization update (odometry prediction, pair hypotheses, mean-shift, fusion, Kalman
//! correction), one core: medians of 2000 updates of a walking robot on today's field that sees
//! every landmark in range, only the goals, or a misread landmark among them. Prints the figures
//! (wall clock and the thread's CPU time); asserts nothing.
//!
//! `cargo bench -p nbh-localize --bench localize`
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::hint::black_box;
use std::time::Instant;

use nbh_localize::{GoalColour, Landmark, Localizer, Map, Observation, Params, PostSide};
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::{Pose2, Vec2};

const RUNS: usize = 2000;

fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into `t`, which lives for the call.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

fn kid_size() -> Map {
    let (hl, hw, py) = (4.5, 3.0, 1.35);
    use GoalColour::{Blue, Yellow};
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

/// xorshift64* with Box–Muller: the observations' noise.
struct Rng(u64);

impl Rng {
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

#[derive(Clone, Copy, PartialEq)]
enum Scene {
    Everything,
    GoalsOnly,
    Misread,
}

fn observe(map: &Map, pose: Pose2, scene: Scene, rng: &mut Rng, out: &mut Vec<Observation>) {
    out.clear();
    for &(landmark, at) in map.entries() {
        let goal = matches!(landmark, Landmark::Post(..) | Landmark::GoalCentre(_));
        let d = at - pose.position();
        if (scene == Scene::GoalsOnly && !goal) || d.norm() > 9.0 || d.norm() < 0.2 {
            continue;
        }
        let distance = d.norm() + rng.gauss(0.02 + 0.05 * d.norm());
        let bearing = wrap_angle(d.y.atan2(d.x) - pose.theta + rng.gauss(0.02));
        out.push(Observation { landmark, distance, bearing, conf: 0.8 });
    }
    if scene == Scene::Misread
        && let Some(first) = out.first().copied()
    {
        out.push(Observation { landmark: Landmark::CentreMark, bearing: first.bearing + 1.0, ..first });
    }
}

fn main() {
    let map = kid_size();
    println!("one update (predict + update), median of {RUNS}, robot walking a circle of 2 m radius:");
    for (scene, name) in [
        (Scene::Everything, "every landmark in range"),
        (Scene::GoalsOnly, "goals only"),
        (Scene::Misread, "+ a misread landmark"),
    ] {
        let mut rng = Rng(42);
        let mut l = Localizer::new(Params::default());
        let mut seen = Vec::with_capacity(32);
        let (mut wall, mut cpu, mut counts) = (Vec::with_capacity(RUNS), Vec::with_capacity(RUNS), 0usize);
        let step = Pose2::new(0.01, 0.0, 0.005);
        let mut truth = Pose2::new(0.0, -2.0, 0.0);
        for run in 0..RUNS + 100 {
            truth = nbh_hal::body::odometry::compose(truth, step);
            observe(&map, truth, scene, &mut rng, &mut seen);
            let (t, c) = (Instant::now(), thread_cpu_seconds());
            l.predict(step, 0.024);
            black_box(l.update(&map, black_box(&seen)));
            let (w, c) = (t.elapsed().as_secs_f64() * 1e6, (thread_cpu_seconds() - c) * 1e6);
            if run >= 100 {
                wall.push(w);
                cpu.push(c);
                counts += seen.len();
            }
        }
        wall.sort_by(f64::total_cmp);
        cpu.sort_by(f64::total_cmp);
        let error = (l.estimate().expect("pose").pose.position() - truth.position()).norm();
        println!(
            "  {name:<26} {:>5.1} landmarks: median {:.2} µs (CPU {:.2} µs), 95th percentile {:.2} µs; final error {error:.3} m",
            counts as f64 / RUNS as f64,
            wall[RUNS / 2],
            cpu[RUNS / 2],
            wall[RUNS * 95 / 100],
        );
    }
}
