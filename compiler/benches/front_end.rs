//! Front-end speed: parse + all checks of synthetic programs of 2,500 to 10,000 behaviors, and of
//! one layer whose 1,000 to 20,000 behaviors form a single `priority` chain.
//!
//! Prints, per size, the lines, the median of several runs and the ratio to the previous size
//! (linear growth means the ratio of the sizes); for chains also the peak heap during one check
//! and during code generation (a counting allocator). Run:
//! `cargo bench -p nbh-compiler --bench front_end`.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The system allocator, counting the bytes live and their peak since the last reset.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f`, returning its result and the heap peak above what was live before, in bytes.
fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let v = f();
    (v, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ratio(now: Duration, previous: Option<Duration>) -> String {
    previous.map_or("-".to_string(), |p| format!("{:.2}x", now.as_secs_f64() / p.as_secs_f64()))
}

fn main() {
    // `cargo test` runs benches with `--bench`-less args; keep that quick.
    let quick = std::env::args().any(|a| a == "--test");
    let sizes: &[usize] = if quick { &[100, 200] } else { &[2_500, 5_000, 10_000] };
    let runs = if quick { 1 } else { 9 };
    let mut previous: Option<Duration> = None;
    println!("{:>10} {:>8} {:>12} {:>14}", "behaviors", "lines", "median", "vs previous");
    for &n in sizes {
        let text = nbh_compiler::synth::program(n);
        let lines = text.lines().count();
        let mut times = Vec::new();
        for _ in 0..runs {
            let start = Instant::now();
            let checked = nbh_compiler::check_sources(&[("synthetic.nbh", &text)]);
            times.push(start.elapsed());
            assert!(checked.diagnostics.is_empty(), "synthetic program must check clean");
        }
        let m = median(times);
        println!("{n:>10} {lines:>8} {:>9.1} ms {:>14}", m.as_secs_f64() * 1e3, ratio(m, previous));
        previous = Some(m);
    }

    println!();
    let chains: &[usize] = if quick { &[100, 200] } else { &[1_000, 10_000, 20_000] };
    let runs = if quick { 1 } else { 5 };
    println!(
        "{:>14} {:>12} {:>12} {:>12} {:>12} {:>14}",
        "chain length", "check", "vs previous", "check peak", "codegen", "codegen peak"
    );
    let mut previous: Option<Duration> = None;
    for &n in chains {
        let text = nbh_compiler::synth::priority_chain(n);
        let mut times = Vec::new();
        let mut peak = 0;
        let mut checked = None;
        for _ in 0..runs {
            let start = Instant::now();
            let (c, p) = peak_during(|| nbh_compiler::check_sources(&[("chain.nbh", &text)]));
            times.push(start.elapsed());
            assert!(c.diagnostics.is_empty(), "the chain program must check clean");
            peak = peak.max(p);
            checked = Some(c);
        }
        let checked = checked.expect("at least one run");
        let start = Instant::now();
        let (code, codegen_peak) =
            peak_during(|| nbh_compiler::codegen::generate(&checked.hir, &["chain.nbh".to_string()]));
        let codegen = start.elapsed();
        assert!(code.is_ok(), "the chain program must generate");
        let m = median(times);
        println!(
            "{n:>14} {:>9.1} ms {:>12} {:>9.1} MB {:>9.1} ms {:>11.1} MB",
            m.as_secs_f64() * 1e3,
            ratio(m, previous),
            peak as f64 / 1e6,
            codegen.as_secs_f64() * 1e3,
            codegen_peak as f64 / 1e6
        );
        previous = Some(m);
    }
}
