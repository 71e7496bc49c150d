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

/// Paces a program in real time on a [`MonotonicClock`].
pub struct WallClockDriver<P: Program, C: MonotonicClock> {
    clock: C,
    period_ns: u64,
    stats: JitterStats,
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
            clock,
            period_ns: P::SCHEMA.base_period_us.max(1) * 1000,
            stats: JitterStats::new(),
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
        let mut deadline = self.clock.now_ns();
        let mut done = 0_u64;
        while keep_going(done) {
            self.clock.sleep_until_ns(deadline);
            let woke = self.clock.now_ns();
            self.stats.record_latency(woke.saturating_sub(deadline));
            run_tick(program, plant, &mut self.inputs, &mut self.outputs, trace.as_deref_mut());
            done += 1;
            let finished = self.clock.now_ns();
            self.stats.record_exec(finished.saturating_sub(woke));
            deadline += self.period_ns;
            if finished > deadline {
                // Every deadline up to `finished` has passed: skip them all, keep the phase.
                let missed = (finished - deadline) / self.period_ns + 1;
                deadline += missed * self.period_ns;
                self.stats.record_overrun(missed);
            }
        }
        RunReport { ticks: done, faults: program.faults() }
    }

    /// Jitter and overruns so far.
    pub fn report(&self) -> JitterReport {
        self.stats.report()
    }

    /// The outputs of the last tick.
    pub fn outputs(&self) -> &P::Outputs {
        &self.outputs
    }
}
