//! Trace export and import: determinism, exact round trips, and clear errors on bad files.

use std::io::{Cursor, Seek, SeekFrom, Write};

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::trace::{
    Column, ColumnKind, CsvSink, LayerSchema, McapOptions, McapSink, MemorySink, Trace, TraceLayout, TraceRecorder,
    TraceSchema, TraceStream, TraceTable, read_csv, read_mcap, read_trace, stored_bits, write_csv, write_mcap,
};

fn record(ticks: u64, capacity: u64) -> TraceRecorder {
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, capacity).unwrap();
    let mut plant = DemoPlant::new();
    VirtualClock::new().run(&mut DemoProgram::new(), &mut plant, ticks, Some(&mut rec));
    rec
}

fn mcap_bytes(t: &impl TraceTable) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    write_mcap(t, &mut out).unwrap();
    out.into_inner()
}

fn csv_bytes(t: &impl TraceTable) -> Vec<u8> {
    let mut out = Vec::new();
    write_csv(t, &mut out).unwrap();
    out
}

/// Every value of two tables, bit for bit as a trace file stores them (every NaN as the one NaN,
/// see `stored_bits`).
fn assert_same_rows(a: &impl TraceTable, b: &impl TraceTable) {
    assert_eq!(a.layer_count(), b.layer_count());
    for l in 0..a.layer_count() {
        assert_eq!(a.layer_path(l), b.layer_path(l));
        assert_eq!(a.layer_period_ticks(l), b.layer_period_ticks(l));
        assert_eq!(a.column_count(l), b.column_count(l));
        for c in 0..a.column_count(l) {
            assert_eq!(a.column(l, c), b.column(l, c));
        }
        assert_eq!(a.row_count(l), b.row_count(l), "layer {l}");
        for r in 0..a.row_count(l) {
            let ((ta, va), (tb, vb)) = (a.row_at(l, r), b.row_at(l, r));
            assert_eq!(ta, tb);
            let bits = |v: &[f64]| v.iter().copied().map(stored_bits).collect::<Vec<_>>();
            assert_eq!(bits(va), bits(vb), "layer {l} row {r}");
        }
    }
}

#[test]
fn same_rows_give_byte_identical_mcap_and_csv() {
    let (a, b) = (record(300, 1000), record(300, 1000));
    assert_eq!(mcap_bytes(&a), mcap_bytes(&b));
    assert_eq!(csv_bytes(&a), csv_bytes(&b));
    // And a copy of the rows (not the recorder itself) gives the same bytes again.
    assert_eq!(mcap_bytes(&Trace::from_table(&a)), mcap_bytes(&a));
}

#[test]
fn mcap_round_trip_is_exact() {
    let rec = record(400, 250); // the ring drops the oldest rows: dropped counts survive too
    let bytes = mcap_bytes(&rec);
    let back = read_mcap(&bytes).unwrap();
    assert_eq!(back.program, "demo");
    assert_eq!(back.base_period_us, 12_000);
    assert_eq!(back.layers[0].dropped, 150);
    assert_eq!(back.layers[1].dropped, 75);
    assert_eq!(back.layers[1].columns[0].kind, ColumnKind::Activation);
    assert_same_rows(&rec, &back);
    assert_eq!(mcap_bytes(&back), bytes, "re-export reproduces the file");
}

/// An independent reader of the `ros2msg` schemas and CDR messages nbh writes (not the
/// writer's code): parses the schema text, then decodes XCDR1 little endian field by field with
/// CDR's alignment rules (each primitive aligned to its size, counted from after the 4-byte
/// encapsulation header).
mod ros2 {
    use std::collections::BTreeMap;

    #[derive(Clone, Debug, PartialEq)]
    pub enum Value {
        U64(u64),
        F64(f64),
        Array(Vec<Value>),
        Message(Vec<(String, Value)>),
    }

    /// Message definitions by name ("" for the top level): (type, array length, field name).
    pub struct Schema(BTreeMap<String, Vec<(String, Option<usize>, String)>>);

    pub fn parse(text: &str) -> Schema {
        let mut defs = BTreeMap::new();
        let mut name = String::new();
        let mut fields = Vec::new();
        for line in text.lines() {
            let line = line.split('#').next().unwrap().trim();
            if line.is_empty() {
                continue;
            }
            if line.chars().all(|c| c == '=') {
                defs.insert(std::mem::take(&mut name), std::mem::take(&mut fields));
                continue;
            }
            if let Some(msg) = line.strip_prefix("MSG: ") {
                name = msg.to_owned();
                continue;
            }
            let (ty, field) = line.split_once(' ').unwrap();
            let (ty, len) = match ty.split_once('[') {
                Some((t, n)) => (t, Some(n.trim_end_matches(']').parse().unwrap())),
                None => (ty, None),
            };
            fields.push((ty.to_owned(), len, field.trim().to_owned()));
        }
        defs.insert(name, fields);
        Schema(defs)
    }

