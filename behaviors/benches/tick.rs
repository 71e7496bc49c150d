//! Tick cost of generated code (issue 3's performance targets):
//! - one base tick of the full KidSize robot (`programs/kid_size`: 20 joints, 5 body parts, a
//!   player layer with 10 behaviors, a team layer with 5), target under 5 µs median;
//! - one generated layer against a hand-written Rust equivalent (the joint layer), target at
//!   most 1.2x;
//! - the same robot tick with the trace recorder on, target at most 20 % more, on the robot
//!   thread's own CPU time: with rings of 256 and 1,024 ticks, and streaming to MCAP as `nbh
//!   match --mcap` does (slabs handed to the writer thread, which encodes and compresses them on
//!   another core; its CPU per tick is printed too).
//!
//! Run: `cargo bench -p nbh-behaviors --bench tick` (`-- --figures` for the figures without
//! criterion's runs). The figures are printed after criterion's, from medians measured in this
//! run.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group};
use nbh_behaviors::kid_size::kid_size::{Inputs, Outputs, Robot, SCHEMA};
use nbh_behaviors::kid_size::{HOT, JointServoLayer, ServoState};
use nbh_runtime::program::Program;
use nbh_runtime::trace::{McapOptions, McapSink, TraceLayout, TraceRecorder, TraceStream};

/// Bytes the MCAP writer produced (it seeks back to patch chunk headers); nothing is kept.
#[derive(Default)]
struct Discard {
    pos: u64,
    len: u64,
}

impl std::io::Write for Discard {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.pos += buf.len() as u64;
        self.len = self.len.max(self.pos);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Discard {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.pos = match to {
            std::io::SeekFrom::Start(p) => p,
            std::io::SeekFrom::End(d) => self.len.saturating_add_signed(d),
            std::io::SeekFrom::Current(d) => self.pos.saturating_add_signed(d),
        };
        Ok(self.pos)
    }
}

fn inputs(n: u64) -> Inputs {
    let mut i = Inputs::default();
    let t = n as f64 * 0.012;
    for (k, s) in i.servo.iter_mut().enumerate() {
        *s = ServoState {
            position: (t + k as f64).sin() * 0.1,
            speed: 0.0,
            load: 0.2,
            temperature: 40.0,
            voltage: 12.0,
        };
    }
    i.imu.accel = nbh_runtime::Vec2::new(0.01 * t.sin(), 0.0);
    i.ball.conf = 0.5 + 0.5 * (t * 0.3).sin();
    i.ball.pos = nbh_runtime::Vec2::new(1.0 + t.cos(), 0.3 * t.sin());
    i
}

/// The joint layer written by hand, doing what the generated `JointServoLayer` does.
struct HandJoint {
    state: ServoState,
    target: f64,
    relax: bool,
    hot: bool,
    position: f64,
    stiffness: f64,
    alpha_follow: f64,
    alpha_relax: f64,
    faults: u64,
}

impl HandJoint {
    fn step(&mut self) {
        let temperature = self.state.temperature;
        if temperature > HOT {
            self.hot = true;
        } else if temperature < HOT - 5.0 {
            self.hot = false;
        }
        let relax = if self.relax || self.hot { 1.0 } else { 0.0 };
        let follow = (1.0f64 - relax).max(0.0);
        let mut position = self.position;
        let mut stiffness = self.stiffness;
        if follow > 0.0 {
            position += follow * (self.target - self.position);
            stiffness += 0.2 * follow * (1.0 - self.stiffness);
        }
        if relax > 0.0 {
            stiffness += relax * (0.0 - self.stiffness);
        }
        if position.is_finite() {
            self.position = position;
        } else {
            self.faults += 1;
        }
        if stiffness.is_finite() {
            self.stiffness = stiffness;
        } else {
            self.faults += 1;
        }
        self.alpha_follow = follow;
        self.alpha_relax = relax;
    }
}

fn median_of(mut f: impl FnMut() -> Duration, runs: usize) -> Duration {
    let mut v: Vec<Duration> = (0..runs).map(|_| f()).collect();
    v.sort();
    v[v.len() / 2]
}

/// Median time per call over `runs` batches of `n` calls.
fn per_call(n: u32, runs: usize, mut f: impl FnMut(u32)) -> f64 {
    median_of(
        || {
            let start = Instant::now();
            for i in 0..n {
                f(i);
            }
            start.elapsed()
        },
        runs,
    )
    .as_secs_f64()
        / n as f64
}

