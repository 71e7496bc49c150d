//! A stream recorder's slab: the rows of a span of base ticks, appended in the order they are
//! recorded, whatever their layer, as frames (a frame: the rows of one tick, one after the other),
//! and handed whole to the writer thread, which indexes them by layer for the sinks
//! ([`SlabRows`]).
//!
//! Why one log rather than a ring per layer: a tick's rows then land one after the other in one
//! buffer, a single sequential write stream that the CPU's prefetchers follow, instead of one
//! stream per layer (27 for a KidSize robot), each of which missed the cache on every new line
//! once the slab had been to the writer's core and back. Why frames: the tick is written once per
//! frame, a row adds only its layer (4 bytes) to its values, and the room for a whole frame is
//! checked once when it starts.
//!
//! Guarantees: [`Slab::push`] never allocates and is O(1) besides the row's columns; a slab holds
//! at least the rows its layout can step in `slab_ticks` base ticks (each layer `ceil(slab_ticks /
//! period)`), plus one whole frame, all of its memory allocated (and touched) when it is made.

use super::schema::{ColumnKind, TraceLayout};
use super::table::TraceTable;

/// One recorded frame: its base tick and its first row.
#[derive(Clone, Copy, Debug)]
struct FrameHead {
    tick: u64,
    first_row: u32,
}

/// Rows in the order they were recorded, in frames.
#[derive(Debug)]
pub(super) struct Slab {
    frames: Box<[FrameHead]>,
    /// Frames held.
    frame_count: usize,
    /// Each row's layer.
    layers: Box<[u32]>,
    /// Rows held.
    rows: usize,
    values: Box<[f64]>,
    /// Values held (the next row's values start here).
    used: usize,
}

impl Slab {
    /// An empty slab with room for every row `layout` can step in `ticks` base ticks, plus one
    /// frame of every layer (so a frame that starts before the span's end always fits).
    pub(super) fn for_layout(layout: &TraceLayout, ticks: u64) -> Self {
        let steps = |period: u32| ticks.div_ceil(u64::from(period)).max(1) as usize;
        let frame_width: usize = layout.layers.iter().map(|l| l.columns.len()).sum();
        let rows = layout.layers.iter().map(|l| steps(l.period_ticks)).sum::<usize>() + layout.layers.len();
        let values = layout.layers.iter().map(|l| steps(l.period_ticks) * l.columns.len()).sum::<usize>() + frame_width;
        Self {
            // Not zeroed: a zeroed allocation would be mapped lazily and take its page faults
            // while the first slab is written instead of here.
            frames: vec![FrameHead { tick: u64::MAX, first_row: u32::MAX }; ticks.max(1) as usize + 1]
                .into_boxed_slice(),
            frame_count: 0,
            layers: vec![u32::MAX; rows.max(1)].into_boxed_slice(),
            rows: 0,
            values: vec![f64::NAN; values].into_boxed_slice(),
            used: 0,
        }
    }

    /// Whether a frame of `rows` rows and `width` values fits.
    #[inline(always)]
    pub(super) fn fits_frame(&self, rows: usize, width: usize) -> bool {
        self.frame_count < self.frames.len()
            && rows <= self.layers.len() - self.rows
            && width <= self.values.len() - self.used
    }

    /// Starts a frame at `tick`; the caller checked [`Slab::fits_frame`].
    #[inline(always)]
    pub(super) fn start_frame(&mut self, tick: u64) {
        // Rows stay far below 4e9: a slab holds one span's (`for_layout`).
        self.frames[self.frame_count] = FrameHead { tick, first_row: self.rows as u32 };
        self.frame_count += 1;
    }

    /// Appends a row of layer `layer` (with `width` columns) to the current frame and returns its
    /// values, which hold whatever an earlier use of the slab left there. The caller checked that
    /// the frame has room ([`Slab::fits_frame`]).
    #[inline(always)]
    pub(super) fn push(&mut self, layer: usize, width: usize) -> &mut [f64] {
        self.layers[self.rows] = layer as u32;
        self.rows += 1;
        let start = self.used;
        self.used += width;
        &mut self.values[start..start + width]
    }

    /// Rows held.
    pub(super) fn rows(&self) -> usize {
        self.rows
    }

    /// Forgets the rows, keeping the memory.
    pub(super) fn clear(&mut self) {
        self.frame_count = 0;
        self.rows = 0;
        self.used = 0;
    }

    /// The layer of every row held, in order.
    pub(super) fn layers(&self) -> impl Iterator<Item = usize> + '_ {
        self.layers[..self.rows].iter().map(|&l| l as usize)
    }

    /// Every row held, in order: its tick, its layer and where its values start (given the
    /// layers' widths).
    fn each_row<'a>(&'a self, widths: impl Fn(usize) -> usize + 'a) -> impl Iterator<Item = (u64, usize, usize)> + 'a {
        let mut offset = 0;
        let frames = &self.frames[..self.frame_count];
        frames
            .iter()
            .enumerate()
            .flat_map(move |(f, head)| {
                let end = frames.get(f + 1).map_or(self.rows, |next| next.first_row as usize);
                (head.first_row as usize..end).map(move |r| (head.tick, self.layers[r] as usize))
            })
            .map(move |(tick, layer)| {
                let at = offset;
                offset += widths(layer);
                (tick, layer, at)
            })
    }

    /// Row `row` (0 = oldest) of layer `layer` among the rows held, by a scan (O(rows)).
    pub(super) fn find(&self, widths: &[usize], layer: usize, row: usize) -> Option<(u64, &[f64])> {
        let width = |l: usize| widths.get(l).copied().unwrap_or(0);
        let (tick, _, at) = self.each_row(width).filter(|&(_, l, _)| l == layer).nth(row)?;
        Some((tick, &self.values[at..at + width(layer)]))
    }
}

/// Where each layer's rows are in a slab: built by the writer thread, reused from slab to slab.
#[derive(Debug, Default)]
pub(super) struct SlabIndex {
    /// Per layer: each row's tick and the offset of its values.
    layers: Vec<Vec<(u64, usize)>>,
}

impl SlabIndex {
    /// Indexes the rows of `slab` (recorded with `layout`).
    pub(super) fn build(&mut self, layout: &TraceLayout, slab: &Slab) {
        self.layers.resize_with(layout.layers.len(), Vec::new);
        self.layers.iter_mut().for_each(Vec::clear);
        // Recorders index only their own layers; a bad index panicked in `row` already.
        let width = |l: usize| layout.layers.get(l).map_or(0, |l| l.columns.len());
        for (tick, layer, at) in slab.each_row(width) {
            if let Some(rows) = self.layers.get_mut(layer) {
                rows.push((tick, at));
            }
        }
    }
}

/// A slab's rows seen as a [`TraceTable`], through its index.
pub(super) struct SlabRows<'a> {
    pub(super) layout: &'a TraceLayout,
    pub(super) slab: &'a Slab,
    pub(super) index: &'a SlabIndex,
}

impl TraceTable for SlabRows<'_> {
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
    fn column(&self, layer: usize, column: usize) -> (&str, ColumnKind) {
        let c = &self.layout.layers[layer].columns[column];
        (&c.name, c.kind)
    }
    fn row_count(&self, layer: usize) -> usize {
        self.index.layers.get(layer).map_or(0, Vec::len)
    }
    fn row_at(&self, layer: usize, row: usize) -> (u64, &[f64]) {
        let (tick, offset) = self.index.layers[layer][row];
        (tick, &self.slab.values[offset..offset + self.column_count(layer)])
    }
    fn dropped_rows(&self, _layer: usize) -> u64 {
        0
    }
}
