//! The wall-clock driver: one tick per base period against absolute deadlines.
//!
//! Guarantees: deadlines are `start + k · period` (`next += period`, no drift from sleep errors);
//! a tick whose work ends after the next deadline is an overrun: the driver skips every deadline
//! that has passed (whole periods, so the phase is kept), counts them, and never runs ticks back to
//! back to catch up. Logical time counts ticks stepped, so after skips it lags wall time by the
//! skipped periods. No allocation per tick.

use std::sync::atomic::{AtomicBool, Ordering};

use super::RunReport;
use super::jitter::{JitterReport, JitterStats};
use super::realtime::{RtOptions, RtStatus, enable_realtime};
use super::source::MonotonicClock;
use crate::program::{Plant, Program, run_tick};
use crate::trace::TraceRecorder;

/// The deadlines of a wall-clock loop and their statistics: the one implementation of the pacing
/// rule above, used by [`WallClockDriver`] and by loops that step a program themselves (a robot
/// process whose program is behind a pointer and whose bus cycle is part of the tick).
pub struct Pacer<C: MonotonicClock> {
    clock: C,
    period_ns: u64,
    /// The next deadline (`None`: the next [`Pacer::wait`] starts at once).
    deadline: Option<u64>,
    woke: u64,
    stats: JitterStats,
}

impl<C: MonotonicClock> Pacer<C> {
    /// Deadlines every `period_ns` (at least 1), the first at the first [`Pacer::wait`].
    pub fn new(clock: C, period_ns: u64) -> Self {
        Self { clock, period_ns: period_ns.max(1), deadline: None, woke: 0, stats: JitterStats::new() }
    }

    /// The next [`Pacer::wait`] starts at once and the deadlines count from it (statistics kept).
    pub fn restart(&mut self) {
        self.deadline = None;
    }

    /// Sleeps until the tick's deadline and records how late it woke.
    pub fn wait(&mut self) {
        let deadline = match self.deadline {
            Some(d) => d,
            None => *self.deadline.insert(self.clock.now_ns()),
        };
        self.clock.sleep_until_ns(deadline);
        self.woke = self.clock.now_ns();
        self.stats.record_latency(self.woke.saturating_sub(deadline));
    }

    /// Ends the tick: records its work time and moves to the next deadline, skipping (and
    /// counting) every whole period that has passed.
    pub fn done(&mut self) {
        let finished = self.clock.now_ns();
        self.stats.record_exec(finished.saturating_sub(self.woke));
        let mut deadline = self.deadline.unwrap_or(self.woke) + self.period_ns;
        if finished > deadline {
            // Every deadline up to `finished` has passed: skip them all, keep the phase.
            let missed = (finished - deadline) / self.period_ns + 1;
            deadline += missed * self.period_ns;
            self.stats.record_overrun(missed);
        }
        self.deadline = Some(deadline);
    }

    /// Jitter and overruns so far.
    pub fn report(&self) -> JitterReport {
        self.stats.report()
    }

    /// The clock (e.g. to time something within the tick).
    pub fn clock(&mut self) -> &mut C {
        &mut self.clock
    }
}

/// Paces a program in real time on a [`MonotonicClock`].
pub struct WallClockDriver<P: Program, C: MonotonicClock> {
    pacer: Pacer<C>,
    rt: RtStatus,
    inputs: P::Inputs,
    outputs: P::Outputs,
}

impl<P: Program, C: MonotonicClock> WallClockDriver<P, C> {
    /// A driver at the program's base period. Applies `rt` to the calling thread (the one that
    /// must call `run`) and prints each refused step once to stderr; it never fails for that.
    pub fn new(clock: C, rt: &RtOptions) -> Self {
        let status = enable_realtime(rt);
        for w in &status.warnings {
            eprintln!("{w}");
        }
        Self::with_status(clock, status)
    }

    /// A driver that does no real-time setup (tests, and callers that did it themselves).
    pub fn with_status(clock: C, rt: RtStatus) -> Self {
        Self {
            pacer: Pacer::new(clock, P::SCHEMA.base_period_us.max(1) * 1000),
            rt,
            inputs: P::Inputs::default(),
            outputs: P::Outputs::default(),
        }
    }

    /// What real-time setup the OS granted.
    pub fn realtime(&self) -> &RtStatus {
        &self.rt
    }

    /// Runs `ticks` ticks (the first at once), pacing one per period.
    pub fn run<L: Plant<P>>(
        &mut self,
        program: &mut P,
        plant: &mut L,
        ticks: u64,
        trace: Option<&mut TraceRecorder>,
    ) -> RunReport {
        self.run_while(program, plant, trace, |done| done < ticks)
    }

    /// Runs until `stop` is set (checked once per tick, e.g. from a signal handler thread).
    pub fn run_until<L: Plant<P>>(
        &mut self,
        program: &mut P,
        plant: &mut L,
        trace: Option<&mut TraceRecorder>,
        stop: &AtomicBool,
    ) -> RunReport {
        self.run_while(program, plant, trace, |_| !stop.load(Ordering::Relaxed))
    }

    fn run_while<L: Plant<P>>(
        &mut self,
        program: &mut P,
        plant: &mut L,
        mut trace: Option<&mut TraceRecorder>,
        mut keep_going: impl FnMut(u64) -> bool,
    ) -> RunReport {
        self.pacer.restart();
        let mut done = 0_u64;
        while keep_going(done) {
            self.pacer.wait();
            run_tick(program, plant, &mut self.inputs, &mut self.outputs, trace.as_deref_mut());
            done += 1;
            self.pacer.done();
        }
        RunReport { ticks: done, faults: program.faults() }
    }

    /// Jitter and overruns so far.
    pub fn report(&self) -> JitterReport {
        self.pacer.report()
    }

    /// The outputs of the last tick.
    pub fn outputs(&self) -> &P::Outputs {
        &self.outputs
    }
}