    impl Schema {
        pub fn decode(&self, data: &[u8]) -> Value {
            assert_eq!(&data[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
            let mut pos = 0;
            let v = self.message("", &data[4..], &mut pos);
            assert_eq!(pos, data.len() - 4, "the whole message is read");
            v
        }

        fn message(&self, name: &str, data: &[u8], pos: &mut usize) -> Value {
            let mut out = Vec::new();
            for (ty, len, field) in &self.0[name] {
                let one = |pos: &mut usize| -> Value {
                    match ty.as_str() {
                        "uint64" | "float64" => {
                            *pos = pos.next_multiple_of(8);
                            let bytes: [u8; 8] = data[*pos..*pos + 8].try_into().unwrap();
                            *pos += 8;
                            if ty == "uint64" {
                                Value::U64(u64::from_le_bytes(bytes))
                            } else {
                                Value::F64(f64::from_le_bytes(bytes))
                            }
                        }
                        nested => self.message(nested, data, pos),
                    }
                };
                let v = match len {
                    Some(n) => Value::Array((0..*n).map(|_| one(pos)).collect()),
                    None => one(pos),
                };
                out.push((field.clone(), v));
            }
            Value::Message(out)
        }
    }
}

#[test]
fn mcap_is_indexed_zstd_cdr_that_an_independent_decoder_reads() {
    let rec = record(2_100, 3_000);
    let bytes = mcap_bytes(&rec);
    // The `mcap` crate's reader: summary, chunk indexes, compression, schema and message encodings.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    assert_eq!(summary.chunk_indexes.len(), 3, "one chunk per span of CHUNK_TICKS");
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd" && c.message_index_length > 0));
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, 2_100, "one message per tick (the demo's layers step at ticks 0, 1, 2, ...)");
    let channel = summary.channels.values().next().unwrap();
    assert_eq!((channel.topic.as_str(), channel.message_encoding.as_str()), ("/behavior/player", "cdr"));
    let schema = channel.schema.as_ref().unwrap();
    assert_eq!((schema.name.as_str(), schema.encoding.as_str()), ("nbh_trace/msg/Player", "ros2msg"));
    let text = std::str::from_utf8(&schema.data).unwrap();
    let parsed = ros2::parse(text);
    // Every field name follows ROS 2's (and Foxglove's) rule `^[a-z](_?[a-z0-9]+)*$`.
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.starts_with('=') && !l.starts_with("MSG:")) {
        let field = line.split('#').next().unwrap().split_whitespace().nth(1).unwrap();
        let legal = field.starts_with(|c: char| c.is_ascii_lowercase())
            && field
                .split('_')
                .all(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit()));
        assert!(legal, "field `{field}` in {text}");
    }
    assert!(text.contains("nbh_trace/Soccer soccer # soccer\n"), "{text}");
    assert!(text.contains("float64 desired_kick_ball # desired.KickBall (desired)\n"), "{text}");
    // Each message, decoded independently: the tick, which layers stepped, and every layer's
    // current row (held while a layer does not step), equal to the recorder's rows bit for bit.
    let mut rows = [0_usize; 2];
    let mut held: [Vec<u64>; 2] = [Vec::new(), Vec::new()];
    let mut count = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let ros2::Value::Message(fields) = parsed.decode(&m.data) else { panic!() };
        let ros2::Value::U64(tick) = fields[0].1 else { panic!() };
        assert_eq!(m.log_time, tick * 12_000_000, "log time is logical time");
        let ros2::Value::Array(ref mask) = fields[1].1 else { panic!() };
        let ros2::Value::U64(mask) = mask[0] else { panic!() };
        assert_eq!(fields[2].0, "body_skills");
        for l in 0..2 {
            let ros2::Value::Message(ref layer) = fields[2 + l].1 else { panic!() };
            let values: Vec<u64> =
                layer.iter().map(|(_, v)| if let ros2::Value::F64(x) = v { x.to_bits() } else { panic!() }).collect();
            if mask & (1 << l) != 0 {
                let (t, expected) = rec.row_at(l, rows[l]);
                assert_eq!(t, tick);
                assert_eq!(values, expected.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), "layer {l} tick {tick}");
                rows[l] += 1;
                held[l] = values;
            } else {
                assert_eq!(values, held[l], "a layer that did not step holds its row");
            }
        }
        count += 1;
    }
    assert_eq!((count, rows), (2_100, [2_100, 1_050]));
}

