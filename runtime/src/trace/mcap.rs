//! MCAP export of traces, for Foxglove, Lichtblick and PlotJuggler; reading is in `mcap_read`.
//!
//! Layout: one channel per table (a recorder: a program, or the world of a match), message
//! encoding `cdr` with a `ros2msg` schema (see `cdr`: per tick the tick, a `stepped` mask and one
//! nested message per layer), one message per base tick at which any of its layers stepped, log
//! and publish time in ns of logical time (tick × base period), sequence 0 (MCAP's "none": the
//! message's `tick` is its counter, and a counter that changes in every record would cost about
//! 1 % of a match's file). One message per tick rather than per layer step keeps the MCAP message
//! indexes (16 uncompressed bytes per message) small: a match's 27-layer robots would otherwise
//! need more index than data. Channel metadata (`nbh.*`) keeps the program, periods, original
//! column names and kinds and dropped counts, so the file reads back completely. Chunks are
//! compressed with zstd ([`McapOptions`]); a chunk holds the slabs of every table whose first
//! tick falls in one span of [`CHUNK_TICKS`] base ticks (as they arrive: a slab of an earlier span
//! arriving late starts a chunk of its own), so a chunk's first message of each table, which
//! repeats nothing, is rare. Chunk and message indexes and the summary are written, so readers
//! seek by time. The records themselves are written by `mcap_file`; each table's message is kept
//! from tick to tick (`cdr::TickMessage`), which tells the writer which fields changed, so it need
//! not compare them.
//!
//! Guarantees: the same rows give byte-identical files (nothing depends on wall time, hash order
//! or thread timing: compression runs on one thread), whether they are streamed or exported from
//! a table; memory is bounded by one chunk (its records, compressed and not, and their indexes)
//! and the compressor's state: a match's chunk of 1,024 ticks is about 10.5 MB of records.

use std::io::Write;

use serde_json::{Value, json};

use super::cdr;
use super::error::TraceError;
use super::mcap_file::{Chunks, McapFile};
use super::sink::TraceSink;
use super::stream::DEFAULT_SLAB_TICKS;
use super::table::TraceTable;
use crate::clock::Tick;

pub(super) use super::mcap_file::MAGIC;

const HELP_WRITE: &str = "check the disk and the path";

/// Base ticks per chunk span: four slabs of [`DEFAULT_SLAB_TICKS`]. Longer chunks compress
/// better (each starts a table's messages afresh: 1,024 ticks rather than 256 take 0.7 % off a
/// match's file) but readers decompress a whole chunk to show any of it.
pub const CHUNK_TICKS: u64 = 4 * DEFAULT_SLAB_TICKS;

/// How MCAP chunks are compressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapOptions {
    /// zstd level (1 to 22) of the entropy coding of the repeats the writer finds itself (and of
    /// zstd's own match finder, should zstd refuse them); 0 leaves the chunks uncompressed.
    pub zstd_level: u32,
}

impl Default for McapOptions {
    /// Level 1. The repeats are found the same way at every level, so the level hardly matters:
    /// on a match's chunks levels 1, 3 and 5 give the same size at the same speed, and -1 (raw
    /// literal bytes) is 1.6 % larger and no faster (docs/runtime.md, section 8).
    fn default() -> Self {
        Self { zstd_level: 1 }
    }
}

/// Per table: its channel, its message layout and the message it holds from tick to tick.
struct TableChannel {
    channel: u16,
    codec: cdr::TableCodec,
    message: cdr::TickMessage,
}

/// A [`TraceSink`] that writes MCAP to `W`.
pub struct McapSink<W: Write> {
    /// `None` once finished (or failed).
    file: Option<McapFile<W>>,
    /// The output once finished.
    done: Option<W>,
    program: String,
    base_period_us: Option<u64>,
    tables: Vec<TableChannel>,
    layers: usize,
    types: cdr::TypeNames,
    /// The span (first tick / [`CHUNK_TICKS`]) of the open chunk's slabs, if it holds any.
    open_span: Option<u64>,
}

fn write_error(e: std::io::Error) -> TraceError {
    TraceError::new("", format!("cannot write the MCAP trace: {e}"), HELP_WRITE)
}

fn finished() -> TraceError {
    TraceError::new("", "the MCAP trace was written to after it was finished", "report this as an nbh bug")
}

