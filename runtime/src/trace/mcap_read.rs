//! Reading MCAP traces back: a small reader of its own for the records nbh writes (schemas,
//! channels, messages in uncompressed chunks).
//!
//! Guarantees: every length is checked against the bytes left, so a damaged or foreign file gives
//! an error saying where and what, never a panic (the `mcap` crate's reader panics on some
//! damaged files); rows come back bit-exact, `null` as NaN.

use std::collections::BTreeMap;

use serde_json::{Map, Value};

use super::error::TraceError;
use super::mcap::MAGIC;
use super::schema::ColumnKind;
use super::table::{Trace, TraceColumn, TraceLayer};

const HELP_READ: &str = "pass an MCAP trace written by nbh (`write_mcap`); if it was cut short, \
                         re-record it";

/// Reads an MCAP trace written by [`write_mcap`](super::write_mcap).
///
/// This is a small reader of its own (the records nbh writes: schemas, channels, messages in
/// uncompressed chunks), with every length checked, because a damaged file must give an error and
/// never a panic.
pub fn read_mcap(bytes: &[u8]) -> Result<Trace, TraceError> {
    let mut records = RecordScan::default();
    let body = bytes.strip_prefix(MAGIC).ok_or_else(|| {
        TraceError::new("byte 0", "not a readable MCAP file: the MCAP magic bytes are missing", HELP_READ)
    })?;
    records.scan(body, MAGIC.len(), true)?;
    if !records.footer {
        return Err(TraceError::new(
            format!("byte {}", bytes.len()),
            "the MCAP file ends before its footer (truncated)",
            HELP_READ,
        ));
    }

    let mut trace = Trace::default();
    let mut ordered = Vec::new();
    for (id, ch) in &records.channels {
        let layer = read_channel(ch, &mut trace)?;
        ordered.push((meta_number::<usize>(ch, "nbh.layer")?, *id, layer));
    }
    // Layers in their recorded order (`nbh.layer`).
    ordered.sort_by_key(|(index, id, _)| (*index, *id));
    let mut layer_of = BTreeMap::new();
    for (i, (_, id, layer)) in ordered.into_iter().enumerate() {
        layer_of.insert(id, i);
        trace.layers.push(layer);
    }
    let mut counts = vec![0_usize; trace.layers.len()];
    for (channel, offset, data) in records.messages {
        let l = *layer_of.get(&channel).ok_or_else(|| {
            TraceError::new(
                format!("byte {offset}"),
                format!("a message names channel {channel}, which the file never declares"),
                HELP_READ,
            )
        })?;
        let layer = &mut trace.layers[l];
        let place = format!("channel /behavior/{}, message {}", layer.path, counts[l]);
        counts[l] += 1;
        let object: Map<String, Value> = serde_json::from_slice(data)
            .map_err(|e| TraceError::new(place.clone(), format!("message is not a JSON object: {e}"), HELP_READ))?;
        let tick = object
            .get("tick")
            .and_then(Value::as_u64)
            .ok_or_else(|| TraceError::new(place.clone(), "message has no whole-number `tick`", HELP_READ))?;
        layer.ticks.push(tick);
        for col in &layer.columns {
            let v = match super::json_tree::lookup(&object, &col.name) {
                Some(Value::Null) => f64::NAN,
                Some(v) => v.as_f64().ok_or_else(|| {
                    TraceError::new(place.clone(), format!("`{}` is not a number: {v}", col.name), HELP_READ)
                })?,
                None => {
                    return Err(TraceError::new(place, format!("message has no column `{}`", col.name), HELP_READ));
                }
            };
            layer.values.push(v);
        }
    }
    Ok(trace)
}

/// A channel record: what a trace layer needs of it.
struct ChannelRecord {
    topic: String,
    metadata: BTreeMap<String, String>,
}

/// Channels and messages found in a linear scan of the records.
#[derive(Default)]
struct RecordScan<'a> {
    channels: BTreeMap<u16, ChannelRecord>,
    /// (channel id, byte offset, JSON data) in file order.
    messages: Vec<(u16, usize, &'a [u8])>,
    footer: bool,
}

const OP_FOOTER: u8 = 0x02;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;

