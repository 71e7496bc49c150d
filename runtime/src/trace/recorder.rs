//! The trace buffer that generated code writes one row per layer step into.
//!
//! Guarantees: all memory is allocated when the recorder is made; [`TraceRecorder::row`] and
//! [`TraceFrame::row`] never allocate, never make a system call and are O(columns). Generated code
//! starts one [`TraceFrame`] per tick ([`TraceRecorder::frame`]) and takes each stepped layer's
//! row from it: the frame checks the slab's room once for the whole tick, where `row` checks it
//! for each row. A recorder works in one of two modes:
//!
//! - **ring** ([`TraceRecorder::new`]): each layer keeps a ring of `ceil(capacity_ticks /
//!   period_ticks)` rows (at least one); when it is full the oldest row is overwritten and counted
//!   in [`TraceRecorder::dropped`], so a long run keeps its newest `capacity_ticks` ticks;
//! - **stream** ([`TraceStream::recorder`](super::TraceStream::recorder)): one [`Slab`] holds the
//!   rows of `slab_ticks` base ticks (`[k·slab, (k+1)·slab)`), every layer's rows appended to one
//!   log in the order they are recorded, in frames of one tick; the first frame of a later slab
//!   (or one that finds the slab full) hands the whole slab to the stream's writer thread and
//!   takes an empty one back
//!   from a fixed pool, so memory stays bounded whatever the run's length and nothing is dropped
//!   (when the writer lags, the hand-off waits for a free slab). Reading a stream recorder's rows
//!   as a [`TraceTable`] scans its slab (O(rows)); the writer indexes each slab once instead.
//!
//! The caller writes every column of a row it starts: slots read NaN until first used, debug
//! builds reset every new row to NaN (so a column the program forgot shows up as missing), release
//! builds do not (the reset would triple the recorder's cost), so there a forgotten column shows
//! the slot's value from an earlier row.

use std::sync::Arc;

use super::error::TraceError;
use super::schema::{TraceLayout, TraceSchema};
use super::slab::Slab;
use super::stream::StreamLink;
use super::table::TraceTable;

/// One layer's ring of rows.
#[derive(Clone, Debug)]
pub(super) struct LayerRing {
    width: usize,
    capacity: usize,
    ticks: Vec<u64>,
    values: Vec<f64>,
    /// Rows held (≤ capacity).
    len: usize,
    /// Slot the next row goes to.
    next: usize,
    dropped: u64,
}

impl LayerRing {
    fn new(width: usize, capacity: usize) -> Self {
        Self {
            width,
            capacity,
            // Not 0: a zeroed allocation is mapped lazily and would take its page faults during
            // the first lap of ticks instead of here.
            ticks: vec![u64::MAX; capacity],
            values: vec![f64::NAN; capacity * width],
            len: 0,
            next: 0,
            dropped: 0,
        }
    }

    /// The physical slot of logical row `i` (0 = oldest held).
    fn slot(&self, i: usize) -> usize {
        // `i < len ≤ capacity` and `next < capacity`, so one subtraction replaces a `%` (a division
        // per row read, which the MCAP writer does for every row).
        let s = self.next + self.capacity - self.len + i;
        if s >= self.capacity { s - self.capacity } else { s }
    }

    /// Logical row `i`: its tick and values.
    fn row_at(&self, i: usize) -> (u64, &[f64]) {
        let slot = self.slot(i);
        (self.ticks[slot], &self.values[slot * self.width..(slot + 1) * self.width])
    }

    /// Forgets the rows and the dropped count, keeping the buffers.
    pub(super) fn clear(&mut self) {
        self.len = 0;
        self.next = 0;
        self.dropped = 0;
    }
}

/// Empty rings for every layer of `layout`, each holding `ticks` base ticks of rows.
pub(super) fn rings_for(layout: &TraceLayout, ticks: u64) -> Vec<LayerRing> {
    layout
        .layers
        .iter()
        .map(|l| LayerRing::new(l.columns.len(), ticks.div_ceil(u64::from(l.period_ticks)).max(1) as usize))
        .collect()
}

