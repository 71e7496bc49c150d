//! Interpreter against generated code, on the full nimbro robot (`behaviors/programs/nimbro`: 20
//! joints, 5 body parts, the player level, the team level, the hal's attitude, gait and motions):
//!
//! - one base tick, interpreted (through `InterfaceProgram`, the `DynProgram` the match adapter
//!   runs) and generated (`nbh_behaviors::nimbro`), interleaved batches on the same inputs; both
//!   medians and the ratio (target ≤ 10×);
//! - loading the team: reading, parsing and checking its files, lowering and compiling it for the
//!   interpreter (target < 100 ms), median of repeated loads.
//!
//! Run: `cargo bench -p nbh-interp --bench interp_tick`. Prints medians measured in this run. Tick
//! batches are timed by the thread's CPU time, so that other processes on a busy machine do not
//! count (their cache traffic still does).
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use nbh_compiler::diagnostics::Color;
use nbh_interp::{InterfaceProgram, Source, load};
use nbh_runtime::program::DynProgram;
use nbh_runtime::robot::{Inputs, Outputs};
use nbh_runtime::{Pose2, Vec2};

/// Ticks per measured batch (2.4 s of robot time).
const BATCH: usize = 200;
/// Batches of each, interleaved.
const ROUNDS: usize = 200;

/// The CPU time this thread has used.
fn thread_cpu() -> Duration {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write into; the clock id is a constant Linux knows.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// A moving scene: a ball circling in front of the robot, a goal ahead, the game playing, servos
/// warm; the same at every run.
fn scene(n: usize) -> Inputs {
    let t = n as f64 * 0.012;
    let mut i = Inputs::default();
    for (k, s) in i.servo.iter_mut().enumerate() {
        s.position = (t + k as f64).sin() * 0.1;
        s.temperature = 45.0 + 10.0 * (t * 0.1 + k as f64).sin();
        s.voltage = 12.0;
    }
    i.imu.accel = Vec2::new(0.02 * (t * 3.0).sin(), 0.01 * t.cos());
    i.imu.gyro = Vec2::new(0.05 * (t * 2.0).sin(), 0.0);
    i.ball.pos = Vec2::new(1.0 + 0.8 * (t * 0.4).cos(), 0.6 * (t * 0.4).sin());
    i.ball.conf = 0.5 + 0.5 * (t * 0.3).sin();
    i.opponent_goal.pos = Vec2::new(3.0, 0.2 * t.sin());
    i.opponent_goal.conf = 0.8;
    i.localization.pose = Pose2::new(-1.0 + 0.1 * t.sin(), 0.3, 0.1 * t.cos());
    i.localization.conf = 0.7;
    i.game.state = nbh_runtime::robot::Game::Playing;
    i.game.players = 2;
    i.player_number = 1;
    i
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn batch(program: &mut dyn DynProgram<Inputs, Outputs>, inputs: &[Inputs], outputs: &mut Outputs) -> Duration {
    let start = thread_cpu();
    for i in inputs {
        program.step(black_box(i), outputs, None);
    }
    black_box(&outputs);
    (thread_cpu() - start) / inputs.len() as u32
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../behaviors/programs/nimbro");
    let source = Source { paths: vec![dir], program: None };

    // Loading: check + lower + compile, from the files.
    let mut loads = Vec::new();
    let mut checks = Vec::new();
    let mut loaded = None;
    for _ in 0..15 {
        let start = Instant::now();
        let files = nbh_interp::load::files_of(&source.paths).expect("files");
        let checked = nbh_compiler::check_files(&files, &mut nbh_compiler::loader::FsLoader).expect("readable");
        checks.push(start.elapsed());
        black_box(checked);
        let start = Instant::now();
        let l = load(&source, Color::Never).unwrap_or_else(|e| panic!("{e}"));
        loads.push(start.elapsed());
        loaded = Some(l);
    }
    let loaded = loaded.expect("loaded");
    let team = nbh_behaviors::TEAMS.iter().find(|t| t.name == "nimbro").expect("the nimbro team");

    let inputs: Vec<Inputs> = (0..BATCH * 2).map(scene).collect();
    let mut compiled = (team.new)();
    let mut interpreted = InterfaceProgram::new(loaded.plan.clone()).expect("on the interface");
    let (mut out_c, mut out_i) = (Outputs::default(), Outputs::default());
    // Warm up both (caches, the gait's first steps).
    batch(&mut *compiled, &inputs[..BATCH], &mut out_c);
    batch(&mut interpreted, &inputs[..BATCH], &mut out_i);
    let (mut gen_times, mut int_times) = (Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        let slice = &inputs[(round % 2) * BATCH..(round % 2 + 1) * BATCH];
        gen_times.push(batch(&mut *compiled, slice, &mut out_c));
        int_times.push(batch(&mut interpreted, slice, &mut out_i));
    }
    assert_eq!(out_c, out_i, "the same ticks give the same outputs");
    let (g, i) = (median(gen_times), median(int_times));
    let (instances, words) = loaded.plan.size();
    println!(
        "nimbro robot tick ({instances} layer instances, {words} frame words), thread CPU time, medians of \
         {ROUNDS} interleaved batches of {BATCH} ticks:"
    );
    println!("  generated:   {:>8.2} µs", g.as_secs_f64() * 1e6);
    println!("  interpreted: {:>8.2} µs", i.as_secs_f64() * 1e6);
    println!("  ratio:       {:>8.2}x (target ≤ 10x)", i.as_secs_f64() / g.as_secs_f64());
    println!("loading the nimbro team (median of {} loads):", loads.len());
    println!("  read + parse + check:            {:>7.2} ms", median(checks).as_secs_f64() * 1e3);
    println!("  + lower + compile (nbh_interp::load): {:>7.2} ms (target < 100 ms)", median(loads).as_secs_f64() * 1e3);
}
