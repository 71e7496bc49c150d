//! Monotonic time sources for the wall-clock driver: the system's, and a fake one for tests.
//!
//! Guarantees: `now_ns` never goes backwards; `sleep_until_ns` returns at or after the deadline
//! (the system clock retries after signals), never before.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::cell::Cell;
use std::rc::Rc;

/// A monotonic clock that can sleep to absolute deadlines.
pub trait MonotonicClock {
    /// Nanoseconds since an arbitrary fixed origin.
    fn now_ns(&mut self) -> u64;
    /// Sleeps until `now_ns() >= deadline_ns` (returns at once if that is already so).
    fn sleep_until_ns(&mut self, deadline_ns: u64);
}

/// `CLOCK_MONOTONIC` with `clock_nanosleep(TIMER_ABSTIME)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct SystemClock;

impl MonotonicClock for SystemClock {
    fn now_ns(&mut self) -> u64 {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        (ts.tv_sec as u64).saturating_mul(1_000_000_000).saturating_add(ts.tv_nsec as u64)
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        let ts = libc::timespec {
            tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
            tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
        };
        loop {
            // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
            // TIMER_ABSTIME. An absolute sleep can simply be repeated after a signal.
            let rc =
                unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
            if rc != libc::EINTR {
                break;
            }
        }
    }
}

/// A clock for tests: time moves only when it sleeps (to the deadline plus a fixed wake-up
/// latency) or when the test advances it through a [`FakeClock::handle`], e.g. to simulate a slow
/// tick.
#[derive(Clone, Debug, Default)]
pub struct FakeClock {
    now: Rc<Cell<u64>>,
    wake_latency_ns: u64,
}

impl FakeClock {
    /// A clock at `start_ns` that wakes `wake_latency_ns` after each deadline.
    pub fn new(start_ns: u64, wake_latency_ns: u64) -> Self {
        Self { now: Rc::new(Cell::new(start_ns)), wake_latency_ns }
    }

    /// A shared handle on the current time, to advance it from a plant or program under test.
    pub fn handle(&self) -> Rc<Cell<u64>> {
        Rc::clone(&self.now)
    }
}

impl MonotonicClock for FakeClock {
    fn now_ns(&mut self) -> u64 {
        self.now.get()
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        let now = self.now.get();
        if deadline_ns > now {
            self.now.set(deadline_ns + self.wake_latency_ns);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn system_clock_sleeps_to_absolute_deadline() {
        let mut c = SystemClock;
        let start = c.now_ns();
        c.sleep_until_ns(start + 2_000_000);
        assert!(c.now_ns() >= start + 2_000_000);
        let before = c.now_ns();
        c.sleep_until_ns(before.saturating_sub(1_000_000));
        assert!(c.now_ns() >= before, "a past deadline returns at once, time stays monotonic");
    }

    #[test]
    fn fake_clock_moves_only_on_sleep_and_handle() {
        let mut c = FakeClock::new(100, 7);
        assert_eq!(c.now_ns(), 100);
        c.sleep_until_ns(50);
        assert_eq!(c.now_ns(), 100, "past deadline: no time passes");
        c.sleep_until_ns(1000);
        assert_eq!(c.now_ns(), 1007);
        c.handle().set(5000);
        assert_eq!(c.now_ns(), 5000);
    }
}
