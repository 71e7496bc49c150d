//! The cost of `nbh match --mcap` on the default match (nimbro vs chaser, 2 v 2, seed 1, two
//! 10-minute halves): runs the built `nbh` binary as a child process five times without and
//! five times with `--mcap`, interleaved (so the machine's load hits both alike), and prints the
//! medians of the MCAP's size (target ≤ 100 MB), the peak memory of the process that writes it
//! (max RSS from `wait4`, target ≤ 200 MB) and the wall-time ratio with / without the trace
//! (target ≤ 1.5x), with the CPU time of each (the trace's writer thread runs beside the
//! simulation, on the other core when one is free) and the load average before and after.
//!
//! Run: `cargo bench -p nbh --bench trace_match` (add `-- --quick` for one run of each, or
//! `-- --runs N`). Wall times depend on the machine's load; the CPU times hardly, and the sizes
//! not at all (the MCAP is the same bytes every run).
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// One finished child: wall time, user and system CPU time (s), and max RSS (bytes).
struct Run {
    wall: f64,
    user: f64,
    system: f64,
    max_rss: u64,
}

/// Runs `nbh match <args>` and measures it with `wait4` (the child's own rusage).
fn run_match(args: &[&str]) -> Run {
    let start = Instant::now();
    // Waited for below with `wait4`, which also gives the child's rusage.
    #[allow(clippy::zombie_processes)]
    let child = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .arg("match")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start nbh");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value for wait4 to overwrite.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our child, not yet waited for; both pointers are valid.
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    let wall = start.elapsed().as_secs_f64();
    assert_eq!(waited, pid, "wait4 failed");
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "nbh match {args:?} failed: {status}");
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Run {
        wall,
        user: seconds(usage.ru_utime),
        system: seconds(usage.ru_stime),
        // Linux reports ru_maxrss in KiB.
        max_rss: usage.ru_maxrss as u64 * 1024,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    // `cargo test --benches` runs this binary with `--test`-less arguments too: only `cargo
    // bench` passes `--bench`.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let args: Vec<String> = std::env::args().collect();
    let runs = match args.iter().position(|a| a == "--runs") {
        Some(i) => args.get(i + 1).and_then(|n| n.parse().ok()).expect("--runs N"),
        None if args.iter().any(|a| a == "--quick") => 1,
        None => 5,
    };
    let load_before = load_average();
    let dir = std::env::temp_dir().join(format!("nbh-trace-match-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mcap = dir.join("match.mcap");
    let mcap_arg = mcap.to_str().expect("UTF-8 temp path");
    let (mut plain, mut traced, mut sizes) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..runs {
        plain.push(run_match(&[]));
        traced.push(run_match(&["--mcap", mcap_arg]));
        sizes.push(std::fs::metadata(&mcap).expect("the MCAP was written").len() as f64);
        let (p, t) = (&plain[i], &traced[i]);
        println!(
            "run {}: without trace {:.2} s (user {:.2} s, sys {:.2} s, max RSS {:.1} MB); with --mcap {:.2} s \
             (user {:.2} s, sys {:.2} s, max RSS {:.1} MB), {:.1} MB of MCAP",
            i + 1,
            p.wall,
            p.user,
            p.system,
            p.max_rss as f64 / 1e6,
            t.wall,
            t.user,
            t.system,
            t.max_rss as f64 / 1e6,
            sizes[i] / 1e6
        );
    }
    check_reads_back(&mcap);
    let field = |v: &[Run], f: fn(&Run) -> f64| median(v.iter().map(f).collect());
    let (wall_plain, wall_traced) = (field(&plain, |r| r.wall), field(&traced, |r| r.wall));
    let (cpu_plain, cpu_traced) = (field(&plain, |r| r.user + r.system), field(&traced, |r| r.user + r.system));
    let rss = field(&traced, |r| r.max_rss as f64);
    let size = median(sizes);
    println!("\n== default match with --mcap (medians of {runs} interleaved runs) ==");
    println!("load average:     {load_before} before, {} after (1, 5, 15 min)", load_average());
    println!("MCAP size:        {:8.1} MB   (target ≤ 100 MB)", size / 1e6);
    println!(
        "peak memory:      {:8.1} MB   (max RSS with the trace, target ≤ 200 MB; {:.1} MB without)",
        rss / 1e6,
        field(&plain, |r| r.max_rss as f64) / 1e6
    );
    println!(
        "wall time:        {wall_traced:8.2} s    vs {wall_plain:.2} s without: {:.2}x (target ≤ 1.5x)",
        wall_traced / wall_plain
    );
    println!(
        "CPU time:         {cpu_traced:8.2} s    vs {cpu_plain:.2} s without: {:.2}x (both threads)",
        cpu_traced / cpu_plain
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The first three fields of `/proc/loadavg`.
fn load_average() -> String {
    let text = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    text.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
}

/// The file is a complete trace: it reads back with the world and both teams' layers.
fn check_reads_back(path: &Path) {
    let trace = nbh_runtime::trace::read_trace(path).expect("the MCAP reads back");
    assert_eq!(trace.layers.len(), 1 + 2 * 27 + 2, "world, two nimbro robots, two chasers");
    assert!(trace.layers[0].ticks.len() > 100_000, "a whole match of world rows");
}