/// Rows held in a set of rings, seen as a [`TraceTable`] (a recorder, or a slab on its way to a
/// sink).
pub(super) struct RingRows<'a> {
    pub(super) layout: &'a TraceLayout,
    pub(super) rings: &'a [LayerRing],
}

impl TraceTable for RingRows<'_> {
    fn program(&self) -> &str {
        &self.layout.program
    }
    fn base_period_us(&self) -> u64 {
        self.layout.base_period_us
    }
    fn layer_count(&self) -> usize {
        self.rings.len()
    }
    fn layer_path(&self, layer: usize) -> &str {
        &self.layout.layers[layer].path
    }
    fn layer_period_ticks(&self, layer: usize) -> u32 {
        self.layout.layers[layer].period_ticks
    }
    fn column_count(&self, layer: usize) -> usize {
        self.rings[layer].width
    }
    fn column(&self, layer: usize, column: usize) -> (&str, super::ColumnKind) {
        let c = &self.layout.layers[layer].columns[column];
        (&c.name, c.kind)
    }
    fn row_count(&self, layer: usize) -> usize {
        self.rings[layer].len
    }
    fn row_at(&self, layer: usize, row: usize) -> (u64, &[f64]) {
        self.rings[layer].row_at(row)
    }
    fn dropped_rows(&self, layer: usize) -> u64 {
        self.rings[layer].dropped
    }
}

/// Records activations, targets and actuator values of every layer step.
#[derive(Debug)]
pub struct TraceRecorder {
    layout: Arc<TraceLayout>,
    store: Store,
}

/// Where a recorder keeps its rows.
#[derive(Debug)]
enum Store {
    /// A ring per layer (ring mode).
    Ring(Vec<LayerRing>),
    /// The current slab of a stream (stream mode).
    Stream(StreamRows),
}

/// A stream recorder's rows and its end of the stream.
#[derive(Debug)]
struct StreamRows {
    /// Columns of each layer.
    widths: Box<[usize]>,
    /// Columns of all layers: a frame's room.
    frame_width: usize,
    slab: Slab,
    /// The tick of the current frame (`u64::MAX`: none yet).
    frame_tick: u64,
    /// Rows the current frame still has room for.
    frame_left: usize,
    /// First base tick of the next slab.
    slab_end: u64,
    /// `None` once the recorder has ended its stream: later rows are dropped.
    link: Option<StreamLink>,
    /// Rows lost per layer (the writer had stopped, or the stream had ended).
    dropped: Vec<u64>,
}

impl StreamRows {
    /// Starts a frame at `tick`, in the next slab if it belongs there or does not fit.
    #[inline(always)]
    fn start_frame(&mut self, tick: u64) {
        if tick >= self.slab_end || !self.slab.fits_frame(self.widths.len(), self.frame_width) {
            self.next_slab(tick);
        }
        self.slab.start_frame(tick);
        self.frame_tick = tick;
        self.frame_left = self.widths.len();
    }

    /// A row of the current frame (a new frame if it is full: a layer recorded twice).
    #[inline(always)]
    fn frame_row(&mut self, layer: usize) -> &mut [f64] {
        let width = self.widths[layer];
        if self.frame_left == 0 {
            self.start_frame(self.frame_tick);
        }
        self.frame_left -= 1;
        let cols = self.slab.push(layer, width);
        // Resetting costs more than the rest of the row (measured: +60 % on the demo tick instead
        // of +5 %), and generated code writes every column; debug builds reset so tests see a
        // forgotten column as NaN.
        if cfg!(debug_assertions) {
            cols.fill(f64::NAN);
        }
        cols
    }

