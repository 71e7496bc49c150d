//! Streaming traces: recorders hand full slabs of rows to a writer thread, which passes them to a
//! [`TraceSink`] (MCAP, CSV, memory) while the run goes on.
//!
//! Guarantees: memory is bounded by [`SLABS_PER_RECORDER`] slabs per recorder, whatever the run's
//! length; the hot path (`TraceRecorder::row`) never allocates, never blocks and makes no system
//! call: once per slab it swaps its slab for an empty one from its pool (waiting only when the
//! writer is that far behind) and sends the full one over a channel. Encoding, compression and
//! file I/O happen on the writer thread. The sink sees tables in the order they joined and each
//! table's slabs in tick order, so the output is deterministic when the recorders of a stream
//! step on one thread (a match, `nbh run`). A sink error stops the writing (rows are then
//! discarded, the recorders never block) and is returned by [`TraceStream::finish`]; a stream
//! dropped without `finish` never finishes its sink (an [`AtomicFile`](crate::output::AtomicFile)
//! sink then removes its temporary file).

use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use super::error::TraceError;
use super::recorder::{RingRows, TraceRecorder, rings_for};
use super::schema::TraceLayout;
use super::sink::TraceSink;
use super::slab::{Slab, SlabIndex, SlabRows};

/// Base ticks per slab by default: 256 ticks (3 s at 12 ms) of the full KidSize robot are 0.7 MB
/// of rows, small enough to stay in the caches while the rows are written (slabs of 1,024 ticks
/// cost the robot thread 2 points more) and few enough hand-offs per second; the MCAP sink
/// gathers four slabs per chunk (`CHUNK_TICKS`), which compresses better.
pub const DEFAULT_SLAB_TICKS: u64 = 256;

/// Slabs a stream recorder owns: one being filled, the others on their way to the sink or back.
pub const SLABS_PER_RECORDER: usize = 3;

enum Job {
    /// A recorder joined: its layout, where to return its slabs, and who waits until the sink
    /// has the table.
    Table { layout: Arc<TraceLayout>, back: Sender<Slab>, added: Sender<()> },
    /// A slab of table `table`, to write and return.
    Rows { table: usize, rows: Slab },
    /// Finish the sink and end the thread.
    Finish,
    /// End the thread without finishing the sink (the stream was dropped).
    Abandon,
}

/// A recorder's end of the stream (kept in the recorder).
#[derive(Debug)]
pub(super) struct StreamLink {
    table: usize,
    slab_ticks: u64,
    jobs: Sender<Job>,
    spares: Receiver<Slab>,
    /// Set once the writer thread is gone: slabs are then cleared and counted as dropped.
    broken: bool,
    stream: usize,
}

impl std::fmt::Debug for Job {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Job::Table { .. } => "Table",
            Job::Rows { .. } => "Rows",
            Job::Finish => "Finish",
            Job::Abandon => "Abandon",
        })
    }
}

impl StreamLink {
    pub(super) fn slab_ticks(&self) -> u64 {
        self.slab_ticks
    }

    /// Sends the rows in `slab` to the writer and leaves an empty slab in its place; false (and
    /// `slab` unchanged) if the writer has stopped, so the caller counts the rows as lost.
    pub(super) fn hand_off(&mut self, slab: &mut Slab) -> bool {
        if self.broken {
            return false;
        }
        let Ok(spare) = self.spares.recv() else {
            self.broken = true;
            return false;
        };
        let full = std::mem::replace(slab, spare);
        match self.jobs.send(Job::Rows { table: self.table, rows: full }) {
            Ok(()) => true,
            Err(mpsc::SendError(job)) => {
                self.broken = true;
                // Put the rows back, so the caller counts them.
                if let Job::Rows { rows, .. } = job {
                    *slab = rows;
                }
                false
            }
        }
    }
}

/// Where the recorders of one stream send their slabs: a writer thread around a sink `S`.
pub struct TraceStream<S> {
    tap: TraceTap,
    thread: Option<JoinHandle<Result<S, TraceError>>>,
}

/// Makes recorders for a [`TraceStream`] without naming its sink's type (e.g. in a match's
/// options); cheap to clone.
#[derive(Clone, Debug)]
pub struct TraceTap {
    jobs: Sender<Job>,
    /// Number of tables so far; locked while a table joins so ids follow the order of the jobs.
    tables: Arc<Mutex<usize>>,
    slab_ticks: u64,
    id: usize,
}

/// Tells streams apart, so `finish` can refuse a recorder of another stream.
static NEXT_STREAM: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

impl<S: TraceSink + Send + 'static> TraceStream<S> {
    /// Starts the writer thread around `sink`, with slabs of [`DEFAULT_SLAB_TICKS`].
    pub fn new(sink: S) -> Result<Self, TraceError> {
        Self::with_slab_ticks(sink, DEFAULT_SLAB_TICKS)
    }

    /// Starts the writer thread around `sink`, with slabs of `slab_ticks` base ticks (≥ 1).
    pub fn with_slab_ticks(sink: S, slab_ticks: u64) -> Result<Self, TraceError> {
        let (jobs, queue) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("nbh-trace-writer".into())
            .spawn(move || write_slabs(sink, &queue))
            .map_err(|e| {
                TraceError::new("", format!("cannot start the trace writer thread: {e}"), "check the system's limits")
            })?;
        let id = NEXT_STREAM.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tap = TraceTap { jobs, tables: Arc::new(Mutex::new(0)), slab_ticks: slab_ticks.max(1), id };
        Ok(Self { tap, thread: Some(thread) })
    }
}

