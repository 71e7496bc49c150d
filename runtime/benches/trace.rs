//! Cost of tracing: `cargo bench -p nbh-runtime --bench trace`.
//!
//! Criterion measures one recorder row (the per-row cost), 1000 demo ticks with the recorder off
//! and on (a 100 000-tick ring, larger than the caches), and exporting, and prints its medians.
//! At the end the bench measures the overhead of
//! recording itself (medians of interleaved runs off and on) for a cache-resident and a large ring
//! and prints them against the 20 % budget.

use std::hint::black_box;
use std::io::Cursor;
use std::time::Instant;

use criterion::{BatchSize, Criterion, Throughput};
use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::trace::{TraceRecorder, write_csv, write_mcap};

mod common;

const TICKS: u64 = 1_000;

fn recorder(c: &mut Criterion) {
    let mut g = c.benchmark_group("recorder");
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, 10_000).expect("demo schema is valid");
    let mut tick = 0_u64;
    g.bench_function("row_10_columns", |b| {
        b.iter(|| {
            tick += 2;
            let row = rec.row(1, tick);
            for (i, v) in row.iter_mut().enumerate() {
                *v = black_box(i as f64);
            }
        })
    });
    g.finish();
}

fn run(ticks: u64, rec: Option<&mut TraceRecorder>) -> u64 {
    let mut program = DemoProgram::new();
    let mut plant = DemoPlant::new();
    VirtualClock::new().run(&mut program, &mut plant, ticks, rec).ticks
}

fn ticks(c: &mut Criterion) {
    let mut g = c.benchmark_group("tick");
    g.throughput(Throughput::Elements(TICKS));
    g.bench_function("demo_1000_ticks_trace_off", |b| b.iter(|| run(black_box(TICKS), None)));
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, 100_000).expect("demo schema is valid");
    g.bench_function("demo_1000_ticks_trace_on", |b| b.iter(|| run(black_box(TICKS), Some(&mut rec))));
    g.finish();
}

fn export(c: &mut Criterion) {
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, TICKS).expect("demo schema is valid");
    run(TICKS, Some(&mut rec));
    let mut g = c.benchmark_group("export_1000_ticks");
    g.bench_function("mcap", |b| {
        b.iter_batched(
            || Cursor::new(Vec::with_capacity(1 << 20)),
            |mut out| write_mcap(&rec, &mut out).map(|()| out.into_inner().len()),
            BatchSize::SmallInput,
        )
    });
    g.bench_function("csv", |b| {
        b.iter_batched(
            || Vec::with_capacity(1 << 20),
            |mut out| write_csv(&rec, &mut out).map(|()| out.len()),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

/// Median ns per tick with the recorder off and on, over interleaved runs so drift in the
/// machine's speed hits both alike; once with a ring that stays in cache and once with one far
/// larger than the caches (a long game), where every row is a write miss.
fn overhead(ring_ticks: u64) {
    const RUNS: usize = 61;
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, ring_ticks).expect("demo schema is valid");
    let (mut off, mut on) = (Vec::with_capacity(RUNS), Vec::with_capacity(RUNS));
    // A first pass over the whole ring so the timed runs measure steady state.
    for _ in 0..ring_ticks.div_ceil(TICKS) {
        run(TICKS, Some(&mut rec));
    }
    for _ in 0..RUNS {
        let t = Instant::now();
        black_box(run(black_box(TICKS), None));
        off.push(t.elapsed().as_nanos() as f64 / TICKS as f64);
        let t = Instant::now();
        black_box(run(black_box(TICKS), Some(&mut rec)));
        on.push(t.elapsed().as_nanos() as f64 / TICKS as f64);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (off, on) = (median(&mut off), median(&mut on));
    let pct = (on / off - 1.0) * 100.0;
    println!(
        "trace overhead (demo program, ring of {ring_ticks} ticks, median of {RUNS} runs of {TICKS} \
         ticks): off {off:.1} ns/tick, on {on:.1} ns/tick, +{:.1} ns = +{pct:.1} % (budget 20 %)",
        on - off
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    recorder(&mut c);
    ticks(&mut c);
    export(&mut c);
    c.final_summary();
    // `cargo test --benches` runs this binary in test mode: skip the timing loop there.
    if !std::env::args().any(|a| a == "--test") {
        common::print_medians(&[
            "recorder/row_10_columns",
            "tick/demo_1000_ticks_trace_off",
            "tick/demo_1000_ticks_trace_on",
            "export_1000_ticks/mcap",
            "export_1000_ticks/csv",
        ]);
        if let (Some(off), Some(on)) =
            (common::median_ns("tick/demo_1000_ticks_trace_off"), common::median_ns("tick/demo_1000_ticks_trace_on"))
        {
            println!("criterion medians: trace on adds {:.1} % to a demo tick (budget 20 %)", (on / off - 1.0) * 100.0);
        }
        overhead(TICKS);
        overhead(100_000);
    }
}
