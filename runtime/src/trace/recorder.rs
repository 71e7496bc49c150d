//! The preallocated trace buffer that generated code writes one row per layer step into.
//!
//! Guarantees: all memory is allocated in [`TraceRecorder::new`]; [`TraceRecorder::row`] never
//! allocates. Each layer keeps a ring of `ceil(capacity_ticks / period_ticks)` rows (at least one):
//! when it is full the oldest row is overwritten and counted in [`TraceRecorder::dropped`], so a
//! long run keeps its newest `capacity_ticks` ticks. The caller writes every column of a row it
//! starts: slots read NaN until first used, debug builds reset every new row to NaN (so a column
//! the program forgot shows up as missing), release builds do not (the reset would triple the
//! recorder's cost), so there a forgotten column shows the slot's value from the ring's previous
//! lap.

use super::error::TraceError;
use super::schema::TraceSchema;
use super::table::TraceTable;

/// One layer's ring of rows.
#[derive(Clone, Debug)]
struct LayerRing {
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
    /// The physical slot of logical row `i` (0 = oldest held).
    fn slot(&self, i: usize) -> usize {
        (self.next + self.capacity - self.len + i) % self.capacity
    }
}

/// Records activations, targets and actuator values of every layer step.
#[derive(Clone, Debug)]
pub struct TraceRecorder {
    schema: &'static TraceSchema,
    layers: Vec<LayerRing>,
}

impl TraceRecorder {
    /// A recorder for `schema` holding the newest `capacity_ticks` base ticks of every layer.
    ///
    /// Fails only if the schema is malformed (see [`TraceSchema::validate`]).
    pub fn new(schema: &'static TraceSchema, capacity_ticks: u64) -> Result<Self, TraceError> {
        schema.validate()?;
        let layers = schema
            .layers
            .iter()
            .map(|l| {
                let capacity = capacity_ticks.div_ceil(l.period_ticks as u64).max(1) as usize;
                let width = l.columns.len();
                LayerRing {
                    width,
                    capacity,
                    // Not 0: a zeroed allocation is mapped lazily and would take its page
                    // faults during the first lap of ticks instead of here.
                    ticks: vec![u64::MAX; capacity],
                    values: vec![f64::NAN; capacity * width],
                    len: 0,
                    next: 0,
                    dropped: 0,
                }
            })
            .collect();
        Ok(Self { schema, layers })
    }

    /// The schema this recorder was made for.
    pub fn schema(&self) -> &'static TraceSchema {
        self.schema
    }

    /// Starts the row of layer `layer` (index into `schema.layers`) for base tick `tick` and returns
    /// its columns in schema order; the caller writes every one (see the module docs).
    ///
    /// # Panics
    /// If `layer` is out of range: codegen passes only constant, valid indices.
    #[inline]
    pub fn row(&mut self, layer: usize, tick: u64) -> &mut [f64] {
        let ring = &mut self.layers[layer];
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
        // Resetting costs more than the rest of the row (measured: +60 % on the demo tick instead
        // of +5 %), and generated code writes every column; debug builds reset so tests see a
        // forgotten column as NaN.
        if cfg!(debug_assertions) {
            cols.fill(f64::NAN);
        }
        cols
    }

    /// Forgets every row (and dropped count), keeping the buffers.
    pub fn clear(&mut self) {
        for ring in &mut self.layers {
            ring.len = 0;
            ring.next = 0;
            ring.dropped = 0;
        }
    }

    /// Rows layer `layer` holds.
    pub fn len(&self, layer: usize) -> usize {
        self.layers[layer].len
    }

    /// True if no layer holds a row.
    pub fn is_empty(&self) -> bool {
        self.layers.iter().all(|l| l.len == 0)
    }

    /// Rows of layer `layer` overwritten because its ring was full.
    pub fn dropped(&self, layer: usize) -> u64 {
        self.layers[layer].dropped
    }
}

impl TraceTable for TraceRecorder {
    fn program(&self) -> &str {
        self.schema.program
    }
    fn base_period_us(&self) -> u64 {
        self.schema.base_period_us
    }
    fn layer_count(&self) -> usize {
        self.layers.len()
    }
    fn layer_path(&self, layer: usize) -> &str {
        self.schema.layers[layer].path
    }
    fn layer_period_ticks(&self, layer: usize) -> u32 {
        self.schema.layers[layer].period_ticks
    }
    fn column_count(&self, layer: usize) -> usize {
        self.layers[layer].width
    }
    fn column(&self, layer: usize, column: usize) -> (&str, super::ColumnKind) {
        let c = &self.schema.layers[layer].columns[column];
        (c.name, c.kind)
    }
    fn row_count(&self, layer: usize) -> usize {
        self.layers[layer].len
    }
    fn row_at(&self, layer: usize, row: usize) -> (u64, &[f64]) {
        let ring = &self.layers[layer];
        let slot = ring.slot(row);
        (ring.ticks[slot], &ring.values[slot * ring.width..(slot + 1) * ring.width])
    }
    fn dropped_rows(&self, layer: usize) -> u64 {
        self.layers[layer].dropped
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
