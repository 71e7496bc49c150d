//! Logical time and the drivers that advance it.
//!
//! Guarantees: a [`Tick`] is the only time a program sees: tick index × base period, exact in
//! integers. [`VirtualClock`] steps as fast as possible (simulation, tests: deterministic);
//! [`WallClockDriver`] paces ticks against a [`MonotonicClock`] (the real one, or [`FakeClock`] in
//! tests) with absolute deadlines, skips whole periods on overrun and reports jitter.

mod jitter;
mod realtime;
mod source;
mod wall;

pub use jitter::{JitterReport, JitterStats};
pub use realtime::{RtOptions, RtStatus, enable_realtime};
pub use source::{FakeClock, MonotonicClock, SystemClock};
pub use wall::{Pacer, WallClockDriver};

use crate::program::{Plant, Program, run_tick};
use crate::trace::TraceRecorder;

/// One base tick: its index from 0 and the program's base period.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Tick {
    /// Base ticks before this one.
    pub index: u64,
    /// The base period Δt0 in microseconds.
    pub base_period_us: u64,
}

impl Tick {
    /// Tick `index` of a program with base period `base_period_us`.
    pub const fn new(index: u64, base_period_us: u64) -> Self {
        Self { index, base_period_us }
    }

    /// Logical time of the tick's start in microseconds (exact).
    pub const fn micros(&self) -> u64 {
        self.index.saturating_mul(self.base_period_us)
    }

    /// Logical time in nanoseconds (exact), e.g. an MCAP log time.
    pub const fn nanos(&self) -> u64 {
        self.micros().saturating_mul(1000)
    }

    /// Logical time in seconds.
    pub fn seconds(&self) -> f64 {
        self.micros() as f64 / 1e6
    }

    /// Whether a layer of `period_ticks` base periods is due at this tick (`n mod m == 0`).
    pub const fn is_due(&self, period_ticks: u32) -> bool {
        period_ticks != 0 && self.index.is_multiple_of(period_ticks as u64)
    }
}

/// What a run did: the ticks stepped and the faults the program counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunReport {
    /// Ticks stepped by this run.
    pub ticks: u64,
    /// The program's fault count after the run (non-finite actuator values held back).
    pub faults: u64,
}

/// Steps a program as fast as possible: logical time only, no sleeping. Owns the input and output
/// buffers so no tick allocates.
pub struct VirtualClock<P: Program> {
    inputs: P::Inputs,
    outputs: P::Outputs,
}

impl<P: Program> Default for VirtualClock<P> {
    fn default() -> Self {
        Self::new()
    }
}

impl<P: Program> VirtualClock<P> {
    /// A driver with default (zero) inputs and outputs.
    pub fn new() -> Self {
        Self { inputs: P::Inputs::default(), outputs: P::Outputs::default() }
    }

    /// Runs `ticks` ticks of `program` against `plant`, recording into `trace` if given.
    pub fn run<L: Plant<P>>(
        &mut self,
        program: &mut P,
        plant: &mut L,
        ticks: u64,
        mut trace: Option<&mut TraceRecorder>,
    ) -> RunReport {
        for _ in 0..ticks {
            run_tick(program, plant, &mut self.inputs, &mut self.outputs, trace.as_deref_mut());
        }
        RunReport { ticks, faults: program.faults() }
    }

    /// The outputs of the last tick.
    pub fn outputs(&self) -> &P::Outputs {
        &self.outputs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_time_is_exact_and_due_follows_modulo() {
        let t = Tick::new(5, 12_000);
        assert_eq!(t.micros(), 60_000);
        assert_eq!(t.nanos(), 60_000_000);
        assert_eq!(t.seconds(), 0.06);
        assert!(Tick::new(4, 12_000).is_due(4));
        assert!(Tick::new(4, 12_000).is_due(2));
        assert!(!Tick::new(6, 12_000).is_due(4));
        assert!(Tick::new(0, 12_000).is_due(4));
        assert!(!t.is_due(0));
    }
}