/// CPU time of `clock` in ns: `CLOCK_THREAD_CPUTIME_ID` (this thread: unlike wall time, not
/// stretched by other processes or the trace's writer thread) or `CLOCK_PROCESS_CPUTIME_ID`
/// (every thread). Not `/proc/thread-self/schedstat`, which the kernel updates only at its
/// scheduler tick (4 ms, as coarse as a batch: earlier figures from it scattered by ±20 %).
fn cpu_ns(clock: libc::clockid_t) -> u64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec for the call to fill.
    let ok = unsafe { libc::clock_gettime(clock, &mut t) } == 0;
    assert!(ok, "clock_gettime failed");
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// This thread's CPU time per call of `f`, over one batch of `n` calls.
fn cpu_per_call(n: u32, mut f: impl FnMut(u32)) -> f64 {
    let start = cpu_ns(libc::CLOCK_THREAD_CPUTIME_ID);
    for i in 0..n {
        f(i);
    }
    (cpu_ns(libc::CLOCK_THREAD_CPUTIME_ID) - start) as f64 * 1e-9 / n as f64
}

fn benches(c: &mut Criterion) {
    let inputs: Vec<Inputs> = (0..1024).map(inputs).collect();
    let mut out = Outputs::default();
    let mut robot = Robot::new();
    let mut n = 0usize;
    c.bench_function("kid_size tick", |b| {
        b.iter(|| {
            robot.step(black_box(&inputs[n & 1023]), &mut out, None);
            n += 1;
        })
    });
    let mut recorder = TraceRecorder::new(&SCHEMA, 1024).expect("valid schema");
    c.bench_function("kid_size tick, trace on", |b| {
        b.iter(|| {
            robot.step(black_box(&inputs[n & 1023]), &mut out, Some(&mut recorder));
            n += 1;
        })
    });
    let mut generated = JointServoLayer::new(3);
    c.bench_function("joint layer, generated", |b| {
        b.iter(|| {
            generated.s_state = black_box(inputs[n & 1023].servo[3]);
            generated.s_target = black_box(0.3);
            generated.sense();
            generated.act();
            n += 1;
        })
    });
    let mut hand = HandJoint {
        state: ServoState::default(),
        target: 0.0,
        relax: false,
        hot: false,
        position: 0.0,
        stiffness: 1.0,
        alpha_follow: 0.0,
        alpha_relax: 0.0,
        faults: 0,
    };
    c.bench_function("joint layer, hand-written", |b| {
        b.iter(|| {
            hand.state = black_box(inputs[n & 1023].servo[3]);
            hand.target = black_box(0.3);
            hand.step();
            n += 1;
        })
    });
    black_box((&robot, &generated, hand.position, hand.faults));
}

