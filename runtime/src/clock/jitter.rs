//! Period jitter statistics of the wall-clock driver.
//!
//! Guarantees: all memory is allocated in [`JitterStats::new`]; recording a tick is O(1) and never
//! allocates. Percentiles are exact to 1 µs up to [`JitterStats::RANGE_US`]; beyond it samples fall
//! into one overflow bucket and a percentile that lands there reports the exact maximum.

use std::fmt;

/// Wake-up latency histogram (1 µs buckets) plus overrun counts.
///
/// The latency of a tick is how late it started against its absolute deadline: the error of
/// that period boundary, the figure cyclictest reports.
#[derive(Clone, Debug)]
pub struct JitterStats {
    buckets: Box<[u32]>,
    samples: u64,
    max_ns: u64,
    sum_ns: u128,
    overruns: u64,
    skipped_periods: u64,
    max_exec_ns: u64,
}

impl Default for JitterStats {
    fn default() -> Self {
        Self::new()
    }
}

impl JitterStats {
    /// Latencies up to this many microseconds are kept exactly (100 ms: far above any sane
    /// period error).
    pub const RANGE_US: usize = 100_000;

    /// Empty statistics with the histogram preallocated.
    pub fn new() -> Self {
        Self {
            buckets: vec![0; Self::RANGE_US + 1].into_boxed_slice(),
            samples: 0,
            max_ns: 0,
            sum_ns: 0,
            overruns: 0,
            skipped_periods: 0,
            max_exec_ns: 0,
        }
    }

    /// Records how late (ns) one tick started against its deadline.
    #[inline]
    pub fn record_latency(&mut self, late_ns: u64) {
        let us = (late_ns / 1000).min(Self::RANGE_US as u64) as usize;
        self.buckets[us] = self.buckets[us].saturating_add(1);
        self.samples += 1;
        self.sum_ns += late_ns as u128;
        self.max_ns = self.max_ns.max(late_ns);
    }

    /// Records how long one tick's work took (ns).
    #[inline]
    pub fn record_exec(&mut self, exec_ns: u64) {
        self.max_exec_ns = self.max_exec_ns.max(exec_ns);
    }

    /// Records one overrun that made the driver skip `periods` whole periods.
    #[inline]
    pub fn record_overrun(&mut self, periods: u64) {
        self.overruns += 1;
        self.skipped_periods += periods;
    }

    /// The latency at quantile `q` in (0, 1], in µs (lower bucket edge; 0 with no samples).
    pub fn quantile_us(&self, q: f64) -> u64 {
        if self.samples == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.samples as f64).ceil() as u64).max(1);
        let mut seen = 0_u64;
        for (us, &n) in self.buckets.iter().enumerate() {
            seen += n as u64;
            if seen >= rank {
                return if us == Self::RANGE_US { self.max_ns / 1000 } else { us as u64 };
            }
        }
        self.max_ns / 1000
    }

    /// A summary of everything recorded.
    pub fn report(&self) -> JitterReport {
        JitterReport {
            samples: self.samples,
            p50_us: self.quantile_us(0.50),
            p99_us: self.quantile_us(0.99),
            max_us: self.max_ns / 1000,
            mean_us: if self.samples == 0 { 0.0 } else { self.sum_ns as f64 / self.samples as f64 / 1000.0 },
            overruns: self.overruns,
            skipped_periods: self.skipped_periods,
            max_exec_us: self.max_exec_ns / 1000,
        }
    }
}

/// Jitter and overrun figures of a wall-clock run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JitterReport {
    /// Ticks measured.
    pub samples: u64,
    /// Median lateness of a tick's start against its deadline, µs.
    pub p50_us: u64,
    /// 99th percentile of that lateness, µs.
    pub p99_us: u64,
    /// Worst lateness, µs.
    pub max_us: u64,
    /// Mean lateness, µs.
    pub mean_us: f64,
    /// Ticks whose work ran past the next deadline.
    pub overruns: u64,
    /// Whole periods skipped because of those overruns.
    pub skipped_periods: u64,
    /// Longest tick work, µs.
    pub max_exec_us: u64,
}

impl fmt::Display for JitterReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "period jitter over {} ticks: p50 {} µs, p99 {} µs, max {} µs (mean {:.1} µs); \
             {} overruns, {} periods skipped; longest tick {} µs",
            self.samples,
            self.p50_us,
            self.p99_us,
            self.max_us,
            self.mean_us,
            self.overruns,
            self.skipped_periods,
            self.max_exec_us
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_from_histogram() {
        let mut s = JitterStats::new();
        for us in 1..=100_u64 {
            s.record_latency(us * 1000 + 500);
        }
        let r = s.report();
        assert_eq!(r.samples, 100);
        assert_eq!(r.p50_us, 50);
        assert_eq!(r.p99_us, 99);
        assert_eq!(r.max_us, 100);
        assert!((r.mean_us - 51.0).abs() < 1e-9);
    }

    #[test]
    fn overflow_reports_exact_max() {
        let mut s = JitterStats::new();
        s.record_latency(5_000);
        s.record_latency(250_000_000);
        assert_eq!(s.quantile_us(1.0), 250_000);
        assert_eq!(s.quantile_us(0.5), 5);
    }

    #[test]
    fn empty_and_overruns() {
        let mut s = JitterStats::new();
        assert_eq!(s.report().p99_us, 0);
        s.record_overrun(2);
        s.record_overrun(1);
        s.record_exec(30_000);
        let r = s.report();
        assert_eq!((r.overruns, r.skipped_periods, r.max_exec_us), (2, 3, 30));
        assert!(r.to_string().contains("2 overruns, 3 periods skipped"));
    }
}
