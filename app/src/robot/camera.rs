//! The robot's camera (docs/robot.md §2 `[camera]`): none, frames from files, or a V4L2 device.

use nbh_sim::Percepts;

use super::config::CameraConfig;

pub struct Camera;

impl Camera {
    pub fn open(config: &CameraConfig) -> Result<Camera, String> {
        match config {
            CameraConfig::None => Ok(Camera),
            _ => Err("`camera.kind` other than \"none\" is not available yet".into()),
        }
    }

    /// The percepts of the frame due at tick `tick` (`None`: no frame this tick).
    pub fn percepts(&mut self, _tick: u64, _period_us: u64) -> Option<Percepts> {
        None
    }
}
