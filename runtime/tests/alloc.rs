//! Zero heap allocation per tick in everything generated code calls per step, and in the
//! recorder and the virtual driver, counted by a global allocator.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nbh_runtime::aggregate::{All, Any, First, Last, Max, Mean, Min, Sum};
use nbh_runtime::arbitration::{Blend, Discrete, clamp_activation, inhibit};
use nbh_runtime::clock::{JitterStats, VirtualClock};
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::guard::{FaultCounter, guard_finite};
use nbh_runtime::prev::PrevRing;
use nbh_runtime::timers::{ActiveTimer, Hysteresis, SinceTimer};
use nbh_runtime::trace::TraceRecorder;
use nbh_runtime::{Vec2, Vec3};

struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts (in a thread-local without destructor).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as ours.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

#[test]
fn primitives_do_not_allocate() {
    let mut mean = Mean::<Vec3>::new(Vec3::zeros());
    let mut mean_i = Mean::<i64>::new(0.0);
    let mut sum = Sum::<f64>::new(0.0);
    let (mut min, mut max) = (Min::<f64>::new(0.0), Max::<i64>::new(0));
    let (mut first, mut last) = (First::new(Vec2::zeros()), Last::new(0_i64));
    let (mut any, mut all) = (Any::new(false), All::new(true));
    let (mut active, mut since, mut hyst) = (ActiveTimer::new(), SinceTimer::new(), Hysteresis::new());
    let mut ring = PrevRing::<Vec3, 4>::new(Vec3::zeros());
    let mut faults = FaultCounter::new();
    let mut acc = 0.0;
    let n = allocations(|| {
        for i in 0..1_000 {
            let x = i as f64 * 0.001;
            let a = clamp_activation(x);
            let b = inhibit(a, &[0.2, x]);
            let prev = ring.get(1);
            let next = prev + Vec3::blend_term(prev, 0.4, b, Vec3::new(x, 1.0, -x));
            let next = guard_finite(prev, next, &mut faults);
            ring.push(next);
            let mut d = Discrete::new();
            d.offer(a, 1_u8);
            d.offer(b, 2_u8);
            acc += d.resolve_default(0) as f64 + ring.get(4).x;
            mean.push(next);
            mean_i.push(i);
            sum.push(x);
            min.push(x);
            max.push(i);
            first.push(Vec2::new(x, x));
            last.push(i);
            any.push(i % 7 == 0);
            all.push(i % 2 == 0);
            acc += active.update(a, 0.012) + since.update(hyst.update(x, 0.3, 0.6), 0.012);
            if i % 4 == 3 {
                acc += mean.take().x + mean_i.take() + sum.take() + min.take() + max.take() as f64;
                acc += first.take().y + last.take() as f64 + any.take() as u8 as f64 + all.take() as u8 as f64;
            }
        }
    });
    assert_eq!(n, 0);
    assert!(acc.is_finite());
}

#[test]
fn ticks_with_trace_on_do_not_allocate() {
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, 500).unwrap();
    let mut program = DemoProgram::new();
    let mut plant = DemoPlant::new();
    let mut driver = VirtualClock::new();
    let mut stats = JitterStats::new();
    // Far more ticks than the recorder holds, so the ring wraps and drops.
    let n = allocations(|| {
        driver.run(&mut program, &mut plant, 2_000, Some(&mut rec));
        driver.run(&mut program, &mut plant, 2_000, None);
        for i in 0..1_000 {
            stats.record_latency(i * 1_000);
        }
    });
    assert_eq!(n, 0);
    assert_eq!(rec.len(0), 500);
    assert_eq!(rec.dropped(0), 1_500);
    assert_eq!(stats.report().samples, 1_000);
}