/// Without compression, nbh's own MCAP writer gives exactly the bytes of the `mcap` crate's writer
/// fed the same records: header, schema and channel records in the next chunk, chunks with their
/// CRCs, message indexes, data-end CRC, summary (schemas, channels, statistics, chunk indexes),
/// summary offsets and footer CRC. (Compressed chunks differ only in their zstd frames.)
#[test]
fn the_mcap_writer_writes_what_the_mcap_crate_writes() {
    let stored = McapOptions { zstd_level: 0 };
    let stream = TraceStream::new(McapSink::new(Cursor::new(Vec::new()), "demo", stored).unwrap()).unwrap();
    let layout = || TraceLayout::from_schema(&DEMO_SCHEMA);
    let (mut a, mut b) =
        (stream.recorder(layout().under("home1")).unwrap(), stream.recorder(layout().under("away1")).unwrap());
    let (mut pa, mut pb) = (DemoPlant::new(), DemoPlant::new());
    let (mut ca, mut cb) = (VirtualClock::new(), VirtualClock::new());
    let (mut da, mut db) = (DemoProgram::new(), DemoProgram::new());
    for _ in 0..3 {
        ca.run(&mut da, &mut pa, 800, Some(&mut a));
        cb.run(&mut db, &mut pb, 500, Some(&mut b));
    }
    let ours = stream.finish([a, b]).unwrap().into_inner().into_inner();

    let mut theirs = Cursor::new(Vec::new());
    let mut writer = mcap::WriteOptions::new()
        .library(concat!("nbh-runtime ", env!("CARGO_PKG_VERSION")))
        .profile("")
        .compression(None)
        .chunk_size(None)
        .create(&mut theirs)
        .unwrap();
    let (mut chunks, mut messages) = (0, 0);
    for record in mcap::read::LinearReader::new(&ours).unwrap() {
        let mcap::records::Record::Chunk { header, data } = record.unwrap() else { continue };
        for inner in mcap::read::ChunkReader::new(header, &data).unwrap() {
            match inner.unwrap() {
                mcap::records::Record::Schema { header, data } => {
                    assert_eq!(writer.add_schema(&header.name, &header.encoding, &data).unwrap(), header.id);
                }
                mcap::records::Record::Channel(c) => {
                    let id = writer.add_channel(c.schema_id, &c.topic, &c.message_encoding, &c.metadata).unwrap();
                    assert_eq!(id, c.id);
                }
                mcap::records::Record::Message { header, data } => {
                    writer.write_to_known_channel(&header, &data).unwrap();
                    messages += 1;
                }
                other => panic!("a chunk holds a {other:?}"),
            }
        }
        // Our chunks end where the crate's writer is told to end them.
        writer.flush().unwrap();
        chunks += 1;
    }
    writer.finish().unwrap();
    drop(writer);
    // A chunk ends where a slab of another span of 1,024 ticks arrives. a and b take turns of 800
    // and 500 ticks, so their slabs of 256 arrive out of step: {a0-a3, b0}, {a4, a5}, {b1, b2},
    // {a6, a7}, {a8}, {b3}, {b4}, then at the end {a9}, {b5}. (A match's recorders step together:
    // one chunk per span.)
    const CHUNKS: usize = 9;
    assert_eq!((chunks, messages), (CHUNKS, 3_900), "one message per tick");
    assert_eq!(ours, theirs.into_inner());
}

static ODD: TraceSchema = TraceSchema {
    program: "odd",
    base_period_us: 8_000,
    layers: &[LayerSchema {
        path: "a/b",
        period_ticks: 3,
        columns: &[Column { name: "x", kind: ColumnKind::Sensor }, Column { name: "y\\z", kind: ColumnKind::Target }],
    }],
};

