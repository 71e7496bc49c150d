//! Front-end speed: parse + all checks of synthetic programs of 2,500 to 10,000 behaviors.
//!
//! Prints, per size, the lines, the median of several runs and the ratio to the half size
//! (linear growth means about 2.0). Run: `cargo bench -p nbh-compiler --bench front_end`.

use std::time::{Duration, Instant};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    // `cargo test` runs benches with `--bench`-less args; keep that quick.
    let quick = std::env::args().any(|a| a == "--test");
    let sizes: &[usize] = if quick { &[100, 200] } else { &[2_500, 5_000, 10_000] };
    let runs = if quick { 1 } else { 9 };
    let mut previous: Option<Duration> = None;
    println!("{:>10} {:>8} {:>12} {:>14}", "behaviors", "lines", "median", "vs half size");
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
        let ratio = previous.map_or("-".to_string(), |p| format!("{:.2}x", m.as_secs_f64() / p.as_secs_f64()));
        println!("{n:>10} {lines:>8} {:>9.1} ms {ratio:>14}", m.as_secs_f64() * 1e3);
        previous = Some(m);
    }
}
