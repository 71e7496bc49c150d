//! MCAP export and import of traces, for Foxglove, Lichtblick and PlotJuggler.
//!
//! Layout: one channel per layer, topic `/behavior/<layer path>`, message encoding `json`, each
//! with its own `jsonschema` schema. One message per layer step:
//! `{"tick": n, "t": seconds, "<column>": value, ...}` in column order, log and publish time in ns
//! of logical time; non-finite values are written as `null` (JSON has no NaN) and read back as
//! NaN. Channel metadata (`nbh.*`) keeps the program, periods, column kinds and dropped counts so
//! the file reads back completely. No compression (the crate's codecs need C), chunked and indexed.
//!
//! Guarantees: the same rows give byte-identical files (nothing depends on wall time or hash
//! order); reading never panics on a bad file and says what is wrong.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use mcap::records::MessageHeader;
use serde_json::{Map, Value, json};

use super::error::TraceError;
use super::schema::ColumnKind;
use super::table::{Trace, TraceColumn, TraceLayer, TraceTable};
use super::{format_value, merged_ticks};
use crate::clock::Tick;

/// The first bytes of every MCAP file.
pub(super) const MAGIC: &[u8] = b"\x89MCAP0\r\n";

const HELP_WRITE: &str = "check the disk and the path";
const HELP_READ: &str = "pass an MCAP trace written by nbh (`write_mcap`); if it was cut short, \
                         re-record it";

/// Writes `table` as MCAP to `out`.
pub fn write_mcap<W: Write + Seek>(table: &impl TraceTable, out: W) -> Result<(), TraceError> {
    let werr = |e: mcap::McapError| {
        TraceError::new("", format!("cannot write the MCAP trace: {e}"), HELP_WRITE)
    };
    let options = mcap::WriteOptions::new()
        .library(concat!("nbh-runtime ", env!("CARGO_PKG_VERSION")))
        .profile("");
    let mut writer = options.create(out).map_err(werr)?;
    let mut channels = Vec::with_capacity(table.layer_count());
    // Per layer: the JSON key prefix of each column, escaped once.
    let mut keys: Vec<Vec<String>> = Vec::with_capacity(table.layer_count());
    for l in 0..table.layer_count() {
        let path = table.layer_path(l);
        let schema = layer_json_schema(table, l);
        let schema_id = writer
            .add_schema(&format!("nbh/{path}"), "jsonschema", schema.as_bytes())
            .map_err(werr)?;
        let channel = writer
            .add_channel(
                schema_id,
                &format!("/behavior/{path}"),
                "json",
                &channel_metadata(table, l),
            )
            .map_err(werr)?;
        channels.push(channel);
        keys.push(
            (0..table.column_count(l))
                .map(|c| format!(",{}:", Value::String(table.column(l, c).0.to_owned())))
                .collect(),
        );
    }
    let mut message = String::new();
    merged_ticks(table, |tick, rows| {
        let time = Tick::new(tick, table.base_period_us());
        for (l, row) in rows.iter().enumerate() {
            let Some((index, values)) = row else { continue };
            message.clear();
            message.push_str(&format!("{{\"tick\":{tick},\"t\":"));
            format_value(&mut message, time.seconds());
            for (key, &v) in keys[l].iter().zip(values.iter()) {
                message.push_str(key);
                if v.is_finite() {
                    format_value(&mut message, v)
                } else {
                    message.push_str("null")
                }
            }
            message.push('}');
            let header = MessageHeader {
                channel_id: channels[l],
                // MCAP sequences are u32; they wrap after 4e9 rows, which only labels messages.
                sequence: *index as u32,
                log_time: time.nanos(),
                publish_time: time.nanos(),
            };
            writer
                .write_to_known_channel(&header, message.as_bytes())
                .map_err(werr)?;
        }
        Ok(())
    })?;
    writer.finish().map_err(werr)?;
    Ok(())
}

/// A JSON Schema (draft 2020-12) of one layer's messages.
fn layer_json_schema(table: &impl TraceTable, l: usize) -> String {
    let mut properties = Map::new();
    properties.insert(
        "tick".into(),
        json!({"type": "integer", "description": "base tick"}),
    );
    properties.insert(
        "t".into(),
        json!({"type": "number", "description": "logical time, s"}),
    );
    for c in 0..table.column_count(l) {
        let (name, kind) = table.column(l, c);
        properties.insert(
            name.to_owned(),
            json!({"type": ["number", "null"], "description": kind.as_str()}),
        );
    }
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
        (
            "nbh.base_period_us".into(),
            table.base_period_us().to_string(),
        ),
        ("nbh.layer".into(), l.to_string()),
        (
            "nbh.period_ticks".into(),
            table.layer_period_ticks(l).to_string(),
        ),
        ("nbh.columns".into(), Value::Array(columns).to_string()),
        ("nbh.dropped".into(), table.dropped_rows(l).to_string()),
    ])
}

