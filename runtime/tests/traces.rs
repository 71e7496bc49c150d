//! Trace export and import: determinism, exact round trips, and clear errors on bad files.

use std::io::Cursor;

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::trace::{
    Column, ColumnKind, LayerSchema, Trace, TraceRecorder, TraceSchema, TraceTable, read_csv, read_mcap, read_trace,
    write_csv, write_mcap,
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

/// Every value of two tables, bit for bit (NaN included).
fn assert_same_rows(a: &impl TraceTable, b: &impl TraceTable) {
    assert_eq!(a.layer_count(), b.layer_count());
    for l in 0..a.layer_count() {
        assert_eq!(a.layer_path(l), b.layer_path(l));
        assert_eq!(a.layer_period_ticks(l), b.layer_period_ticks(l));
        assert_eq!(a.row_count(l), b.row_count(l), "layer {l}");
        for r in 0..a.row_count(l) {
            let ((ta, va), (tb, vb)) = (a.row_at(l, r), b.row_at(l, r));
            assert_eq!(ta, tb);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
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

#[test]
fn mcap_messages_are_json_with_logical_time() {
    let rec = record(4, 10);
    let bytes = mcap_bytes(&rec);
    let mut seen = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        let json: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let tick = json["tick"].as_u64().unwrap();
        assert_eq!(m.log_time, tick * 12_000_000);
        seen.push((m.channel.topic.clone(), tick, json["t"].as_f64().unwrap()));
    }
    let skills = "/behavior/player/body/skills".to_string();
    let soccer = "/behavior/player/soccer".to_string();
    assert_eq!(
        seen,
        [
            (skills.clone(), 0, 0.0),
            (soccer.clone(), 0, 0.0),
            (skills.clone(), 1, 0.012),
            (skills.clone(), 2, 0.024),
            (soccer, 2, 0.024),
            (skills, 3, 0.036),
        ]
    );
    let text = String::from_utf8_lossy(&bytes);
    // Columns in order, dotted names nested (`desired.X` under "desired", `walk.x` under "walk").
    let first_soccer = r#"{"tick":0,"t":0.0,"SearchBall":1.0,"WalkToBall":0.0,"KickBall":0.0,"desired":{"SearchBall":1.0,"WalkToBall":0.0,"KickBall":0.0},"gait":{"x":0.0,"theta":0.2},"kick":0.0,"fallen":0.0}"#;
    assert!(text.contains(first_soccer), "message layout");
    assert!(text.contains(r#""walk":{"x":0.0,"y":0.0,"theta":0.2}}"#), "message layout");
    // The schema nests the same way.
    assert!(text.contains(r#""desired":{"properties":{"KickBall":{"description":"desired","type":["number","null"]}"#));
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
    // MCAP: non-finite → null → NaN.
    let back = read_mcap(&mcap_bytes(&rec)).unwrap();
    let l = &back.layers[0];
    assert_eq!(l.ticks, [0, 3, 6]);
    assert!(l.values[0].is_nan() && l.values[2].is_nan() && l.values[5].is_nan());
    assert_eq!((l.values[1], l.values[3], l.values[4]), (1e-300, -0.1, 0.1 + 0.2));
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
    assert!(e.to_string().contains("channel /camera: topic is not `/behavior/<layer>`"), "{e}");
}
