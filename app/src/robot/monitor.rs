//! The live monitor of a robot process.

use nbh_runtime::trace::TraceRecorder;

pub struct RobotMonitor;

impl RobotMonitor {
    pub fn recorder(&mut self) -> &mut TraceRecorder {
        unreachable!("no monitor yet")
    }
    pub fn publish(&mut self) {}
    pub fn finish(self) {}
}