    /// A row at `tick`: of the current frame if it is that tick's, else of a new frame.
    #[inline(always)]
    fn row(&mut self, layer: usize, tick: u64) -> &mut [f64] {
        if tick != self.frame_tick {
            self.start_frame(tick);
        }
        self.frame_row(layer)
    }

    /// Hands the current slab to the stream (or, detached, drops its rows) and starts the one
    /// holding `tick`. Out of line: it runs once per slab, and keeping it out of `row` keeps
    /// `row` small enough to inline.
    #[cold]
    #[inline(never)]
    fn next_slab(&mut self, tick: u64) {
        self.hand_off();
        self.frame_left = 0;
        let slab = self.link.as_ref().map_or(u64::MAX, StreamLink::slab_ticks);
        self.slab_end = (tick / slab).saturating_add(1).saturating_mul(slab);
    }

    /// Sends the rows held to the writer, or counts them as dropped when it cannot take them.
    fn hand_off(&mut self) {
        if self.slab.rows() == 0 {
            return;
        }
        if let Some(link) = &mut self.link
            && link.hand_off(&mut self.slab)
        {
            return;
        }
        for layer in self.slab.layers() {
            self.dropped[layer] += 1;
        }
        self.slab.clear();
    }

    /// Rows of layer `layer` held.
    fn len(&self, layer: usize) -> usize {
        self.slab.layers().filter(|&l| l == layer).count()
    }
}

impl TraceRecorder {
    /// A ring recorder for `schema` holding the newest `capacity_ticks` base ticks of every layer.
    ///
    /// Fails only if the schema is malformed (see [`TraceSchema::validate`]).
    pub fn new(schema: &'static TraceSchema, capacity_ticks: u64) -> Result<Self, TraceError> {
        Self::with_layout(TraceLayout::from_schema(schema), capacity_ticks)
    }

    /// A ring recorder for layers named at run time (see [`TraceRecorder::new`]).
    pub fn with_layout(layout: TraceLayout, capacity_ticks: u64) -> Result<Self, TraceError> {
        layout.validate()?;
        let rings = rings_for(&layout, capacity_ticks);
        Ok(Self { layout: Arc::new(layout), store: Store::Ring(rings) })
    }

    /// A stream recorder: `slab` holds the rows until `link` takes them away.
    pub(super) fn streaming(layout: Arc<TraceLayout>, slab: Slab, link: StreamLink) -> Self {
        let widths: Box<[usize]> = layout.layers.iter().map(|l| l.columns.len()).collect();
        let frame_width = widths.iter().sum();
        let dropped = vec![0; layout.layers.len()];
        let rows = StreamRows {
            widths,
            frame_width,
            slab,
            frame_tick: u64::MAX,
            frame_left: 0,
            slab_end: 0,
            link: Some(link),
            dropped,
        };
        Self { layout, store: Store::Stream(rows) }
    }

    /// What this recorder records.
    pub fn layout(&self) -> &TraceLayout {
        &self.layout
    }

    /// Starts the row of layer `layer` (index into the schema's layers) for base tick `tick` and
    /// returns its columns in schema order; the caller writes every one (see the module docs).
    ///
    /// # Panics
    /// If `layer` is out of range: codegen passes only constant, valid indices.
    // Always inlined: generated code calls it once per layer step, and as a call (saving and
    // restoring registers) it cost as much again as the row itself (measured on the tick bench).
    #[inline(always)]
    pub fn row(&mut self, layer: usize, tick: u64) -> &mut [f64] {
        match &mut self.store {
            Store::Ring(rings) => ring_row(&mut rings[layer], tick),
            Store::Stream(stream) => stream.row(layer, tick),
        }
    }

