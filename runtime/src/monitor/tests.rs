use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};

use super::*;
use crate::trace::{ColumnKind, LayoutLayer, TraceColumn, TraceLayout, TraceRecorder};

fn layout() -> TraceLayout {
    let col = |name: &str, kind| TraceColumn { name: name.into(), kind };
    TraceLayout {
        program: "demo".into(),
        base_period_us: 12_000,
        layers: vec![LayoutLayer {
            path: "robot/soccer".into(),
            period_ticks: 2,
            columns: vec![
                col("Kick", ColumnKind::Activation),
                col("Search", ColumnKind::Activation),
                col("desired.Kick", ColumnKind::DesiredActivation),
                col("desired.Search", ColumnKind::DesiredActivation),
                col("walk", ColumnKind::Actuator),
            ],
        }],
    }
}

const GRAPH: &str = r#"[{"path":"robot/soccer","behaviors":["Kick","Search"],"groups":[],"chains":[[0,1]]}]"#;

fn get(addr: SocketAddr, request: &str) -> (String, String) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.write_all(request.as_bytes()).expect("send");
    let mut text = String::new();
    s.read_to_string(&mut text).expect("answer");
    let (head, body) = text.split_once("\r\n\r\n").expect("a head and a body");
    (head.to_string(), body.to_string())
}

/// A monitor that has seen one table with rows up to tick 4.
fn running() -> (Monitor, MonitorSink) {
    let (monitor, mut sink) = Monitor::start("127.0.0.1:0".parse().unwrap(), vec![Some(GRAPH)]).expect("start");
    let mut rec = TraceRecorder::with_layout(layout(), 8).expect("recorder");
    rec.row(0, 2).copy_from_slice(&[0.0, 1.0, 0.0, 1.0, 0.1]);
    rec.row(0, 4).copy_from_slice(&[0.75, 0.0, 0.75, 0.9, f64::NAN]);
    sink.add_table(&rec).unwrap();
    sink.write_rows(0, &rec).unwrap();
    (monitor, sink)
}

#[test]
fn serves_the_page_the_structure_and_the_newest_row() {
    let (monitor, mut sink) = running();
    let (head, page) = get(monitor.local_addr(), "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert!(head.starts_with("HTTP/1.1 200 OK") && head.contains("text/html"), "{head}");
    assert!(page.contains("nbh monitor") && page.contains("fetch(\"/live\")"));

    let (_, structure) = get(monitor.local_addr(), "GET /structure HTTP/1.1\r\n\r\n");
    let s: serde_json::Value = serde_json::from_str(&structure).expect("JSON");
    let table = &s["tables"][0];
    assert_eq!(table["program"], "demo");
    assert_eq!(table["base_period_us"], 12_000);
    assert_eq!(table["layers"][0]["path"], "robot/soccer");
    assert_eq!(table["layers"][0]["columns"][2]["name"], "desired.Kick");
    assert_eq!(table["layers"][0]["columns"][2]["kind"], "desired");
    assert_eq!(table["graph"][0]["chains"][0], serde_json::json!([0, 1]));

    let (_, live) = get(monitor.local_addr(), "GET /live?t=1 HTTP/1.1\r\n\r\n");
    let l: serde_json::Value = serde_json::from_str(&live).expect("JSON");
    assert_eq!(l["finished"], false);
    // The newest row, tick 4; the actuator's NaN (inactive) is null.
    assert_eq!(l["tables"][0][0]["tick"], 4);
    assert_eq!(l["tables"][0][0]["values"], serde_json::json!([0.75, 0.0, 0.75, 0.9, null]));

    sink.finish().unwrap();
    let (_, live) = get(monitor.local_addr(), "GET /live HTTP/1.1\r\n\r\n");
    assert!(live.contains("\"finished\":true"), "{live}");
    assert!(monitor.served() >= 4);
}

#[test]
fn bad_requests_get_an_error_status_and_the_server_goes_on() {
    let (monitor, _sink) = running();
    let addr = monitor.local_addr();
    assert!(get(addr, "POST / HTTP/1.1\r\n\r\n").0.starts_with("HTTP/1.1 405"));
    assert!(get(addr, "GET /nothing HTTP/1.1\r\n\r\n").0.starts_with("HTTP/1.1 404"));
    // Over the 8 KiB limit, without an end: the server reads it all and refuses it.
    let huge = format!("GET / HTTP/1.1\r\nX: {}", "a".repeat(8_700 - 18));
    let mut s = TcpStream::connect(addr).unwrap();
    s.write_all(huge.as_bytes()).unwrap();
    let mut answer = String::new();
    let _ = s.read_to_string(&mut answer);
    assert!(answer.starts_with("HTTP/1.1 431"), "{answer}");
    // A client that says nothing is dropped after the timeout, with an answer.
    let mut silent = TcpStream::connect(addr).unwrap();
    let mut answer = String::new();
    silent.read_to_string(&mut answer).unwrap();
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(get(addr, "GET /live HTTP/1.1\r\n\r\n").0.starts_with("HTTP/1.1 200"));
}

#[test]
fn refuses_a_graph_that_is_not_json_and_an_address_in_use() {
    let e = Monitor::start("127.0.0.1:0".parse().unwrap(), vec![Some("{nope")]).err().expect("refused");
    assert!(e.contains("table 0") && e.contains("not JSON"), "{e}");
    let (first, _sink) = Monitor::start("127.0.0.1:0".parse().unwrap(), vec![]).unwrap();
    let e = Monitor::start(first.local_addr(), vec![]).err().expect("address in use");
    assert!(e.contains("cannot listen") && e.contains("127.0.0.1:0"), "{e}");
}

#[test]
fn rows_for_an_unknown_table_are_an_error() {
    let (_monitor, mut sink) = running();
    let rec = TraceRecorder::with_layout(layout(), 8).unwrap();
    let e = sink.write_rows(3, &rec).expect_err("unknown table");
    assert!(e.to_string().contains("table 3"), "{e}");
}
