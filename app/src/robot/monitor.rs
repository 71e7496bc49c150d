//! The live monitor of a robot process (`nbh robot --monitor ADDR`, docs/robot.md §6): the
//! runtime's monitor server (`nbh_runtime::monitor`, docs/runtime.md §7) fed by a trace of the
//! robot's program, with the team's inhibition graphs (`nbh_app::monitor::team_graph`), as
//! `nbh match --monitor` serves each robot of a match.
//!
//! Guarantees: the control loop never waits on a browser (the runtime monitor's guarantee); the
//! trace streams in slabs of [`SLAB_TICKS`] ticks, so the page is at most that far behind, and
//! recording a row allocates nothing; finishing marks the run finished on the page.

use std::net::SocketAddr;

use nbh_app::monitor::team_graph;
use nbh_app::teams::TeamName;
use nbh_runtime::monitor::{Monitor, MonitorSink};
use nbh_runtime::trace::{TraceLayout, TraceRecorder, TraceSchema, TraceStream};

/// Ticks per slab: 48 ms of rows, about 20 updates a second (as `nbh match --monitor`).
pub const SLAB_TICKS: u64 = 4;

pub struct RobotMonitor {
    monitor: Monitor,
    stream: TraceStream<MonitorSink>,
    recorder: TraceRecorder,
}

impl RobotMonitor {
    /// Serves the monitor of `team`'s program (`schema`) on `addr` and says where.
    pub fn start(addr: SocketAddr, team: TeamName, schema: &'static TraceSchema) -> Result<RobotMonitor, String> {
        let (monitor, sink) = Monitor::start(addr, vec![team_graph(team)])?;
        let stream = TraceStream::with_slab_ticks(sink, SLAB_TICKS).map_err(|e| e.to_string())?;
        let recorder = stream.recorder(TraceLayout::from_schema(schema)).map_err(|e| e.to_string())?;
        println!("monitor: {} (open it in a web browser)", monitor.url());
        Ok(RobotMonitor { monitor, stream, recorder })
    }

    /// The recorder the program's tick writes its row into.
    pub fn recorder(&mut self) -> &mut TraceRecorder {
        &mut self.recorder
    }

    /// Hands the last rows to the monitor, which shows the run as finished, and stops it.
    pub fn finish(self) {
        let served = self.monitor.served();
        if let Err(e) = self.stream.finish([self.recorder]) {
            eprintln!("monitor: {e}");
        }
        println!("monitor: answered {served} requests");
    }
}
