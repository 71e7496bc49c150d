//! An update allocates nothing: a counting global allocator around predict and update with every
//! landmark of a map seen, some seen twice, and a misread one. Only the test's own thread is
//! counted (the harness's threads allocate when they like).
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use nbh_localize::{GoalColour, Landmark, Localizer, Map, Observation, Params, PostSide};
use nbh_runtime::{Pose2, Vec2};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn updates_allocate_nothing() {
    let posts = [
        (Landmark::Post(GoalColour::Yellow, PostSide::Left), Vec2::new(-4.5, 1.35)),
        (Landmark::Post(GoalColour::Yellow, PostSide::Right), Vec2::new(-4.5, -1.35)),
        (Landmark::Post(GoalColour::Blue, PostSide::Left), Vec2::new(4.5, -1.35)),
        (Landmark::Post(GoalColour::Blue, PostSide::Right), Vec2::new(4.5, 1.35)),
        (Landmark::CentreMark, Vec2::zeros()),
    ];
    let map = Map::new(&posts).expect("map");
    let truth = Pose2::new(0.5, -0.3, 0.2);
    let mut seen: Vec<Observation> = posts
        .iter()
        .map(|&(landmark, at)| {
            let d = at - truth.position();
            Observation { landmark, distance: d.norm(), bearing: d.y.atan2(d.x) - truth.theta, conf: 0.8 }
        })
        .collect();
    seen.push(Observation { distance: 3.0, ..seen[0] });
    seen.push(Observation { landmark: Landmark::GoalCentre(GoalColour::Blue), ..seen[1] });
    let mut l = Localizer::new(Params::default());
    COUNTING.with(|c| c.set(true));
    for k in 0..100 {
        l.predict(Pose2::new(0.0, 0.0, 0.0), 0.024);
        l.update(&map, &seen[..seen.len() - k % 6]);
        if k == 50 {
            l.fell();
        }
    }
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0);
    assert!(l.estimate().is_some());
}
