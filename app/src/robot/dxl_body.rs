//! The body of a real robot: Dynamixel servos on a serial port (docs/robot.md §5). Filled in by
//! the next part of the work.

use super::brain::RobotBrain;
use super::config::RobotConfig;

pub fn run(_config: &RobotConfig, _brain: RobotBrain) -> Result<(), String> {
    Err("`hardware.kind = \"dynamixel\"` is not available yet".into())
}
