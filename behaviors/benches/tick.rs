//! Tick cost of generated code (issue 3's performance targets):
//! - one base tick of the full KidSize robot (`programs/kid_size`: 20 joints, 5 body parts, a
//!   player layer with 10 behaviors, a team layer with 5), target under 5 µs median;
//! - one generated layer against a hand-written Rust equivalent (the joint layer), target at
//!   most 1.2x;
//! - the same robot tick with the trace recorder on, target at most 20 % more: with a ring of
//!   1,024 ticks, and streaming to MCAP as `nbh match --mcap` does (slabs handed to the writer
//!   thread, which encodes and compresses them, on another core if there is one free).
//!
//! Run: `cargo bench -p nbh-behaviors --bench tick`. The ratios are printed after criterion's
//! figures, from medians measured in this run.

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

/// CPU time this thread has run, in ns (`/proc/thread-self/schedstat`): unlike wall time, it
/// does not count the time other processes (or the trace's writer thread) take the core away.
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|n| n.parse().ok()))
        .unwrap_or(0)
}

/// CPU time of the whole process (every thread), in s (`/proc/self/stat`, 100 Hz clock ticks).
fn process_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the `(comm)`, from the state (0): utime is the 11th, stime the 12th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<u64>().ok()).unwrap_or(0);
    (ticks(11) + ticks(12)) as f64 / 100.0
}

/// This thread's CPU time per call of `f`, over one batch of `n` calls.
fn cpu_per_call(n: u32, mut f: impl FnMut(u32)) -> f64 {
    let start = thread_cpu_ns();
    for i in 0..n {
        f(i);
    }
    (thread_cpu_ns() - start) as f64 * 1e-9 / n as f64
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

/// Ratios from interleaved medians of this run (criterion's figures are printed above).
fn ratios() {
    let inputs: Vec<Inputs> = (0..1024).map(inputs).collect();
    let mut out = Outputs::default();
    let mut robot = Robot::new();
    // A ring of 1,024 ticks (12 s, a ring per layer, larger than the core's L2 cache); a ring of
    // 256 ticks (about one slab's memory, never leaves this core); a stream recorder holds one
    // 256-tick slab and hands it to the writer thread (MCAP, zstd) as a match records it.
    let mut recorder = TraceRecorder::new(&SCHEMA, 1024).expect("valid schema");
    let mut small = TraceRecorder::new(&SCHEMA, 256).expect("valid schema");
    let stream = TraceStream::new(McapSink::new(Discard::default(), "kid_size", McapOptions::default()).expect("sink"))
        .expect("writer thread");
    let mut big = stream.recorder(TraceLayout::from_schema(&SCHEMA)).expect("valid schema");
    let (mut off, mut on, mut on_big, mut gen_t, mut hand_t) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut cpu_off, mut cpu_on, mut cpu_small, mut cpu_stream) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut stream_process_cpu = 0.0;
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
    for _ in 0..15 {
        off.push(per_call(20_000, 1, |i| robot.step(black_box(&inputs[i as usize & 1023]), &mut out, None)));
        on.push(per_call(20_000, 1, |i| {
            robot.step(black_box(&inputs[i as usize & 1023]), &mut out, Some(&mut recorder))
        }));
        on_big
            .push(per_call(20_000, 1, |i| robot.step(black_box(&inputs[i as usize & 1023]), &mut out, Some(&mut big))));
        cpu_off.push(cpu_per_call(20_000, |i| robot.step(black_box(&inputs[i as usize & 1023]), &mut out, None)));
        cpu_on.push(cpu_per_call(20_000, |i| {
            robot.step(black_box(&inputs[i as usize & 1023]), &mut out, Some(&mut recorder))
        }));
        cpu_small.push(cpu_per_call(20_000, |i| {
            robot.step(black_box(&inputs[i as usize & 1023]), &mut out, Some(&mut small))
        }));
        let process_start = process_cpu_s();
        cpu_stream.push(cpu_per_call(20_000, |i| {
            robot.step(black_box(&inputs[i as usize & 1023]), &mut out, Some(&mut big))
        }));
        stream_process_cpu += process_cpu_s() - process_start;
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
    let (off, on, on_big, g, h) = (med(&mut off), med(&mut on), med(&mut on_big), med(&mut gen_t), med(&mut hand_t));
    let (c_off, c_on, c_small, c_stream) =
        (med(&mut cpu_off), med(&mut cpu_on), med(&mut cpu_small), med(&mut cpu_stream));
    println!("\n== figures (interleaved medians of 15 batches) ==");
    println!("kid_size tick:              {:8.3} µs  (target < 5 µs)", off * 1e6);
    println!(
        "kid_size tick, trace on:    {:8.3} µs  ({:+.1} %, target ≤ +20 %; 1,024-tick buffer)",
        on * 1e6,
        (on / off - 1.0) * 100.0
    );
    println!(
        "kid_size tick, trace on:    {:8.3} µs  ({:+.1} %, target ≤ +20 %; streamed to MCAP)",
        on_big * 1e6,
        (on_big / off - 1.0) * 100.0
    );
    println!("== the same on this thread's CPU time (not stretched by other processes or the writer) ==");
    println!("kid_size tick:              {:8.3} µs", c_off * 1e6);
    println!(
        "kid_size tick, trace on:    {:8.3} µs  ({:+.1} %; 1,024-tick buffer)",
        c_on * 1e6,
        (c_on / c_off - 1.0) * 100.0
    );
    println!(
        "kid_size tick, trace on:    {:8.3} µs  ({:+.1} %; 256-tick buffer)",
        c_small * 1e6,
        (c_small / c_off - 1.0) * 100.0
    );
    println!(
        "kid_size tick, trace on:    {:8.3} µs  ({:+.1} %; streamed to MCAP: row writes and slab hand-offs)",
        c_stream * 1e6,
        (c_stream / c_off - 1.0) * 100.0
    );
    let writer = stream_process_cpu / (15.0 * 20_000.0) - c_stream;
    println!(
        "  + writer thread (encode, zstd, MCAP): about {:.2} µs of CPU per tick (process CPU, 10 ms clock)",
        writer * 1e6
    );
    println!("joint layer, generated:     {:8.2} ns", g * 1e9);
    println!(
        "joint layer, hand-written:  {:8.2} ns  (generated / hand-written = {:.2}x, target ≤ 1.2x)",
        h * 1e9,
        g / h
    );
    black_box((&robot, &generated, hand.position, hand.faults, &recorder, &small));
    let written = stream.finish([big]).expect("the stream finishes").into_inner().len;
    println!("(the stream wrote {:.1} MB of MCAP)", written as f64 / 1e6);
}

criterion_group!(group, benches);

fn main() {
    // `cargo test --benches` runs this with `--bench`-less arguments: keep it short there.
    if std::env::args().any(|a| a == "--test") {
        return;
    }
    group();
    Criterion::default().configure_from_args().final_summary();
    ratios();
}
