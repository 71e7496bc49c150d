//! A streamed trace's memory does not grow with the run: a counting global allocator records the
//! peak heap while the demo program streams 1,000,000 ticks (3.3 hours of logical time) to an
//! MCAP file, and the peak stays under a fixed bound, the same as for a run ten times shorter;
//! buffering the whole run, as traces did before, exceeds the bound at a tenth of the length.
//!
//! One test in its own binary: the allocator counts every thread of the process.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::output::AtomicFile;
use nbh_runtime::trace::{McapOptions, McapSink, TraceLayout, TraceRecorder, TraceStream};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Heap growth above the baseline while `f` runs (its peak, in bytes).
fn peak_heap(f: impl FnOnce()) -> usize {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    f();
    PEAK.load(Ordering::Relaxed) - base
}

/// The bound: 8 MiB, for the recorder's 3 slabs (70 kB), the zstd compressor and the MCAP
/// writer's indexes. A whole-run buffer of the demo takes 92 bytes per tick: 92 MB for this run.
const BOUND: usize = 8 << 20;

fn stream_to_file(ticks: u64, path: &std::path::Path) -> u64 {
    let file = AtomicFile::create(path).unwrap();
    let stream = TraceStream::new(McapSink::new(file, "demo", McapOptions::default()).unwrap()).unwrap();
    let mut rec = stream.recorder(TraceLayout::from_schema(&DEMO_SCHEMA)).unwrap();
    let mut plant = DemoPlant::new();
    VirtualClock::new().run(&mut DemoProgram::new(), &mut plant, ticks, Some(&mut rec));
    stream.finish([rec]).unwrap().into_inner().commit().unwrap();
    std::fs::metadata(path).unwrap().len()
}

#[test]
fn streaming_a_long_run_keeps_the_heap_bounded() {
    let dir = std::env::temp_dir().join(format!("nbh-trace-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("long.mcap");

    let mut short_size = 0;
    let short = peak_heap(|| short_size = stream_to_file(100_000, &path));
    let mut long_size = 0;
    let long = peak_heap(|| long_size = stream_to_file(1_000_000, &path));
    println!("peak heap: {short} B for 100,000 ticks ({short_size} B of MCAP), {long} B for 1,000,000 ({long_size} B)");
    assert!(long_size > 5 * short_size, "the long run wrote its rows ({long_size} B vs {short_size} B)");
    assert!(long < BOUND, "streaming 1,000,000 ticks peaked at {long} B of heap, over {BOUND}");
    // The only part that grows is the MCAP summary's chunk index (written at the end, as the
    // format wants): well under 1 KiB per 256-tick chunk.
    let chunks = (1_000_000 - 100_000) / 256;
    assert!(long < short + chunks * 1024, "peak grew by more than the chunk index: {short} B → {long} B");
    let trace = nbh_runtime::trace::read_trace(&path).unwrap();
    assert_eq!(trace.layers[0].ticks.len(), 1_000_000);
    assert_eq!(trace.layers[1].ticks.len(), 500_000);

    // The old way, one buffer for the whole run, exceeds the bound already at 100,000 ticks.
    let whole = peak_heap(|| {
        let rec = TraceRecorder::new(&DEMO_SCHEMA, 100_000).unwrap();
        assert!(rec.is_empty());
    });
    println!("a whole-run buffer of 100,000 ticks: {whole} B");
    assert!(whole > BOUND, "a 100,000-tick whole-run buffer takes {whole} B");
    std::fs::remove_dir_all(&dir).unwrap();
}
