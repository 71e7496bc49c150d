//! A live view of running programs in a web browser, like the paper's Fig. 5 in motion: each
//! layer's behaviors with their activations, the inhibition edges in effect and the actuator
//! values (`nbh match --monitor`, `nbh run --monitor`).
//!
//! [`Monitor::start`] binds a TCP listener and serves, from its own thread, a page (`/`), the
//! structure of what is monitored (`/structure`: every trace table's layers and columns and, where
//! known, the layer's inhibition as `nbh_compiler::graph::live` writes it) and the newest values
//! (`/live`). The values arrive through a [`MonitorSink`], a [`TraceSink`]: put it into the trace
//! stream of the run (alone or next to an MCAP or CSV sink), whose recorders hand it their slabs;
//! it keeps the last row of every layer.
//!
//! Guarantees: the control loop never waits on a browser (the sink only copies the last rows
//! under a lock that requests hold for the time of a copy; the server runs on its own thread);
//! requests are bounded (headers ≤ 8 KiB, read and write timeouts, one at a time, `GET` only) and
//! answered with an error status when malformed; non-finite values are sent as `null`; dropping the
//! [`Monitor`] stops and joins its thread.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use serde::Serialize;

use crate::trace::{TraceError, TraceSink, TraceTable};

/// The page, self-contained (no network access besides this server).
const PAGE: &str = include_str!("page.html");
/// Longest request head accepted.
const MAX_HEAD: usize = 8 << 10;
/// How long a client may take to send its request or to take the answer.
const CLIENT_TIMEOUT: Duration = Duration::from_secs(2);
/// How often the idle server looks for a new connection or the stop flag.
const POLL: Duration = Duration::from_millis(20);

/// A running monitor server.
pub struct Monitor {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    served: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

/// What the monitor shows, shared by the sink and the server.
#[derive(Default)]
struct Live {
    tables: Vec<TableLive>,
    /// Per table index, the inhibition structure (JSON) if known.
    graphs: Vec<Option<serde_json::Value>>,
    finished: bool,
}

#[derive(Serialize)]
struct TableLive {
    program: String,
    base_period_us: u64,
    layers: Vec<LayerLive>,
}

#[derive(Serialize)]
struct LayerLive {
    path: String,
    period_ticks: u32,
    columns: Vec<ColumnLive>,
    #[serde(skip)]
    tick: Option<u64>,
    #[serde(skip)]
    values: Vec<f64>,
}

#[derive(Serialize)]
struct ColumnLive {
    name: String,
    kind: &'static str,
}

/// The trace sink that feeds a [`Monitor`] (see the module docs).
pub struct MonitorSink {
    live: Arc<Mutex<Live>>,
}

fn lock(live: &Mutex<Live>) -> MutexGuard<'_, Live> {
    // A panic while holding the lock leaves plain data behind: keep showing it.
    live.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Monitor {
    /// Binds `addr` and starts serving. `graphs[i]` is the inhibition structure of the `i`-th
    /// trace table the sink will see (JSON from `nbh_compiler::graph::live`; `None`: unknown,
    /// e.g. the world's table). Fails if the address cannot be bound or a graph is not JSON.
    pub fn start(addr: SocketAddr, graphs: Vec<Option<&str>>) -> Result<(Monitor, MonitorSink), String> {
        let graphs = graphs
            .into_iter()
            .enumerate()
            .map(|(i, g)| {
                g.map(|text| {
                    serde_json::from_str(text)
                        .map_err(|e| format!("the inhibition graph of table {i} is not JSON: {e}"))
                })
                .transpose()
            })
            .collect::<Result<Vec<_>, String>>()?;
        let listener = TcpListener::bind(addr).map_err(|e| {
            format!("cannot listen on {addr} for the monitor: {e} (choose another port, e.g. `--monitor 127.0.0.1:0` for any free one)")
        })?;
        let addr = listener.local_addr().map_err(|e| format!("the monitor's socket has no address: {e}"))?;
        listener.set_nonblocking(true).map_err(|e| format!("cannot set up the monitor's socket: {e}"))?;
        let live = Arc::new(Mutex::new(Live { graphs, ..Live::default() }));
        let stop = Arc::new(AtomicBool::new(false));
        let served = Arc::new(AtomicU64::new(0));
        let thread = {
            let (live, stop, served) = (Arc::clone(&live), Arc::clone(&stop), Arc::clone(&served));
            std::thread::Builder::new()
                .name("nbh-monitor".into())
                .spawn(move || serve(&listener, &live, &stop, &served))
                .map_err(|e| format!("cannot start the monitor's thread: {e}"))?
        };
        Ok((Monitor { addr, stop, served, thread: Some(thread) }, MonitorSink { live }))
    }

    /// The address it listens on (with the port chosen when `addr` had port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address, for the user.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Requests taken so far (each is answered, with an error status if it is malformed).
    pub fn served(&self) -> u64 {
        self.served.load(Ordering::Relaxed)
    }
}

impl Drop for Monitor {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl TraceSink for MonitorSink {
    fn add_table(&mut self, table: &dyn TraceTable) -> Result<(), TraceError> {
        let layers = (0..table.layer_count())
            .map(|l| LayerLive {
                path: table.layer_path(l).to_string(),
                period_ticks: table.layer_period_ticks(l),
                columns: (0..table.column_count(l))
                    .map(|c| {
                        let (name, kind) = table.column(l, c);
                        ColumnLive { name: name.to_string(), kind: kind.as_str() }
                    })
                    .collect(),
                tick: None,
                values: vec![f64::NAN; table.column_count(l)],
            })
            .collect();
        let entry = TableLive { program: table.program().to_string(), base_period_us: table.base_period_us(), layers };
        lock(&self.live).tables.push(entry);
        Ok(())
    }

