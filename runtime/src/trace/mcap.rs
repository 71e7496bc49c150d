//! MCAP export and import of traces, for Foxglove, Lichtblick and PlotJuggler.
//!
//! Reading is in `mcap_read`. Layout: one channel per layer, topic `/behavior/<layer path>`,
//! message encoding `json`, each with its own `jsonschema` schema. One message per layer step:
//! `{"tick": n, "t": seconds, "<column>": value, ...}` in column order, dotted names nested
//! (`"gait": {"x": .., "y": ..}`, see `json_tree`), log and publish time in ns of logical time; non-finite values are written as `null` (JSON has no NaN) and read back as
//! NaN. Channel metadata (`nbh.*`) keeps the program, periods, column kinds and dropped counts so
//! the file reads back completely. No compression (the crate's codecs need C), chunked and indexed.
//!
//! Guarantees: the same rows give byte-identical files (nothing depends on wall time or hash
//! order).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use mcap::records::MessageHeader;
use serde_json::{Map, Value, json};

use super::error::TraceError;
use super::table::TraceTable;
use super::{format_value, json_tree, merged_ticks};
use crate::clock::Tick;

/// The first bytes of every MCAP file.
pub(super) const MAGIC: &[u8] = b"\x89MCAP0\r\n";

const HELP_WRITE: &str = "check the disk and the path";

/// Writes `table` as MCAP to `out`.
pub fn write_mcap<W: Write + Seek>(table: &impl TraceTable, out: W) -> Result<(), TraceError> {
    let werr = |e: mcap::McapError| TraceError::new("", format!("cannot write the MCAP trace: {e}"), HELP_WRITE);
    let options = mcap::WriteOptions::new().library(concat!("nbh-runtime ", env!("CARGO_PKG_VERSION"))).profile("");
    let mut writer = options.create(out).map_err(werr)?;
    let mut channels = Vec::with_capacity(table.layer_count());
    // Per layer: the nested JSON members of its columns.
    let mut trees = Vec::with_capacity(table.layer_count());
    for l in 0..table.layer_count() {
        let path = table.layer_path(l);
        let tree = json_tree::build((0..table.column_count(l)).map(|c| table.column(l, c).0)).map_err(|what| {
            TraceError::new(
                format!("layer {path}"),
                what,
                "rename the column: the trace's schema comes from the compiler",
            )
        })?;
        let schema = layer_json_schema(table, l, &tree);
        let schema_id = writer.add_schema(&format!("nbh/{path}"), "jsonschema", schema.as_bytes()).map_err(werr)?;
        let channel = writer
            .add_channel(schema_id, &format!("/behavior/{path}"), "json", &channel_metadata(table, l))
            .map_err(werr)?;
        channels.push(channel);
        trees.push(tree);
    }
    let mut message = String::new();
    merged_ticks(table, |tick, rows| {
        let time = Tick::new(tick, table.base_period_us());
        for (l, row) in rows.iter().enumerate() {
            let Some((index, values)) = row else { continue };
            message.clear();
            message.push_str(&format!("{{\"tick\":{tick},\"t\":"));
            format_value(&mut message, time.seconds());
            json_tree::write_members(&trees[l], values, &mut message);
            message.push('}');
            let header = MessageHeader {
                channel_id: channels[l],
                // MCAP sequences are u32; they wrap after 4e9 rows, which only labels messages.
                sequence: *index as u32,
                log_time: time.nanos(),
                publish_time: time.nanos(),
            };
            writer.write_to_known_channel(&header, message.as_bytes()).map_err(werr)?;
        }
        Ok(())
    })?;
    writer.finish().map_err(werr)?;
    Ok(())
}

/// A JSON Schema (draft 2020-12) of one layer's messages.
fn layer_json_schema(table: &impl TraceTable, l: usize, tree: &[json_tree::Member]) -> String {
    let mut properties = Map::new();
    properties.insert("tick".into(), json!({"type": "integer", "description": "base tick"}));
    properties.insert("t".into(), json!({"type": "number", "description": "logical time, s"}));
    let kinds: Vec<_> = (0..table.column_count(l)).map(|c| table.column(l, c).1).collect();
    properties.extend(json_tree::schema_properties(tree, &kinds));
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("nbh layer {}", table.layer_path(l)),
        "type": "object",
        "properties": properties,
        "required": ["tick", "t"],
    })
    .to_string()
}

fn channel_metadata(table: &impl TraceTable, l: usize) -> BTreeMap<String, String> {
    let columns: Vec<Value> = (0..table.column_count(l))
        .map(|c| {
            let (name, kind) = table.column(l, c);
            json!({"name": name, "kind": kind.as_str()})
        })
        .collect();
    BTreeMap::from([
        ("nbh.program".into(), table.program().to_owned()),
        ("nbh.base_period_us".into(), table.base_period_us().to_string()),
        ("nbh.layer".into(), l.to_string()),
        ("nbh.period_ticks".into(), table.layer_period_ticks(l).to_string()),
        ("nbh.columns".into(), Value::Array(columns).to_string()),
        ("nbh.dropped".into(), table.dropped_rows(l).to_string()),
    ])
}
