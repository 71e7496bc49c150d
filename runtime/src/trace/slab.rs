//! A stream recorder's slab: the rows of a span of base ticks, appended in the order they are
//! recorded, whatever their layer, and handed whole to the writer thread, which indexes them by
//! layer for the sinks ([`SlabRows`]).
//!
//! Why one log rather than a ring per layer: a tick's rows then land one after the other in one
//! buffer, a single sequential write stream that the CPU's prefetchers follow, instead of one
//! stream per layer (27 for a KidSize robot), each of which missed the cache on every new line
//! once the slab had been to the writer's core and back.
//!
//! Guarantees: [`Slab::push`] never allocates and is O(1) besides the row's columns; a slab holds
//! at most the rows its layout can step in `slab_ticks` base ticks (each layer `ceil(slab_ticks /
//! period)`), all of its memory allocated (and touched) when it is made.

use super::schema::{ColumnKind, TraceLayout};
use super::table::TraceTable;

/// One recorded row: its base tick and layer (its values follow the previous rows' values).
#[derive(Clone, Copy, Debug)]
struct RowHead {
    tick: u64,
    layer: usize,
}

/// Rows in the order they were recorded.
#[derive(Debug)]
pub(super) struct Slab {
    heads: Box<[RowHead]>,
    /// Rows held.
    rows: usize,
    values: Box<[f64]>,
    /// Values held (the next row's values start here).
    used: usize,
}

impl Slab {
    /// An empty slab with room for every row `layout` can step in `ticks` base ticks.
    pub(super) fn for_layout(layout: &TraceLayout, ticks: u64) -> Self {
        let steps = |period: u32| ticks.div_ceil(u64::from(period)).max(1) as usize;
        let rows = layout.layers.iter().map(|l| steps(l.period_ticks)).sum::<usize>().max(1);
        let values = layout.layers.iter().map(|l| steps(l.period_ticks) * l.columns.len()).sum();
        Self {
            // Not zeroed: a zeroed allocation would be mapped lazily and take its page faults
            // while the first slab is written instead of here.
            heads: vec![RowHead { tick: u64::MAX, layer: 0 }; rows].into_boxed_slice(),
            rows: 0,
            values: vec![f64::NAN; values].into_boxed_slice(),
            used: 0,
        }
    }

    /// Whether a row of `width` values fits.
    #[inline(always)]
    pub(super) fn has_room(&self, width: usize) -> bool {
        self.rows < self.heads.len() && width <= self.values.len() - self.used
    }

    /// Appends a row of layer `layer` (with `width` columns) at `tick` and returns its values,
    /// which hold whatever an earlier use of the slab left there. The caller checked
    /// [`Slab::has_room`].
    #[inline(always)]
    pub(super) fn push(&mut self, layer: usize, tick: u64, width: usize) -> &mut [f64] {
        self.heads[self.rows] = RowHead { tick, layer };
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
        self.rows = 0;
        self.used = 0;
    }

    /// The layer of every row held, in order.
    pub(super) fn layers(&self) -> impl Iterator<Item = usize> + '_ {
        self.heads[..self.rows].iter().map(|h| h.layer)
    }

    /// Row `row` (0 = oldest) of layer `layer` among the rows held, by a scan (O(rows)).
    pub(super) fn find(&self, widths: &[usize], layer: usize, row: usize) -> Option<(u64, &[f64])> {
        let mut offset = 0;
        let mut seen = 0;
        for head in &self.heads[..self.rows] {
            let width = widths[head.layer];
            if head.layer == layer {
                if seen == row {
                    return Some((head.tick, &self.values[offset..offset + width]));
                }
                seen += 1;
            }
            offset += width;
        }
        None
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
        let mut offset = 0;
        for head in &slab.heads[..slab.rows] {
            // Recorders index only their own layers; a bad index panicked in `row` already.
            if let (Some(rows), Some(l)) = (self.layers.get_mut(head.layer), layout.layers.get(head.layer)) {
                rows.push((head.tick, offset));
                offset += l.columns.len();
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