#[test]
fn non_finite_values_survive_as_documented() {
    let mut rec = TraceRecorder::new(&ODD, 30).unwrap();
    rec.row(0, 0).copy_from_slice(&[f64::NAN, 1e-300]);
    rec.row(0, 3).copy_from_slice(&[f64::INFINITY, -0.1]);
    rec.row(0, 6)[0] = 0.1 + 0.2; // second column left unwritten: NaN
    rec.row(0, 9).copy_from_slice(&[f64::from_bits(0x7ff8_dead_beef_0001), -0.0]);
    rec.row(0, 12).copy_from_slice(&[-f64::NAN, f64::NEG_INFINITY]);
    // MCAP keeps every bit pattern (infinities, -0.0, subnormals) but a NaN's sign and payload:
    // every NaN reads back as `f64::NAN`; and the original names.
    let back = read_mcap(&mcap_bytes(&rec)).unwrap();
    assert_same_rows(&rec, &back);
    let l = &back.layers[0];
    assert_eq!(l.ticks, [0, 3, 6, 9, 12]);
    assert_eq!(l.values[6].to_bits(), f64::NAN.to_bits());
    assert_eq!(l.values[8].to_bits(), f64::NAN.to_bits());
    assert_eq!((l.values[7].to_bits(), l.values[9]), ((-0.0f64).to_bits(), f64::NEG_INFINITY));
    assert_eq!(l.columns[1].name, "y\\z");
    rec.clear();
    rec.row(0, 0).copy_from_slice(&[f64::NAN, 1e-300]);
    rec.row(0, 3).copy_from_slice(&[f64::INFINITY, -0.1]);
    rec.row(0, 6)[0] = 0.1 + 0.2;
    // CSV keeps NaN and inf as they are, and infers the periods.
    let csv = String::from_utf8(csv_bytes(&rec)).unwrap();
    assert_eq!(
        csv,
        "tick,t,a/b/x:sensor,a/b/y\\z:target\n0,0.0,NaN,1e-300\n3,0.024,inf,-0.1\n6,0.048,0.30000000000000004,NaN\n"
    );
    let back = read_csv(&csv).unwrap();
    assert_eq!((back.base_period_us, back.layers[0].period_ticks), (8_000, 3));
    assert_same_rows(&rec, &back);
}

#[test]
fn csv_round_trip_is_exact() {
    let rec = record(200, 1000);
    let csv = csv_bytes(&rec);
    let back = read_csv(std::str::from_utf8(&csv).unwrap()).unwrap();
    assert_same_rows(&rec, &back);
    assert_eq!(csv_bytes(&back), csv);
    let header = std::str::from_utf8(&csv).unwrap().lines().next().unwrap();
    assert!(header.starts_with("tick,t,player/body/skills/Walk:activation,"), "{header}");
}