impl<W: Write> McapSink<W> {
    /// Starts an MCAP file in `out` for the trace of `program`.
    pub fn new(out: W, program: &str, options: McapOptions) -> Result<Self, TraceError> {
        let chunks = match options.zstd_level {
            0 => Chunks::Stored,
            level => Chunks::Zstd(i32::try_from(level.min(22)).unwrap_or(22)),
        };
        let library = concat!("nbh-runtime ", env!("CARGO_PKG_VERSION"));
        let file = McapFile::new(out, "", library, chunks).map_err(write_error)?;
        Ok(Self {
            file: Some(file),
            done: None,
            program: program.to_owned(),
            base_period_us: None,
            tables: Vec::new(),
            layers: 0,
            types: cdr::TypeNames::default(),
            open_span: None,
        })
    }

    /// The output: complete once [`TraceSink::finish`] has run, cut short otherwise.
    pub fn into_inner(self) -> W {
        match (self.done, self.file) {
            (Some(out), _) => out,
            (None, Some(file)) => file.into_inner(),
            // `file` is taken only to finish, which leaves `done` or fails with the file gone.
            (None, None) => unreachable!("an MCAP sink without its output"),
        }
    }

    /// Writes one message per merged tick of rows `from[l]..to[l]` of `rows` (table `table`) into
    /// the current chunk.
    fn write_merged(
        &mut self,
        table: usize,
        rows: &dyn TraceTable,
        from: Vec<usize>,
        to: &[usize],
    ) -> Result<(), TraceError> {
        let period = rows.base_period_us();
        let Self { file, tables, .. } = self;
        let file = file.as_mut().ok_or_else(finished)?;
        let t = &mut tables[table];
        super::merged_rows(rows, from, to, |tick, cells| {
            t.message.start(tick);
            for (l, cell) in cells.iter().enumerate() {
                if let Some((_, values)) = cell
                    && !t.message.set_row(l, values)
                {
                    return Err(TraceError::new(
                        format!("layer {}", rows.layer_path(l)),
                        format!("a row has {} values, the layer {} columns", values.len(), t.codec.widths[l]),
                        "report this as an nbh bug",
                    ));
                }
            }
            let nanos = Tick::new(tick, period).nanos();
            // The rows were set in layer order, so the changed fields come out ascending.
            t.message.finish();
            let (fields, changed) = (t.message.fields(), t.message.changed());
            file.message(t.channel, 0, nanos, nanos, &cdr::ENCAPSULATION, fields, changed);
            Ok(())
        })
    }

    /// Ends the current chunk (compressing it and writing its indexes).
    fn end_chunk(&mut self) -> Result<(), TraceError> {
        self.open_span = None;
        self.file.as_mut().ok_or_else(finished)?.end_chunk().map_err(write_error)
    }

    /// Writes a slab of `table` (the rows `from[l]..to[l]` of `rows`, ticks from `first_tick`)
    /// into the open chunk, after ending it if it holds slabs of another span.
    fn write_slab(
        &mut self,
        table: usize,
        rows: &dyn TraceTable,
        first_tick: u64,
        from: Vec<usize>,
        to: &[usize],
    ) -> Result<(), TraceError> {
        let span = first_tick / CHUNK_TICKS;
        if self.open_span.is_some_and(|open| open != span) {
            self.end_chunk()?;
        }
        self.open_span = Some(span);
        self.write_merged(table, rows, from, to)
    }
}

impl<W: Write> TraceSink for McapSink<W> {
    fn add_table(&mut self, table: &dyn TraceTable) -> Result<(), TraceError> {
        let base = table.base_period_us();
        match self.base_period_us {
            Some(p) if p != base => {
                return Err(TraceError::new(
                    "",
                    format!("a table with base period {base} µs joins a trace of {p} µs"),
                    "record programs of one base period into one file",
                ));
            }
            _ => self.base_period_us = Some(base),
        }
        let layers: Vec<(&str, Vec<(&str, &str)>)> = (0..table.layer_count())
            .map(|l| {
                let columns = (0..table.column_count(l))
                    .map(|c| {
                        let (name, kind) = table.column(l, c);
                        (name, kind.as_str())
                    })
                    .collect();
                (table.layer_path(l), columns)
            })
            .collect();
        let codec = cdr::table_codec(table.program(), &layers, &mut self.types);
        if self.tables.iter().any(|t| t.codec.topic == codec.topic) {
            return Err(TraceError::new(
                "",
                format!("two tables of the trace would share the topic {}", codec.topic),
                "record each program under its own path prefix (`TraceLayout::under`)",
            ));
        }
        let file = self.file.as_mut().ok_or_else(finished)?;
        let schema_id = file.add_schema(&codec.schema_name, "ros2msg", codec.schema_text.as_bytes());
        let metadata = channel_metadata(&self.program, table, self.layers);
        let metadata: Vec<(&str, &str)> = metadata.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let channel = file.add_channel(schema_id, &codec.topic, "cdr", &metadata);
        self.layers += table.layer_count();
        let message = cdr::TickMessage::new(codec.mask_words, &codec.widths);
        self.tables.push(TableChannel { channel, message, codec });
        Ok(())
    }

