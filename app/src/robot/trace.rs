//! What a robot process records of its program: the live monitor (`nbh robot --monitor ADDR`,
//! docs/robot.md §6) and the trace files (`[trace]` or `--mcap`/`--csv`, docs/robot.md §7), all
//! from one trace stream, as `nbh match --mcap --monitor` records a match.
//!
//! The monitor is the runtime's monitor server (`nbh_runtime::monitor`, docs/runtime.md §7) with
//! the team's inhibition graphs (`nbh_app::monitor::team_graph`); the files are the runtime's MCAP
//! and CSV sinks, each written to a temporary file next to its path and renamed when the robot
//! stops (`AtomicFile`).
//!
//! Guarantees: the files are created before the body is opened, so a path that cannot be written
//! stops the robot before it touches the bus; the control loop never waits on a browser or a
//! disk (rows go to the stream's writer thread in slabs; recording a row allocates nothing); the
//! trace is finished on every way out of the loop that the process survives, a failing body
//! included, so the rows up to the failure are kept, complete; a robot killed outright leaves no
//! file that looks complete (only the temporary one).

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use nbh_app::monitor::team_graph;
use nbh_app::teams::TeamName;
use nbh_runtime::monitor::{Monitor, MonitorSink};
use nbh_runtime::output::AtomicFile;
use nbh_runtime::trace::{
    CsvSink, DEFAULT_SLAB_TICKS, McapOptions, McapSink, TraceLayout, TraceRecorder, TraceSchema, TraceStream,
};

use super::config::TraceConfig;

/// Ticks per slab with the monitor on: 48 ms of rows, about 20 updates a second (as `nbh match
/// --monitor`). Without it, slabs of [`DEFAULT_SLAB_TICKS`].
pub const MONITOR_SLAB_TICKS: u64 = 4;

/// Every output of one robot's trace, as one sink.
type RobotSink = (Option<McapSink<AtomicFile>>, Option<CsvSink<AtomicFile>>, Option<MonitorSink>);

pub struct RobotTrace {
    monitor: Option<Monitor>,
    stream: TraceStream<RobotSink>,
    recorder: TraceRecorder,
    files: TraceConfig,
}

impl RobotTrace {
    /// Creates the files of `files` and serves the monitor on `monitor`, for `team`'s program
    /// (`schema`); `None` when nothing is asked for.
    pub fn start(
        files: &TraceConfig,
        monitor: Option<SocketAddr>,
        team: TeamName,
        schema: &'static TraceSchema,
    ) -> Result<Option<RobotTrace>, String> {
        if files.mcap.is_none() && files.csv.is_none() && monitor.is_none() {
            return Ok(None);
        }
        let open =
            |path: &Option<PathBuf>| path.as_deref().map(AtomicFile::create).transpose().map_err(|e| e.to_string());
        let (mcap, csv) = (open(&files.mcap)?, open(&files.csv)?);
        let mcap = mcap
            .map(|file| McapSink::new(file, schema.program, McapOptions::default()))
            .transpose()
            .map_err(|e| e.to_string())?;
        let (monitor, monitor_sink) = match monitor {
            Some(addr) => {
                let (m, sink) = Monitor::start(addr, vec![team_graph(team)])?;
                (Some(m), Some(sink))
            }
            None => (None, None),
        };
        let slab_ticks = if monitor.is_some() { MONITOR_SLAB_TICKS } else { DEFAULT_SLAB_TICKS };
        let sink: RobotSink = (mcap, csv.map(CsvSink::new), monitor_sink);
        let stream = TraceStream::with_slab_ticks(sink, slab_ticks).map_err(|e| e.to_string())?;
        let recorder = stream.recorder(TraceLayout::from_schema(schema)).map_err(|e| e.to_string())?;
        // Said once the monitor has the program's table, so a page opened at once shows it.
        if let Some(m) = &monitor {
            println!("monitor: {} (open it in a web browser)", m.url());
        }
        Ok(Some(RobotTrace { monitor, stream, recorder, files: files.clone() }))
    }

    /// The recorder the program's tick writes its rows into.
    pub fn recorder(&mut self) -> &mut TraceRecorder {
        &mut self.recorder
    }

    /// Hands the last rows to the outputs: the monitor shows the run as finished and stops, the
    /// files are completed and renamed into place. Says what it wrote.
    pub fn finish(self) -> Result<(), String> {
        let served = self.monitor.as_ref().map(Monitor::served);
        let (mcap, csv, _) = self.stream.finish([self.recorder]).map_err(|e| format!("the trace: {e}"))?;
        if let Some(served) = served {
            println!("monitor: answered {served} requests");
        }
        let wrote = |path: &Option<PathBuf>| println!("wrote {}", path.as_deref().unwrap_or(Path::new("")).display());
        if let Some(sink) = mcap {
            sink.into_inner().commit().map_err(|e| e.to_string())?;
            wrote(&self.files.mcap);
        }
        if let Some(sink) = csv {
            sink.into_inner().commit().map_err(|e| e.to_string())?;
            wrote(&self.files.csv);
        }
        Ok(())
    }
}