#[test]
fn read_trace_detects_format_and_names_the_file() {
    let dir = std::env::temp_dir().join(format!("nbh-runtime-traces-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = record(50, 100);
    let (m, c, bad) = (dir.join("t.mcap"), dir.join("t.csv"), dir.join("bad.csv"));
    std::fs::write(&m, mcap_bytes(&rec)).unwrap();
    std::fs::write(&c, csv_bytes(&rec)).unwrap();
    std::fs::write(&bad, "tick,t,x\n").unwrap();
    assert_same_rows(&rec, &read_trace(&m).unwrap());
    let from_csv = read_trace(&c).unwrap();
    assert_eq!(from_csv.program, "t", "CSV has no program name: the file stem stands in");
    assert_same_rows(&rec, &from_csv);
    let e = read_trace(&bad).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: line 1, column 3", bad.display())), "{e}");
    let e = read_trace(&dir.join("missing.mcap")).unwrap_err().to_string();
    assert!(e.contains("cannot read the trace file"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn damaged_mcap_gives_errors_not_panics() {
    let bytes = mcap_bytes(&record(100, 200));
    // Truncated anywhere, or with a byte flipped: an error or a (partial) trace, never a panic.
    for cut in (0..bytes.len()).step_by(97) {
        let _ = read_mcap(&bytes[..cut]);
    }
    for i in (0..bytes.len()).step_by(53) {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        let _ = read_mcap(&b);
    }
    let e = read_mcap(b"not an mcap").unwrap_err();
    assert!(e.what.contains("not a readable MCAP file"), "{e}");
    assert!(e.help.contains("nbh"), "{e}");
    // A valid MCAP that is not an nbh trace says so.
    let mut out = Cursor::new(Vec::new());
    let mut w = mcap::Writer::new(&mut out).unwrap();
    let ch = w.add_channel(0, "/camera", "json", &Default::default()).unwrap();
    let header = mcap::records::MessageHeader { channel_id: ch, sequence: 0, log_time: 0, publish_time: 0 };
    w.write_to_known_channel(&header, b"{}").unwrap();
    w.finish().unwrap();
    drop(w);
    let e = read_mcap(&out.into_inner()).unwrap_err();
    assert!(e.to_string().contains("channel /camera: topic is not `/behavior/...`"), "{e}");
}

/// The demo program run for `ticks` ticks into a stream recorder of `stream`.
fn stream_demo<S: nbh_runtime::trace::TraceSink + Send + 'static>(
    stream: &TraceStream<S>,
    ticks: u64,
) -> TraceRecorder {
    let mut rec = stream.recorder(TraceLayout::from_schema(&DEMO_SCHEMA)).unwrap();
    let mut plant = DemoPlant::new();
    VirtualClock::new().run(&mut DemoProgram::new(), &mut plant, ticks, Some(&mut rec));
    rec
}

#[test]
fn streamed_traces_equal_the_whole_run_exported_at_once() {
    const TICKS: u64 = 2_000; // 8 slabs, the last one partial
    let whole = record(TICKS, TICKS);
    let sink = (
        McapSink::new(Cursor::new(Vec::new()), "demo", McapOptions::default()).unwrap(),
        (CsvSink::new(Vec::new()), MemorySink::new()),
    );
    let stream = TraceStream::new(sink).unwrap();
    let rec = stream_demo(&stream, TICKS);
    assert!(rec.len(0) < 256, "the recorder holds one slab, not the run");
    let (mcap, (csv, memory)) = stream.finish([rec]).unwrap();
    let streamed = mcap.into_inner().into_inner();
    assert_eq!(streamed, mcap_bytes(&whole), "streaming gives the bytes of a whole-run export");
    assert_eq!(csv.into_inner(), csv_bytes(&whole));
    let kept = memory.into_trace();
    assert_same_rows(&whole, &kept);
    assert_same_rows(&whole, &read_mcap(&streamed).unwrap());
}

/// A sink that counts the tables it was given, where the test can see the count.
struct CountTables(std::sync::Arc<std::sync::atomic::AtomicUsize>);

impl nbh_runtime::trace::TraceSink for CountTables {
    fn add_table(&mut self, _: &dyn TraceTable) -> Result<(), nbh_runtime::trace::TraceError> {
        // Slow, as a sink that takes a lock or writes a file can be: the recorder waits.
        std::thread::sleep(std::time::Duration::from_millis(20));
        self.0.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        Ok(())
    }
    fn write_rows(&mut self, _: usize, _: &dyn TraceTable) -> Result<(), nbh_runtime::trace::TraceError> {
        Ok(())
    }
    fn finish(&mut self) -> Result<(), nbh_runtime::trace::TraceError> {
        Ok(())
    }
}

#[test]
fn the_sink_has_a_recorders_table_when_the_recorder_is_made() {
    let count = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let stream = TraceStream::new(CountTables(std::sync::Arc::clone(&count))).unwrap();
    let a = stream.recorder(TraceLayout::from_schema(&DEMO_SCHEMA)).unwrap();
    // No waiting here: `recorder` returned after the writer passed the table on.
    assert_eq!(count.load(std::sync::atomic::Ordering::SeqCst), 1);
    let b = stream.recorder(TraceLayout::from_schema(&DEMO_SCHEMA).under("away1")).unwrap();
    assert_eq!(count.load(std::sync::atomic::Ordering::SeqCst), 2);
    stream.finish([a, b]).unwrap();
}

#[test]
fn several_recorders_share_one_stream_under_their_prefixes() {
    let stream = TraceStream::new(MemorySink::new()).unwrap();
    let layout = || TraceLayout::from_schema(&DEMO_SCHEMA);
    let mut a = stream.recorder(layout().under("home1")).unwrap();
    let mut b = stream.recorder(layout().under("away1")).unwrap();
    for tick in 0..1_000_u64 {
        a.row(0, tick).fill(tick as f64);
        b.row(1, tick).fill(-(tick as f64));
    }
    let trace = stream.finish([a, b]).unwrap().into_trace();
    let paths: Vec<&str> = trace.layers.iter().map(|l| l.path.as_str()).collect();
    assert_eq!(
        paths,
        ["home1/player/body/skills", "home1/player/soccer", "away1/player/body/skills", "away1/player/soccer"]
    );
    assert_eq!(
        (trace.layers[0].ticks.len(), trace.layers[1].ticks.len(), trace.layers[3].ticks.len()),
        (1000, 0, 1000)
    );
    assert_eq!(trace.layers[3].values[trace.layers[3].columns.len() * 999], -999.0);
    // Two tables on one topic cannot share an MCAP file.
    let stream =
        TraceStream::new(McapSink::new(Cursor::new(Vec::new()), "x", McapOptions::default()).unwrap()).unwrap();
    let (a, b) = (stream.recorder(layout()).unwrap(), stream.recorder(layout()).unwrap());
    let e = stream.finish([a, b]).err().unwrap();
    assert!(e.what.contains("share the topic /behavior/player"), "{e}");
}

/// A file that fails once `limit` bytes are written.
struct FailingFile {
    inner: Cursor<Vec<u8>>,
    limit: usize,
}

impl Write for FailingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.get_ref().len() + buf.len() > self.limit {
            return Err(std::io::Error::other("disk full"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for FailingFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn a_failing_sink_is_reported_by_finish_and_never_blocks_the_recorders() {
    let file = FailingFile { inner: Cursor::new(Vec::new()), limit: 20_000 };
    let stream = TraceStream::new(McapSink::new(file, "demo", McapOptions::default()).unwrap()).unwrap();
    // Far more slabs than the recorder owns: the writer keeps returning them after its error.
    let rec = stream_demo(&stream, 20_000);
    let e = stream.finish([rec]).err().unwrap().to_string();
    assert!(e.contains("cannot write the MCAP trace") && e.contains("disk full"), "{e}");
    // A recorder of another stream (or a ring recorder) is refused, and the stream still ends.
    let stream = TraceStream::new(MemorySink::new()).unwrap();
    let e = stream.finish([record(10, 10)]).err().unwrap();
    assert!(e.what.contains("does not belong to this stream"), "{e}");
}

/// Rows of two layers (the second every other tick) over `ticks`, by frames or by rows, into a
/// streamed recorder of `stream` or into `ring`; every fifth tick records layer 0 twice (a
/// frame then holds more rows than the layout has layers).
fn frames_or_rows(rec: &mut TraceRecorder, ticks: u64, frames: bool) {
    for tick in 0..ticks {
        let value = tick as f64;
        let twice = tick % 5 == 0;
        if frames {
            let mut frame = rec.frame(tick);
            frame.row(0).fill(value);
            if tick % 2 == 0 {
                frame.row(1).fill(-value);
            }
            if twice {
                frame.row(0).fill(value + 0.5);
            }
        } else {
            rec.row(0, tick).fill(value);
            if tick % 2 == 0 {
                rec.row(1, tick).fill(-value);
            }
            if twice {
                rec.row(0, tick).fill(value + 0.5);
            }
        }
    }
}

#[test]
fn a_frame_per_tick_records_what_a_row_per_layer_records() {
    const TICKS: u64 = 1_500; // six slabs of 256, the last one partial
    let streamed = |frames: bool| {
        let stream = TraceStream::new(MemorySink::new()).unwrap();
        let mut rec = stream.recorder(TraceLayout::from_schema(&DEMO_SCHEMA)).unwrap();
        frames_or_rows(&mut rec, TICKS, frames);
        stream.finish([rec]).unwrap().into_trace()
    };
    let (by_frames, by_rows) = (streamed(true), streamed(false));
    assert_same_rows(&by_rows, &by_frames);
    // 1,500 rows of layer 0 plus 300 repeated, 750 of layer 1; values in order.
    assert_eq!((by_frames.row_count(0), by_frames.row_count(1)), (1_800, 750));
    let (tick, repeated) = by_frames.row_at(0, 1);
    assert!(tick == 0 && repeated.iter().all(|&v| v == 0.5), "the repeat of tick 0: {repeated:?}");
    assert_eq!(by_frames.row_at(1, 749).0, 1_498);
    assert_eq!(by_frames.row_at(1, 749).1[0], -1_498.0);
    // A ring recorder takes frames too.
    let (mut ring_frames, mut ring_rows) =
        (TraceRecorder::new(&DEMO_SCHEMA, TICKS).unwrap(), TraceRecorder::new(&DEMO_SCHEMA, TICKS).unwrap());
    frames_or_rows(&mut ring_frames, 300, true);
    frames_or_rows(&mut ring_rows, 300, false);
    assert_same_rows(&ring_rows, &ring_frames);
    assert_same_rows(&ring_rows, &{
        let stream = TraceStream::new(MemorySink::new()).unwrap();
        let mut rec = stream.recorder(TraceLayout::from_schema(&DEMO_SCHEMA)).unwrap();
        frames_or_rows(&mut rec, 300, true);
        stream.finish([rec]).unwrap().into_trace()
    });
}