    /// Starts the rows of base tick `tick`: each layer that steps at it takes its row with
    /// [`TraceFrame::row`]. The same rows as [`TraceRecorder::row`] with this tick, for less.
    #[inline(always)]
    pub fn frame(&mut self, tick: u64) -> TraceFrame<'_> {
        match &mut self.store {
            Store::Ring(rings) => TraceFrame { tick, store: FrameStore::Ring(rings) },
            Store::Stream(stream) => {
                stream.start_frame(tick);
                TraceFrame { tick, store: FrameStore::Stream(stream) }
            }
        }
    }

    /// Hands the rows not yet handed off to the stream (see
    /// [`TraceStream::finish`](super::TraceStream::finish)); the recorder is detached afterwards
    /// (its later rows are dropped).
    pub(super) fn end_stream(&mut self) -> Option<StreamLink> {
        let Store::Stream(stream) = &mut self.store else { return None };
        stream.hand_off();
        stream.slab_end = u64::MAX;
        stream.frame_left = 0;
        stream.link.take()
    }

    /// Forgets every row (and dropped count), keeping the buffers.
    pub fn clear(&mut self) {
        match &mut self.store {
            Store::Ring(rings) => rings.iter_mut().for_each(LayerRing::clear),
            Store::Stream(stream) => {
                stream.slab.clear();
                stream.frame_left = 0;
                stream.dropped.fill(0);
            }
        }
    }

    /// Rows layer `layer` holds (in stream mode: of the slab not yet handed off, counted by a
    /// scan of the slab).
    pub fn len(&self, layer: usize) -> usize {
        match &self.store {
            Store::Ring(rings) => rings[layer].len,
            Store::Stream(stream) => stream.len(layer),
        }
    }

    /// True if no layer holds a row.
    pub fn is_empty(&self) -> bool {
        match &self.store {
            Store::Ring(rings) => rings.iter().all(|l| l.len == 0),
            Store::Stream(stream) => stream.slab.rows() == 0,
        }
    }

    /// Rows of layer `layer` overwritten because its ring was full (ring mode), or lost because
    /// the stream's writer had stopped or the stream had ended (stream mode).
    pub fn dropped(&self, layer: usize) -> u64 {
        match &self.store {
            Store::Ring(rings) => rings[layer].dropped,
            Store::Stream(stream) => stream.dropped[layer],
        }
    }
}

/// The rows of one base tick being recorded ([`TraceRecorder::frame`]).
pub struct TraceFrame<'a> {
    tick: u64,
    store: FrameStore<'a>,
}

enum FrameStore<'a> {
    Ring(&'a mut [LayerRing]),
    Stream(&'a mut StreamRows),
}

impl TraceFrame<'_> {
    /// Starts the row of layer `layer` at the frame's tick and returns its columns in schema
    /// order; the caller writes every one (see the module docs).
    ///
    /// # Panics
    /// If `layer` is out of range: codegen passes only constant, valid indices.
    // Always inlined, as `TraceRecorder::row`.
    #[inline(always)]
    pub fn row(&mut self, layer: usize) -> &mut [f64] {
        match &mut self.store {
            FrameStore::Ring(rings) => ring_row(&mut rings[layer], self.tick),
            FrameStore::Stream(stream) => stream.frame_row(layer),
        }
    }
}

/// Starts a row of a ring (ring mode of [`TraceRecorder::row`]).
#[inline(always)]
fn ring_row(ring: &mut LayerRing, tick: u64) -> &mut [f64] {
    let slot = ring.next;
    // A compare instead of `%`: a division would cost more than the rest of the row.
    ring.next = if slot + 1 == ring.capacity { 0 } else { slot + 1 };
    if ring.len == ring.capacity {
        ring.dropped += 1;
    } else {
        ring.len += 1;
    }
    ring.ticks[slot] = tick;
    let cols = &mut ring.values[slot * ring.width..(slot + 1) * ring.width];
    // See `StreamRows::frame_row`.
    if cfg!(debug_assertions) {
        cols.fill(f64::NAN);
    }
    cols
}

