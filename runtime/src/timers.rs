//! Timers over logical time (semantics §7): time since a behavior became active, time since a
//! condition became true, and hysteresis.
//!
//! Guarantees: time counts whole layer steps, so a timer reads exactly `n · dt` (one product, no
//! accumulated rounding) after `n` further steps; no allocation, no panics. Each `update` is called
//! once per step of the owning layer with that layer's period `dt` in seconds.

/// Seconds since a behavior's activation became > 0 (0 while inactive).
///
/// The step on which α first is > 0 reads 0, the next one `dt`, and so on.
#[derive(Clone, Copy, Debug, Default)]
pub struct ActiveTimer {
    run: StepRun,
}

impl ActiveTimer {
    /// A timer of an inactive behavior.
    pub const fn new() -> Self {
        Self { run: StepRun::new() }
    }

    /// Advances one layer step with this step's activation; returns the seconds active.
    #[inline]
    pub fn update(&mut self, alpha: f64, dt: f64) -> f64 {
        self.run.update(alpha > 0.0, dt)
    }

    /// The value returned by the last `update` (0 before the first).
    #[inline]
    pub fn seconds(&self, dt: f64) -> f64 {
        self.run.seconds(dt)
    }
}

/// `since(cond)`: seconds the condition has been continuously true, 0 while it is false.
///
/// The step on which the condition first holds reads 0, the next one `dt`, and so on.
#[derive(Clone, Copy, Debug, Default)]
pub struct SinceTimer {
    run: StepRun,
}

impl SinceTimer {
    /// A timer whose condition has not held yet.
    pub const fn new() -> Self {
        Self { run: StepRun::new() }
    }

    /// Advances one layer step with this step's condition; returns the seconds it has held.
    #[inline]
    pub fn update(&mut self, cond: bool, dt: f64) -> f64 {
        self.run.update(cond, dt)
    }

    /// The value returned by the last `update` (0 before the first).
    #[inline]
    pub fn seconds(&self, dt: f64) -> f64 {
        self.run.seconds(dt)
    }
}

/// Counts consecutive steps on which a condition held.
#[derive(Clone, Copy, Debug, Default)]
struct StepRun {
    steps: u64,
}

impl StepRun {
    const fn new() -> Self {
        Self { steps: 0 }
    }

    #[inline]
    fn update(&mut self, holds: bool, dt: f64) -> f64 {
        self.steps = if holds { self.steps.saturating_add(1) } else { 0 };
        self.seconds(dt)
    }

    #[inline]
    fn seconds(&self, dt: f64) -> f64 {
        // The first step that holds has lasted 0 s: it is the moment of the change.
        self.steps.saturating_sub(1) as f64 * dt
    }
}

/// A Schmitt trigger: true above `hi`, false below `lo`, else the previous state (initially
/// false). A NaN input holds the state.
#[derive(Clone, Copy, Debug, Default)]
pub struct Hysteresis {
    state: bool,
}

impl Hysteresis {
    /// A trigger in the false state.
    pub const fn new() -> Self {
        Self { state: false }
    }

    /// Feeds one value; returns the new state.
    #[inline]
    pub fn update(&mut self, x: f64, lo: f64, hi: f64) -> bool {
        if x > hi {
            self.state = true;
        } else if x < lo {
            self.state = false;
        }
        self.state
    }

    /// The current state.
    #[inline]
    pub fn state(&self) -> bool {
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.024;

    #[test]
    fn active_timer_counts_whole_steps() {
        let mut t = ActiveTimer::new();
        assert_eq!(t.update(0.0, DT), 0.0);
        assert_eq!(t.update(0.2, DT), 0.0);
        assert_eq!(t.update(1.0, DT), DT);
        assert_eq!(t.update(0.5, DT), 2.0 * DT);
        assert_eq!(t.seconds(DT), 2.0 * DT);
        assert_eq!(t.update(0.0, DT), 0.0);
        assert_eq!(t.update(0.3, DT), 0.0);
    }

    #[test]
    fn timer_is_exact_logical_time_after_many_steps() {
        let mut t = SinceTimer::new();
        let mut v = 0.0;
        for _ in 0..=10_000 {
            v = t.update(true, 0.012);
        }
        // 10_000 steps after the first: exactly 10_000 · 0.012 as one product, no drift.
        assert_eq!(v, 10_000.0 * 0.012);
        let mut accumulated = 0.0;
        for _ in 0..10_000 {
            accumulated += 0.012;
        }
        assert_ne!(accumulated, v, "summing would drift; the timer must not");
    }

    #[test]
    fn since_timer_resets_on_false() {
        let mut t = SinceTimer::new();
        assert_eq!(t.update(true, DT), 0.0);
        assert_eq!(t.update(true, DT), DT);
        assert_eq!(t.update(false, DT), 0.0);
        assert_eq!(t.update(true, DT), 0.0);
    }

    #[test]
    fn hysteresis_switches_at_bounds_and_holds_between() {
        let mut h = Hysteresis::new();
        assert!(!h.update(0.5, 0.3, 0.7));
        assert!(h.update(0.71, 0.3, 0.7));
        assert!(h.update(0.5, 0.3, 0.7));
        assert!(h.update(0.7, 0.3, 0.7), "at hi exactly: held");
        assert!(h.update(0.3, 0.3, 0.7), "at lo exactly: held");
        assert!(h.update(f64::NAN, 0.3, 0.7), "NaN holds");
        assert!(!h.update(0.29, 0.3, 0.7));
        assert!(!h.update(0.5, 0.3, 0.7));
        assert!(!h.state());
    }
}