/// The trace's cost on the robot thread, in this thread's CPU time: rounds of `ROUND_TICKS`
/// ticks, one batch per mode in a rotating order, and each mode's ratio to the round's untraced
/// batch; the figures are medians over the rounds (a paired ratio cancels the machine's drift,
/// which moves the batches of one round alike). Also the writer thread's CPU per streamed tick
/// (the process's CPU time while streaming, less this thread's).
fn trace_overhead() {
    const ROUNDS: usize = 61;
    const ROUND_TICKS: u32 = 4_000;
    let inputs: Vec<Inputs> = (0..1024).map(inputs).collect();
    let mut out = Outputs::default();
    let mut robot = Robot::new();
    // A ring of 256 ticks (about one slab's memory, never leaves this core); a ring of 1,024
    // ticks (12 s, a ring per layer, larger than the core's L2 cache); a stream recorder, which
    // hands 256-tick slabs to the writer thread (MCAP, zstd) as `nbh match --mcap` does.
    let mut small = TraceRecorder::new(&SCHEMA, 256).expect("valid schema");
    let mut large = TraceRecorder::new(&SCHEMA, 1024).expect("valid schema");
    let stream = TraceStream::new(McapSink::new(Discard::default(), "kid_size", McapOptions::default()).expect("sink"))
        .expect("writer thread");
    let mut streamed = stream.recorder(TraceLayout::from_schema(&SCHEMA)).expect("valid schema");
    const MODES: [&str; 4] = ["no trace", "256-tick ring", "1,024-tick ring", "streamed to MCAP"];
    let (mut cpu, mut ratio): (Vec<Vec<f64>>, Vec<Vec<f64>>) = (vec![Vec::new(); 4], vec![Vec::new(); 4]);
    let mut writer_cpu = Vec::new();
    let mut tick = 0_usize;
    for round in 0..ROUNDS {
        let mut this = [0.0; 4];
        for k in 0..MODES.len() {
            let mode = (round + k) % MODES.len();
            let mut trace = match mode {
                0 => None,
                1 => Some(&mut small),
                2 => Some(&mut large),
                _ => Some(&mut streamed),
            };
            let process = cpu_ns(libc::CLOCK_PROCESS_CPUTIME_ID);
            this[mode] = cpu_per_call(ROUND_TICKS, |_| {
                robot.step(black_box(&inputs[tick & 1023]), &mut out, trace.as_deref_mut());
                tick += 1;
            });
            if mode == 3 {
                let process = (cpu_ns(libc::CLOCK_PROCESS_CPUTIME_ID) - process) as f64 * 1e-9 / f64::from(ROUND_TICKS);
                writer_cpu.push(process - this[mode]);
            }
        }
        for m in 0..MODES.len() {
            cpu[m].push(this[m]);
            ratio[m].push(this[m] / this[0]);
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "\n== trace overhead on the robot thread (its CPU time; medians of {ROUNDS} rounds of {ROUND_TICKS} ticks) =="
    );
    println!("kid_size tick, {:<18} {:8.3} µs  (target < 5 µs)", format!("{}:", MODES[0]), med(&mut cpu[0]) * 1e6);
    for m in 1..MODES.len() {
        println!(
            "kid_size tick, {:<18} {:8.3} µs  ({:+.1} %, median of the paired ratios; target ≤ +20 %)",
            format!("{}:", MODES[m]),
            med(&mut cpu[m]) * 1e6,
            (med(&mut ratio[m]) - 1.0) * 100.0
        );
    }
    println!(
        "  + writer thread (encode, zstd, MCAP): {:.2} µs of CPU per streamed tick, on the other core",
        med(&mut writer_cpu) * 1e6
    );
    black_box((&robot, &small, &large));
    let written = stream.finish([streamed]).expect("the stream finishes").into_inner().len;
    println!("(the stream wrote {:.1} MB of MCAP)", written as f64 / 1e6);
}

/// The generated joint layer against the hand-written one: interleaved medians.
fn joint_layer_ratio() {
    let inputs: Vec<Inputs> = (0..1024).map(inputs).collect();
    let mut generated = JointServoLayer::new(3);
    let mut hand = HandJoint {
        state: ServoState::default(),
        target: 0.0,
        relax: false,
        hot: false,
        position: 0.0,
        stiffness: 1.0,
        alpha_follow: 0.0,
        alpha_relax: 0.0,
        faults: 0,
    };
    let (mut gen_t, mut hand_t) = (Vec::new(), Vec::new());
    for _ in 0..15 {
        gen_t.push(per_call(200_000, 1, |i| {
            generated.s_state = black_box(inputs[i as usize & 1023].servo[3]);
            generated.s_target = black_box(0.3);
            generated.sense();
            generated.act();
        }));
        hand_t.push(per_call(200_000, 1, |i| {
            hand.state = black_box(inputs[i as usize & 1023].servo[3]);
            hand.target = black_box(0.3);
            hand.step();
        }));
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (g, h) = (med(&mut gen_t), med(&mut hand_t));
    println!("joint layer, generated:     {:8.2} ns", g * 1e9);
    println!(
        "joint layer, hand-written:  {:8.2} ns  (generated / hand-written = {:.2}x, target ≤ 1.2x)",
        h * 1e9,
        g / h
    );
    black_box((&generated, hand.position, hand.faults));
}

criterion_group!(group, benches);

fn main() {
    // `cargo test --benches` runs this with `--bench`-less arguments: keep it short there.
    if std::env::args().any(|a| a == "--test") {
        return;
    }
    // `-- --figures` skips criterion and prints only the figures below.
    if !std::env::args().any(|a| a == "--figures") {
        group();
        Criterion::default().configure_from_args().final_summary();
    }
    trace_overhead();
    joint_layer_ratio();
}