impl TraceTable for TraceRecorder {
    fn program(&self) -> &str {
        &self.layout.program
    }
    fn base_period_us(&self) -> u64 {
        self.layout.base_period_us
    }
    fn layer_count(&self) -> usize {
        self.layout.layers.len()
    }
    fn layer_path(&self, layer: usize) -> &str {
        &self.layout.layers[layer].path
    }
    fn layer_period_ticks(&self, layer: usize) -> u32 {
        self.layout.layers[layer].period_ticks
    }
    fn column_count(&self, layer: usize) -> usize {
        self.layout.layers[layer].columns.len()
    }
    fn column(&self, layer: usize, column: usize) -> (&str, super::ColumnKind) {
        let c = &self.layout.layers[layer].columns[column];
        (&c.name, c.kind)
    }
    fn row_count(&self, layer: usize) -> usize {
        self.len(layer)
    }
    /// In stream mode, a scan of the slab (O(rows)).
    fn row_at(&self, layer: usize, row: usize) -> (u64, &[f64]) {
        match &self.store {
            Store::Ring(rings) => rings[layer].row_at(row),
            Store::Stream(stream) => stream.slab.find(&stream.widths, layer, row).expect("row index below `row_count`"),
        }
    }
    fn dropped_rows(&self, layer: usize) -> u64 {
        self.dropped(layer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::{Column, ColumnKind, LayerSchema};

    static SCHEMA: TraceSchema = TraceSchema {
        program: "unit",
        base_period_us: 12_000,
        layers: &[
            LayerSchema {
                path: "body/skills",
                period_ticks: 1,
                columns: &[
                    Column { name: "walk", kind: ColumnKind::Activation },
                    Column { name: "gait.x", kind: ColumnKind::Actuator },
                ],
            },
            LayerSchema {
                path: "body/soccer",
                period_ticks: 2,
                columns: &[Column { name: "kick", kind: ColumnKind::Activation }],
            },
        ],
    };

    #[test]
    fn fresh_slots_are_nan_and_rows_read_back_in_order() {
        let mut r = TraceRecorder::new(&SCHEMA, 4).unwrap();
        assert!(r.is_empty());
        let row = r.row(0, 0);
        assert!(row.iter().all(|v| v.is_nan()));
        row[0] = 0.5;
        r.row(0, 1)[1] = 2.0;
        r.row(1, 0)[0] = 1.0;
        assert_eq!(r.len(0), 2);
        assert_eq!(r.len(1), 1);
        let (t0, v0) = r.row_at(0, 0);
        assert_eq!(t0, 0);
        assert_eq!(v0[0], 0.5);
        assert!(v0[1].is_nan());
        let (t1, v1) = r.row_at(0, 1);
        assert_eq!((t1, v1[1]), (1, 2.0));
    }

    #[test]
    fn full_ring_keeps_newest_and_counts_dropped() {
        // capacity 4 ticks: layer 0 keeps 4 rows, layer 1 (period 2) keeps 2.
        let mut r = TraceRecorder::new(&SCHEMA, 4).unwrap();
        for tick in 0..10_u64 {
            r.row(0, tick)[0] = tick as f64;
            if tick % 2 == 0 {
                r.row(1, tick)[0] = tick as f64;
            }
        }
        assert_eq!((r.len(0), r.dropped(0)), (4, 6));
        assert_eq!((r.len(1), r.dropped(1)), (2, 3));
        let ticks: Vec<u64> = (0..4).map(|i| r.row_at(0, i).0).collect();
        assert_eq!(ticks, [6, 7, 8, 9]);
        assert_eq!(r.row_at(1, 0), (6, &[6.0][..]));
        r.clear();
        assert!(r.is_empty());
        assert_eq!(r.dropped(0), 0);
    }

    #[test]
    fn zero_capacity_still_keeps_the_newest_row() {
        let mut r = TraceRecorder::new(&SCHEMA, 0).unwrap();
        r.row(0, 3)[0] = 1.0;
        r.row(0, 4)[0] = 2.0;
        assert_eq!((r.len(0), r.dropped(0), r.row_at(0, 0).0), (1, 1, 4));
    }
}