impl<'a> RecordScan<'a> {
    /// Scans the records in `data` (which starts at byte `base` of the file). Chunks are entered
    /// only at the top level (`top`), as the MCAP format nests them.
    fn scan(&mut self, data: &'a [u8], base: usize, top: bool) -> Result<(), TraceError> {
        let mut r = Reader { data, pos: 0, base };
        while r.pos < data.len() {
            let at = r.offset();
            let opcode = r.u8()?;
            let len = r.u64()?;
            let body = r.take(len)?;
            let mut b = Reader { data: body, pos: 0, base: at + 9 };
            match opcode {
                OP_FOOTER if top => {
                    self.footer = true;
                    return Ok(());
                }
                OP_CHANNEL => {
                    let id = b.u16()?;
                    let _schema = b.u16()?;
                    let topic = b.string()?.to_owned();
                    let _encoding = b.string()?;
                    let map_len = b.u32()?;
                    let mut m = Reader { data: b.take(map_len as u64)?, pos: 0, base: b.offset() };
                    let mut metadata = BTreeMap::new();
                    while m.pos < m.data.len() {
                        let key = m.string()?.to_owned();
                        metadata.insert(key, m.string()?.to_owned());
                    }
                    // The summary repeats channel records; the first one stands.
                    self.channels.entry(id).or_insert(ChannelRecord { topic, metadata });
                }
                OP_MESSAGE => {
                    let channel = b.u16()?;
                    b.take(4 + 8 + 8)?; // sequence, log time, publish time: the JSON has the tick
                    self.messages.push((channel, at, &body[b.pos..]));
                }
                OP_CHUNK if top => {
                    b.take(8 + 8 + 8 + 4)?; // start/end time, uncompressed size and CRC
                    let compression = b.string()?;
                    if !compression.is_empty() {
                        return Err(TraceError::new(
                            format!("byte {at}"),
                            format!("the chunk is compressed with `{compression}`, which nbh does not read"),
                            "re-export the trace uncompressed (nbh writes uncompressed MCAP)",
                        ));
                    }
                    let len = b.u64()?;
                    let records_base = b.offset();
                    self.scan(b.take(len)?, records_base, false)?;
                }
                _ => {} // headers, indexes, statistics, schemas: not needed to rebuild the rows
            }
        }
        Ok(())
    }
}

/// Little-endian reads with every length checked against the bytes left.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// File offset of `data[0]`, for error messages.
    base: usize,
}

impl<'a> Reader<'a> {
    fn offset(&self) -> usize {
        self.base + self.pos
    }

    fn take(&mut self, len: u64) -> Result<&'a [u8], TraceError> {
        let left = self.data.len() - self.pos;
        match usize::try_from(len) {
            Ok(n) if n <= left => {
                let s = &self.data[self.pos..self.pos + n];
                self.pos += n;
                Ok(s)
            }
            _ => Err(TraceError::new(
                format!("byte {}", self.offset()),
                format!("a record needs {len} more bytes but only {left} are left (truncated or damaged)"),
                HELP_READ,
            )),
        }
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], TraceError> {
        let mut a = [0; N];
        a.copy_from_slice(self.take(N as u64)?);
        Ok(a)
    }

    fn u8(&mut self) -> Result<u8, TraceError> {
        Ok(self.array::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, TraceError> {
        Ok(u16::from_le_bytes(self.array()?))
    }
    fn u32(&mut self) -> Result<u32, TraceError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    fn u64(&mut self) -> Result<u64, TraceError> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    fn string(&mut self) -> Result<&'a str, TraceError> {
        let at = self.offset();
        let len = self.u32()?;
        std::str::from_utf8(self.take(len as u64)?)
            .map_err(|_| TraceError::new(format!("byte {at}"), "a string in the file is not UTF-8", HELP_READ))
    }
}

/// The layer a channel describes; also fills the trace's program and base period.
fn read_channel(ch: &ChannelRecord, trace: &mut Trace) -> Result<TraceLayer, TraceError> {
    let place = format!("channel {}", ch.topic);
    let path = ch.topic.strip_prefix("/behavior/").ok_or_else(|| {
        TraceError::new(place.clone(), "topic is not `/behavior/<layer>`: not an nbh trace layer", HELP_READ)
    })?;
    trace.program = meta(ch, "nbh.program")?.to_owned();
    trace.base_period_us = meta_number(ch, "nbh.base_period_us")?;
    let columns_json = meta(ch, "nbh.columns")?;
    let bad_columns =
        || TraceError::new(place.clone(), "metadata `nbh.columns` is not a list of {name, kind}", HELP_READ);
    let list: Vec<Value> = serde_json::from_str(columns_json).map_err(|_| bad_columns())?;
    let mut columns = Vec::with_capacity(list.len());
    for c in &list {
        let name = c.get("name").and_then(Value::as_str).ok_or_else(bad_columns)?;
        let kind = c.get("kind").and_then(Value::as_str).and_then(ColumnKind::parse).ok_or_else(bad_columns)?;
        columns.push(TraceColumn { name: name.to_owned(), kind });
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

fn meta<'c>(ch: &'c ChannelRecord, key: &str) -> Result<&'c str, TraceError> {
    ch.metadata.get(key).map(String::as_str).ok_or_else(|| {
        TraceError::new(format!("channel {}", ch.topic), format!("metadata `{key}` is missing"), HELP_READ)
    })
}

fn meta_number<T: std::str::FromStr>(ch: &ChannelRecord, key: &str) -> Result<T, TraceError> {
    let text = meta(ch, key)?;
    text.parse().map_err(|_| {
        TraceError::new(
            format!("channel {}", ch.topic),
            format!("metadata `{key}` = `{text}` is not a whole number"),
            HELP_READ,
        )
    })
}
