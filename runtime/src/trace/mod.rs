//! Traces: what every tick's layers did, recorded into preallocated buffers and written out.
//!
//! Guarantees: the schema is `&'static` (codegen emits it as consts; [`TraceLayout`] is the same
//! with owned names); a [`TraceRecorder`] allocates only when it is made, and `row` is O(columns)
//! with no allocation and no system call. A ring recorder keeps the newest ticks (a full ring
//! overwrites the oldest row and counts it as dropped); a stream recorder ([`TraceStream`]) hands
//! full slabs to a writer thread that feeds a [`TraceSink`] ([`McapSink`], [`CsvSink`],
//! [`MemorySink`]) during the run, in bounded memory. Exports are pure functions of the recorded
//! rows: the same rows give byte-identical files, streamed or written at once ([`write_mcap`],
//! [`write_csv`]). [`read_trace`] reads either format back into a [`Trace`], which exports and
//! plots like the recorder ([`TraceTable`]).

mod cdr;
mod csv;
mod error;
mod mcap;
mod mcap_file;
mod mcap_read;
mod recorder;
mod schema;
mod sink;
mod slab;
mod stream;
mod table;
mod zstd_chunk;

pub use csv::{CsvSink, read_csv, write_csv};
pub use error::TraceError;
pub use mcap::{CHUNK_TICKS, McapOptions, McapSink, write_mcap, write_mcap_with};
pub use mcap_read::read_mcap;
pub use recorder::{TraceFrame, TraceRecorder};
pub use schema::{Column, ColumnKind, LayerSchema, LayoutLayer, TraceLayout, TraceSchema};
pub use sink::{MemorySink, TraceSink};
pub use stream::{DEFAULT_SLAB_TICKS, SLABS_PER_RECORDER, TraceStream, TraceTap};
pub use table::{Trace, TraceColumn, TraceLayer, TraceTable};

use std::path::Path;

/// Reads a trace file written by [`write_mcap`] or [`write_csv`], telling them apart by the MCAP
/// magic bytes. Errors name the file.
pub fn read_trace(path: &Path) -> Result<Trace, TraceError> {
    let bytes = std::fs::read(path).map_err(|e| {
        TraceError::new("", format!("cannot read the trace file: {e}"), "check the path and that the file is readable")
            .in_file(path)
    })?;
    let result = if bytes.starts_with(mcap::MAGIC) {
        read_mcap(&bytes)
    } else {
        match std::str::from_utf8(&bytes) {
            Ok(text) => read_csv(text),
            Err(e) => Err(TraceError::new(
                format!("byte {}", e.valid_up_to()),
                "neither an MCAP file (no MCAP magic) nor UTF-8 CSV text",
                "pass a trace written by nbh (`.mcap` or `.csv`)",
            )),
        }
    };
    let mut trace = result.map_err(|e| e.in_file(path))?;
    if trace.program.is_empty() {
        // CSV carries no program name: the file stem stands in for it.
        trace.program = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    }
    Ok(trace)
}

/// The bits a trace file stores for `v`: its own, but every NaN as the one quiet NaN
/// (`f64::NAN`). Rust leaves the sign and payload of a NaN that an operation produces
/// unspecified (on x86 the first NaN operand wins, and the compiler may swap the operands of a
/// `+` or `*`), so two builds of one program, the generated code and the interpreter, can make
/// NaNs of different signs from the same inputs; a trace records that a value was NaN, not which
/// one. CSV writes every NaN as `NaN` alike. Rows held in memory (a ring recorder, a
/// [`MemorySink`]) keep the bits as recorded.
#[inline(always)]
pub fn stored_bits(v: f64) -> u64 {
    if v.is_nan() { f64::NAN.to_bits() } else { v.to_bits() }
}

/// Formats a value the way both exporters do: shortest text that reads back to the same f64.
fn format_value(out: &mut String, v: f64) {
    use std::fmt::Write;
    // `{:?}` is the shortest round-trip form (`0.5`, `1e-7`); infallible on a String.
    let _ = write!(out, "{v:?}");
}

/// One layer's row at a tick: its index within the layer and its values.
type RowRef<'a> = Option<(usize, &'a [f64])>;

/// Calls `f` for every base tick at which any layer has a row, ticks ascending, with each layer's
/// row at that tick (or `None`). Layers' rows must be in ascending tick order (the recorder's
/// are); a layer with two rows at one tick gives two calls.
fn merged_ticks<T: TraceTable + ?Sized, E>(
    table: &T,
    f: impl FnMut(u64, &[RowRef<'_>]) -> Result<(), E>,
) -> Result<(), E> {
    let to: Vec<usize> = (0..table.layer_count()).map(|l| table.row_count(l)).collect();
    merged_rows(table, vec![0; to.len()], &to, f)
}

/// A layer's next row while rows are merged: its index, tick and values.
type NextRow<'a> = Option<(usize, (u64, &'a [f64]))>;

/// [`merged_ticks`] over rows `from[l]..to[l]` of each layer `l`.
fn merged_rows<T: TraceTable + ?Sized, E>(
    table: &T,
    from: Vec<usize>,
    to: &[usize],
    mut f: impl FnMut(u64, &[RowRef<'_>]) -> Result<(), E>,
) -> Result<(), E> {
    let layers = from.len();
    // Each layer's next row (its index, tick and values), read once: one `row_at` per row.
    let next_row = |l: usize, at: usize| (at < to[l]).then(|| (at, table.row_at(l, at)));
    let mut next: Vec<NextRow<'_>> = (0..layers).map(|l| next_row(l, from[l])).collect();
    let mut rows: Vec<RowRef<'_>> = vec![None; layers];
    loop {
        let Some(tick) = next.iter().flatten().map(|(_, (t, _))| *t).min() else { return Ok(()) };
        for l in 0..layers {
            rows[l] = None;
            if let Some((at, (t, values))) = next[l]
                && t == tick
            {
                rows[l] = Some((at, values));
                next[l] = next_row(l, at + 1);
            }
        }
        f(tick, &rows)?;
    }
}
