//! Zero heap allocation per tick in generated code, shown by a counting global allocator: the
//! full KidSize robot (gait engines and attitude filter included) with the trace recorder on.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nbh_behaviors::kid_size::kid_size::{Inputs, Outputs, Robot, SCHEMA};
use nbh_runtime::program::Program;
use nbh_runtime::trace::TraceRecorder;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards every call to the system allocator unchanged; it only counts allocations in a
// thread-local without a destructor.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract, which we pass on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn no_allocation_per_tick() {
    let mut robot = Robot::new();
    let mut out = Outputs::default();
    let mut recorder = TraceRecorder::new(&SCHEMA, 512).expect("valid schema");
    let mut inputs = Inputs::default();
    inputs.ball.conf = 0.9;
    inputs.ball.pos = nbh_runtime::Vec2::new(1.0, 0.2);
    let before = allocations();
    for n in 0..2_000u64 {
        inputs.imu.accel.x = (n as f64 * 0.01).sin() * 0.05;
        robot.step(&inputs, &mut out, Some(&mut recorder));
    }
    let during = allocations() - before;
    assert_eq!(during, 0, "{during} allocations in 2,000 ticks");
    assert_eq!(robot.tick(), 2_000);
    assert!(recorder.len(0) > 0, "the recorder was written");
}
