//! The wall-clock driver's pacing, overrun skipping and jitter figures, on a fake clock so every
//! number is exact.

use std::cell::Cell;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};

use nbh_runtime::clock::{FakeClock, RtStatus, Tick, WallClockDriver};
use nbh_runtime::program::{Plant, Program};
use nbh_runtime::trace::{TraceRecorder, TraceSchema};

static SCHEMA: TraceSchema = TraceSchema { program: "paced", base_period_us: 10_000, layers: &[] };

#[derive(Default)]
struct Counter {
    tick: u64,
}

impl Program for Counter {
    type Inputs = ();
    type Outputs = ();
    const SCHEMA: &'static TraceSchema = &SCHEMA;
    fn step(&mut self, _: &(), _: &mut (), _: Option<&mut TraceRecorder>) {
        self.tick += 1;
    }
    fn tick(&self) -> u64 {
        self.tick
    }
    fn faults(&self) -> u64 {
        0
    }
}

/// Records when each tick started and spends a scripted amount of (fake) time in each tick.
struct Scripted {
    now: Rc<Cell<u64>>,
    work_ns: Vec<u64>,
    starts_ns: Vec<u64>,
    stop_after: Option<(u64, &'static AtomicBool)>,
}

impl Plant<Counter> for Scripted {
    fn sense(&mut self, tick: Tick, _: &mut ()) {
        assert_eq!(tick.base_period_us, 10_000);
        self.starts_ns.push(self.now.get());
    }
    fn actuate(&mut self, tick: Tick, _: &()) {
        let work = self.work_ns.get(tick.index as usize).copied().unwrap_or(1_000_000);
        self.now.set(self.now.get() + work);
        if let Some((n, flag)) = self.stop_after
            && tick.index + 1 == n
        {
            flag.store(true, Ordering::Relaxed);
        }
    }
}

const MS: u64 = 1_000_000;
const LATE: u64 = 50_000; // every wake-up 50 µs after its deadline

fn driver(start: u64) -> (WallClockDriver<Counter, FakeClock>, Rc<Cell<u64>>) {
    let clock = FakeClock::new(start, LATE);
    let now = clock.handle();
    (WallClockDriver::with_status(clock, RtStatus::default()), now)
}

#[test]
fn ticks_start_on_absolute_deadlines_without_drift() {
    let (mut d, now) = driver(5 * MS);
    let mut plant = Scripted { now, work_ns: vec![3 * MS; 6], starts_ns: vec![], stop_after: None };
    let report = d.run(&mut Counter::default(), &mut plant, 6, None);
    assert_eq!(report.ticks, 6);
    // The first tick runs at once; then start + k·period + latency: the latency never accumulates.
    let expected: Vec<u64> = (0..6).map(|k| if k == 0 { 5 * MS } else { 5 * MS + k * 10 * MS + LATE }).collect();
    assert_eq!(plant.starts_ns, expected);
    let j = d.report();
    assert_eq!((j.samples, j.overruns, j.skipped_periods), (6, 0, 0));
    assert_eq!((j.p50_us, j.p99_us, j.max_us), (50, 50, 50));
    assert_eq!(j.max_exec_us, 3_000);
}

#[test]
fn overrun_skips_whole_periods_and_counts_them() {
    let (mut d, now) = driver(0);
    // tick 1 takes 25 ms: it starts at 10.05 ms and ends at 35.05 ms, past the deadlines at 20
    // and 30 ms, which are skipped; tick 2 starts on the 40 ms deadline.
    let work = vec![MS, 25 * MS, MS, 41 * MS, MS];
    let mut plant = Scripted { now, work_ns: work, starts_ns: vec![], stop_after: None };
    d.run(&mut Counter::default(), &mut plant, 5, None);
    // tick 3 starts at 50.05 ms and ends at 91.05 ms: deadlines 60, 70, 80, 90 skipped.
    assert_eq!(plant.starts_ns, [0, 10 * MS + LATE, 40 * MS + LATE, 50 * MS + LATE, 100 * MS + LATE]);
    let j = d.report();
    assert_eq!((j.overruns, j.skipped_periods), (2, 6));
    assert_eq!(j.max_exec_us, 41_000);
    assert!(j.to_string().contains("2 overruns, 6 periods skipped"), "{j}");
}

#[test]
fn ending_exactly_on_the_next_deadline_is_not_an_overrun() {
    let (mut d, now) = driver(0);
    // tick 1 starts at 10.05 ms and ends exactly at 20 ms: tick 2 starts at once, on time.
    let mut plant = Scripted { now, work_ns: vec![MS, 10 * MS - LATE, MS], starts_ns: vec![], stop_after: None };
    d.run(&mut Counter::default(), &mut plant, 3, None);
    assert_eq!(plant.starts_ns, [0, 10 * MS + LATE, 20 * MS]);
    let j = d.report();
    assert_eq!((j.overruns, j.skipped_periods), (0, 0));
    assert_eq!((j.p50_us, j.max_us), (0, 50));
}

#[test]
fn run_until_stops_when_the_flag_is_set() {
    static STOP: AtomicBool = AtomicBool::new(false);
    let (mut d, now) = driver(0);
    let mut plant = Scripted { now, work_ns: vec![], starts_ns: vec![], stop_after: Some((4, &STOP)) };
    let mut program = Counter::default();
    let report = d.run_until(&mut program, &mut plant, None, &STOP);
    assert_eq!((report.ticks, program.tick), (4, 4));
}