    fn write_rows(&mut self, table: usize, rows: &dyn TraceTable) -> Result<(), TraceError> {
        let mut live = lock(&self.live);
        let Some(entry) = live.tables.get_mut(table) else {
            return Err(TraceError::new(
                "monitor",
                format!("rows for table {table}, which was never added"),
                "add the table first",
            ));
        };
        for (l, layer) in entry.layers.iter_mut().enumerate().take(rows.layer_count()) {
            if let Some(last) = rows.row_count(l).checked_sub(1) {
                let (tick, values) = rows.row_at(l, last);
                layer.tick = Some(tick);
                let n = values.len().min(layer.values.len());
                layer.values[..n].copy_from_slice(&values[..n]);
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), TraceError> {
        lock(&self.live).finished = true;
        Ok(())
    }
}

fn serve(listener: &TcpListener, live: &Mutex<Live>, stop: &AtomicBool, served: &AtomicU64) {
    while !stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, _)) => {
                // Counted before the answer: a client that has its answer sees itself counted.
                served.fetch_add(1, Ordering::Relaxed);
                // A client that misbehaves only loses its own answer.
                let _ = answer(stream, live);
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => std::thread::sleep(POLL),
            Err(_) => std::thread::sleep(POLL),
        }
    }
}

/// Reads one request and writes its answer.
fn answer(mut stream: TcpStream, live: &Mutex<Live>) -> io::Result<()> {
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(CLIENT_TIMEOUT))?;
    stream.set_write_timeout(Some(CLIENT_TIMEOUT))?;
    let (status, kind, body) = match read_head(&mut stream) {
        Ok(head) => route(&head, live),
        Err(status) => (status, "text/plain; charset=utf-8", status.to_string()),
    };
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    stream.write_all(body.as_bytes())?;
    stream.flush()
}

/// The request head up to the blank line, or the status that refuses it.
fn read_head(stream: &mut TcpStream) -> Result<String, &'static str> {
    let mut head = Vec::with_capacity(512);
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        if head.len() > MAX_HEAD {
            return Err("431 Request Header Fields Too Large");
        }
        match stream.read(&mut buf) {
            Ok(0) => return Err("400 Bad Request"),
            Ok(n) => head.extend_from_slice(&buf[..n]),
            Err(_) => return Err("408 Request Timeout"),
        }
    }
    String::from_utf8(head).map_err(|_| "400 Bad Request")
}

fn route(head: &str, live: &Mutex<Live>) -> (&'static str, &'static str, String) {
    let mut words = head.lines().next().unwrap_or("").split(' ');
    let (method, target) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
    if method != "GET" {
        return ("405 Method Not Allowed", "text/plain; charset=utf-8", "only GET is served\n".into());
    }
    let path = target.split('?').next().unwrap_or("");
    match path {
        "/" | "/index.html" => ("200 OK", "text/html; charset=utf-8", PAGE.to_string()),
        "/structure" => ("200 OK", "application/json", structure_json(&lock(live))),
        "/live" => ("200 OK", "application/json", live_json(&lock(live))),
        _ => ("404 Not Found", "text/plain; charset=utf-8", format!("nothing at {path}; the page is at /\n")),
    }
}

fn structure_json(live: &Live) -> String {
    #[derive(Serialize)]
    struct Table<'a> {
        #[serde(flatten)]
        table: &'a TableLive,
        graph: Option<&'a serde_json::Value>,
    }
    let tables: Vec<Table<'_>> = live
        .tables
        .iter()
        .enumerate()
        .map(|(i, table)| Table { table, graph: live.graphs.get(i).and_then(Option::as_ref) })
        .collect();
    serde_json::json!({ "tables": tables }).to_string()
}

fn live_json(live: &Live) -> String {
    #[derive(Serialize)]
    struct Layer {
        tick: Option<u64>,
        values: Vec<Option<f64>>,
    }
    let tables: Vec<Vec<Layer>> = live
        .tables
        .iter()
        .map(|t| {
            t.layers
                .iter()
                .map(|l| Layer { tick: l.tick, values: l.values.iter().map(|v| v.is_finite().then_some(*v)).collect() })
                .collect()
        })
        .collect();
    serde_json::json!({ "finished": live.finished, "tables": tables }).to_string()
}

#[cfg(test)]
mod tests;