    fn write_rows(&mut self, table: usize, rows: &dyn TraceTable) -> Result<(), TraceError> {
        if self.tables.get(table).is_none_or(|t| t.codec.widths.len() != rows.layer_count()) {
            return Err(TraceError::new(
                "",
                format!("rows of table {table} do not match it"),
                "report this as an nbh bug",
            ));
        }
        let to: Vec<usize> = (0..rows.layer_count()).map(|l| rows.row_count(l)).collect();
        let first = (0..to.len()).filter(|&l| to[l] > 0).map(|l| rows.row_at(l, 0).0).min();
        match first {
            Some(tick) => self.write_slab(table, rows, tick, vec![0; to.len()], &to),
            None => Ok(()),
        }
    }

    fn finish(&mut self) -> Result<(), TraceError> {
        let file = self.file.take().ok_or_else(finished)?;
        self.done = Some(file.finish().map_err(write_error)?);
        Ok(())
    }
}

/// Writes `table` as MCAP to `out`: the same bytes as streaming its rows slab by slab.
pub fn write_mcap<W: Write>(table: &impl TraceTable, out: W) -> Result<(), TraceError> {
    write_mcap_with(table, out, McapOptions::default())
}

/// [`write_mcap`] with other options.
pub fn write_mcap_with<W: Write>(table: &impl TraceTable, out: W, options: McapOptions) -> Result<(), TraceError> {
    let mut sink = McapSink::new(out, table.program(), options)?;
    sink.add_table(table)?;
    let layers = table.layer_count();
    let mut cursor = vec![0_usize; layers];
    // The slabs a stream would have handed off: base ticks [k·slab, (k+1)·slab).
    while let Some(tick) =
        (0..layers).filter(|&l| cursor[l] < table.row_count(l)).map(|l| table.row_at(l, cursor[l]).0).min()
    {
        let end = (tick / DEFAULT_SLAB_TICKS).saturating_add(1).saturating_mul(DEFAULT_SLAB_TICKS);
        let to: Vec<usize> = (0..layers)
            .map(|l| {
                let mut at = cursor[l];
                while at < table.row_count(l) && table.row_at(l, at).0 < end {
                    at += 1;
                }
                at
            })
            .collect();
        sink.write_slab(0, table, tick, cursor, &to)?;
        cursor = to;
    }
    sink.finish()
}

/// `nbh.program`, `nbh.base_period_us`, `nbh.layer` (index of the table's first layer in the
/// file) and `nbh.layers`: per layer its path, period, dropped rows and columns (names, kinds);
/// in key order.
fn channel_metadata(program: &str, table: &dyn TraceTable, first_layer: usize) -> [(&'static str, String); 4] {
    let layers: Vec<Value> = (0..table.layer_count())
        .map(|l| {
            let columns: Vec<Value> = (0..table.column_count(l))
                .map(|c| {
                    let (name, kind) = table.column(l, c);
                    json!({"name": name, "kind": kind.as_str()})
                })
                .collect();
            json!({
                "path": table.layer_path(l),
                "period_ticks": table.layer_period_ticks(l),
                "dropped": table.dropped_rows(l),
                "columns": columns,
            })
        })
        .collect();
    [
        ("nbh.base_period_us", table.base_period_us().to_string()),
        ("nbh.layer", first_layer.to_string()),
        ("nbh.layers", Value::Array(layers).to_string()),
        ("nbh.program", program.to_owned()),
    ]
}