impl TraceTap {
    /// A recorder whose rows go to this stream's sink, as its next table (see the module docs).
    /// It allocates its [`SLABS_PER_RECORDER`] slabs here, and returns once the writer has passed
    /// the table to the sink (`add_table`), so a sink that shows its tables (the live monitor)
    /// shows this one from then on. Fails if the layout is malformed or the writer has stopped.
    pub fn recorder(&self, layout: TraceLayout) -> Result<TraceRecorder, TraceError> {
        layout.validate()?;
        let layout = Arc::new(layout);
        let (back, spares) = mpsc::channel();
        for _ in 1..SLABS_PER_RECORDER {
            // Cannot fail: `spares` is alive.
            let _ = back.send(Slab::for_layout(&layout, self.slab_ticks));
        }
        let mut tables = self.tables.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let (added, joined) = mpsc::channel();
        self.jobs.send(Job::Table { layout: Arc::clone(&layout), back, added }).map_err(|_| {
            TraceError::new("", "the trace writer has stopped", "see the error that `TraceStream::finish` returns")
        })?;
        let table = *tables;
        *tables += 1;
        drop(tables);
        // The sink has the table when this returns (a monitor shows its layers from then on). A
        // writer that stopped meanwhile answers nothing: its error comes from `finish`.
        let _ = joined.recv();
        let link = StreamLink {
            table,
            slab_ticks: self.slab_ticks,
            jobs: self.jobs.clone(),
            spares,
            broken: false,
            stream: self.id,
        };
        let slab = Slab::for_layout(&layout, self.slab_ticks);
        Ok(TraceRecorder::streaming(layout, slab, link))
    }

    /// Base ticks per slab.
    pub fn slab_ticks(&self) -> u64 {
        self.slab_ticks
    }
}

impl<S> TraceStream<S> {
    /// A recorder whose rows go to this stream's sink, as its next table (see [`TraceTap::recorder`]).
    pub fn recorder(&self, layout: TraceLayout) -> Result<TraceRecorder, TraceError> {
        self.tap.recorder(layout)
    }

    /// A handle that makes recorders for this stream.
    pub fn tap(&self) -> TraceTap {
        self.tap.clone()
    }

    /// Hands each recorder's last rows to the sink, finishes it and returns it (to commit its
    /// file, take its bytes, ...). Every recorder of this stream whose rows should be kept must be
    /// passed here; one that is not loses the rows of its last slab. Fails with the sink's first
    /// error, or if a recorder belongs to another stream (or to none).
    pub fn finish(mut self, recorders: impl IntoIterator<Item = TraceRecorder>) -> Result<S, TraceError> {
        let mut foreign = false;
        for mut recorder in recorders {
            match recorder.end_stream() {
                Some(link) if link.stream == self.tap.id => {}
                _ => foreign = true,
            }
        }
        let _ = self.tap.jobs.send(Job::Finish);
        let result = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            _ => Err(TraceError::new("", "the trace writer thread panicked", "report this as an nbh bug")),
        };
        if foreign {
            return Err(TraceError::new(
                "",
                "a recorder passed to `TraceStream::finish` does not belong to this stream",
                "pass the recorders made by this stream's `recorder`",
            ));
        }
        result
    }
}

impl<S> Drop for TraceStream<S> {
    fn drop(&mut self) {
        if let Some(thread) = self.thread.take() {
            // The thread ends on this job and drops the unfinished sink (an `AtomicFile` removes
            // its temporary file); waiting for it makes that happen before the process exits.
            let _ = self.tap.jobs.send(Job::Abandon);
            let _ = thread.join();
        }
    }
}

/// The writer thread: passes tables and slabs to the sink until told to finish.
fn write_slabs<S: TraceSink>(mut sink: S, queue: &Receiver<Job>) -> Result<S, TraceError> {
    let mut tables: Vec<(Arc<TraceLayout>, Sender<Slab>)> = Vec::new();
    // Where each layer's rows are in the slab being written (reused).
    let mut index = SlabIndex::default();
    let mut error = None;
    loop {
        // Every sender gone (stream and recorders dropped) ends the thread like `Abandon`.
        let Ok(job) = queue.recv() else { return Err(abandoned()) };
        match job {
            Job::Table { layout, back, added } => {
                if error.is_none() {
                    let empty = rings_for(&layout, 0);
                    error = sink.add_table(&RingRows { layout: &layout, rings: &empty }).err();
                }
                tables.push((layout, back));
                // The recorder may be gone already.
                let _ = added.send(());
            }
            Job::Rows { table, mut rows } => {
                let Some((layout, back)) = tables.get(table) else { continue };
                if error.is_none() {
                    index.build(layout, &rows);
                    error = sink.write_rows(table, &SlabRows { layout, slab: &rows, index: &index }).err();
                }
                rows.clear();
                // The recorder may be gone already: then the slab is freed here.
                let _ = back.send(rows);
            }
            Job::Finish => break,
            Job::Abandon => return Err(abandoned()),
        }
    }
    match error {
        None => sink.finish().map(|()| sink),
        Some(e) => Err(e),
    }
}

fn abandoned() -> TraceError {
    TraceError::new("", "the trace stream was dropped before `finish`", "call `TraceStream::finish`")
}