/// Reads an MCAP trace written by [`write_mcap`].
pub fn read_mcap(bytes: &[u8]) -> Result<Trace, TraceError> {
    let rerr = |place: &str, e: mcap::McapError| {
        TraceError::new(place, format!("not a readable MCAP file: {e}"), HELP_READ)
    };
    let mut channels: BTreeMap<u16, std::sync::Arc<mcap::Channel<'static>>> = BTreeMap::new();
    if let Some(summary) = mcap::read::Summary::read(bytes).map_err(|e| rerr("summary", e))? {
        channels.extend(summary.channels);
    }
    let mut messages = Vec::new();
    let stream = mcap::MessageStream::new(bytes).map_err(|e| rerr("", e))?;
    for (i, m) in stream.enumerate() {
        let m = m.map_err(|e| rerr(&format!("message {i}"), e))?;
        channels.entry(m.channel.id).or_insert_with(|| {
            std::sync::Arc::new(mcap::Channel {
                id: m.channel.id,
                topic: m.channel.topic.clone(),
                schema: None,
                message_encoding: m.channel.message_encoding.clone(),
                metadata: m.channel.metadata.clone(),
            })
        });
        messages.push((m.channel.id, m.data.into_owned()));
    }

    let mut trace = Trace::default();
    // Channel id → layer index; layers are put in their recorded order (`nbh.layer`).
    let mut layer_of = BTreeMap::new();
    let mut ordered = Vec::new();
    for (id, ch) in &channels {
        let layer = read_channel(ch, &mut trace)?;
        ordered.push((meta_number::<usize>(ch, "nbh.layer")?, *id, layer));
    }
    ordered.sort_by_key(|(index, id, _)| (*index, *id));
    for (i, (_, id, layer)) in ordered.into_iter().enumerate() {
        layer_of.insert(id, i);
        trace.layers.push(layer);
    }
    let mut counts = vec![0_usize; trace.layers.len()];
    for (channel, data) in messages {
        let l = layer_of[&channel];
        let layer = &mut trace.layers[l];
        let place = format!("channel /behavior/{}, message {}", layer.path, counts[l]);
        counts[l] += 1;
        let object: Map<String, Value> = serde_json::from_slice(&data).map_err(|e| {
            TraceError::new(
                place.clone(),
                format!("message is not a JSON object: {e}"),
                HELP_READ,
            )
        })?;
        let tick = object.get("tick").and_then(Value::as_u64).ok_or_else(|| {
            TraceError::new(
                place.clone(),
                "message has no whole-number `tick`",
                HELP_READ,
            )
        })?;
        layer.ticks.push(tick);
        for col in &layer.columns {
            let v = match object.get(&col.name) {
                Some(Value::Null) => f64::NAN,
                Some(v) => v.as_f64().ok_or_else(|| {
                    TraceError::new(
                        place.clone(),
                        format!("`{}` is not a number: {v}", col.name),
                        HELP_READ,
                    )
                })?,
                None => {
                    return Err(TraceError::new(
                        place,
                        format!("message has no column `{}`", col.name),
                        HELP_READ,
                    ));
                }
            };
            layer.values.push(v);
        }
    }
    Ok(trace)
}

/// The layer a channel describes; also fills the trace's program and base period.
fn read_channel(ch: &mcap::Channel<'_>, trace: &mut Trace) -> Result<TraceLayer, TraceError> {
    let place = format!("channel {}", ch.topic);
    let path = ch.topic.strip_prefix("/behavior/").ok_or_else(|| {
        TraceError::new(
            place.clone(),
            "topic is not `/behavior/<layer>`: not an nbh trace layer",
            HELP_READ,
        )
    })?;
    trace.program = meta(ch, "nbh.program")?.to_owned();
    trace.base_period_us = meta_number(ch, "nbh.base_period_us")?;
    let columns_json = meta(ch, "nbh.columns")?;
    let bad_columns = || {
        TraceError::new(
            place.clone(),
            "metadata `nbh.columns` is not a list of {name, kind}",
            HELP_READ,
        )
    };
    let list: Vec<Value> = serde_json::from_str(columns_json).map_err(|_| bad_columns())?;
    let mut columns = Vec::with_capacity(list.len());
    for c in &list {
        let name = c
            .get("name")
            .and_then(Value::as_str)
            .ok_or_else(bad_columns)?;
        let kind = c
            .get("kind")
            .and_then(Value::as_str)
            .and_then(ColumnKind::parse)
            .ok_or_else(bad_columns)?;
        columns.push(TraceColumn {
            name: name.to_owned(),
            kind,
        });
    }
    Ok(TraceLayer {
        path: path.to_owned(),
        period_ticks: meta_number(ch, "nbh.period_ticks")?,
        columns,
        ticks: Vec::new(),
        values: Vec::new(),
        dropped: meta_number(ch, "nbh.dropped")?,
    })
}

fn meta<'c>(ch: &'c mcap::Channel<'_>, key: &str) -> Result<&'c str, TraceError> {
    ch.metadata.get(key).map(String::as_str).ok_or_else(|| {
        TraceError::new(
            format!("channel {}", ch.topic),
            format!("metadata `{key}` is missing"),
            HELP_READ,
        )
    })
}

fn meta_number<T: std::str::FromStr>(ch: &mcap::Channel<'_>, key: &str) -> Result<T, TraceError> {
    let text = meta(ch, key)?;
    text.parse().map_err(|_| {
        TraceError::new(
            format!("channel {}", ch.topic),
            format!("metadata `{key}` = `{text}` is not a whole number"),
            HELP_READ,
        )
    })
}
