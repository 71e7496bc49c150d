//! The camera of a robot process (docs/robot.md §2 `[camera]`): none, frames from files, or a
//! V4L2 device (`v4l2.rs`, cargo feature `v4l2`). Each new frame goes through the vision pipeline
//! (`nbh_vision`: colour table of the default calibration, segmentation, detectors) with the
//! front camera's mount of the NimbRo lens model, tilted as the trunk is (the attitude the body
//! estimates from its IMU) and turned by the trunk's twist (the gaze), and is mapped to the
//! interface's percepts with the simulator's mapping
//! (`nbh_app::teams::pixels::camera_percepts`: goals own/opponent by the side the GameController
//! gives, posts, poles, the nearest obstacle; the ball as seen, no velocity).
//!
//! Files: `.png` and raw `.yuv` (YUYV 4:2:2) frames of 752 × 480 in name order, all read when the
//! camera opens (at most [`MAX_FILES`], so the control loop does no file I/O), shown at `fps` on
//! the robot's logical time and repeated from the first after the last.
//!
//! Guarantees: [`Camera::percepts`] returns percepts only on the ticks a new frame arrives;
//! after opening, no allocation per frame; a frame that cannot be read is an error at open (a
//! file) or counted (a device).

use std::path::{Path, PathBuf};

use nbh_app::teams::pixels::camera_percepts;
use nbh_sim::Percepts;
use nbh_sim::field::{End, Field};
use nbh_vision::camera::{Attitude, Camera as CameraModel, Lens, MOUNTS};
use nbh_vision::colour::Calibration;
use nbh_vision::frame::{Frame, HEIGHT, WIDTH};
use nbh_vision::fusion::fuse_cameras;
use nbh_vision::pipeline::Pipeline;

use super::config::CameraConfig;

/// The most frame files a `files` camera reads (each 752 × 480 YUYV frame is 705 KiB in memory).
pub const MAX_FILES: usize = 64;

enum Source {
    None,
    Files {
        frames: Vec<Frame>,
        fps: u32,
        shown: Option<u64>,
    },
    #[cfg(feature = "v4l2")]
    Device(super::v4l2::Device, Frame),
}

pub struct Camera {
    source: Source,
    /// Built when the camera has frames.
    vision: Option<Pipeline>,
    field: Field,
    /// Frames that could not be used (a device's short or bad buffers).
    pub bad_frames: u64,
}

/// The frame files of `directory` in name order.
fn frame_files(directory: &Path) -> Result<Vec<PathBuf>, String> {
    let entries = std::fs::read_dir(directory)
        .map_err(|e| format!("`camera.directory` = \"{}\": cannot list it: {e}", directory.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png") || x.eq_ignore_ascii_case("yuv")))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("`camera.directory` = \"{}\" has no .png or .yuv frames", directory.display()));
    }
    if files.len() > MAX_FILES {
        return Err(format!(
            "`camera.directory` = \"{}\" has {} frames; a files camera reads at most {MAX_FILES}",
            directory.display(),
            files.len()
        ));
    }
    Ok(files)
}

impl Camera {
    /// Opens the configured camera (reads every frame file, or opens and starts the device).
    pub fn open(config: &CameraConfig) -> Result<Camera, String> {
        let source = match config {
            CameraConfig::None => Source::None,
            CameraConfig::Files { directory, fps } => {
                let frames = frame_files(directory)?
                    .iter()
                    .map(|path| nbh_vision::io::load_image(path).map_err(|e| format!("camera: {e}")))
                    .collect::<Result<Vec<Frame>, String>>()?;
                Source::Files { frames, fps: *fps, shown: None }
            }
            #[cfg(feature = "v4l2")]
            CameraConfig::V4l2 { device } => Source::Device(
                super::v4l2::Device::open(device, WIDTH as u32, HEIGHT as u32)?,
                Frame::new(WIDTH, HEIGHT),
            ),
            #[cfg(not(feature = "v4l2"))]
            CameraConfig::V4l2 { device } => {
                return Err(format!(
                    "camera {}: this nbh was built without V4L2 (`--features v4l2`)",
                    device.display()
                ));
            }
        };
        let vision = (!matches!(source, Source::None)).then(|| Pipeline::new(&Calibration::default(), WIDTH, HEIGHT));
        let field = Field::new(&nbh_sim::SimConfig::kid_size().field);
        Ok(Camera { source, vision, field, bad_frames: 0 })
    }

    /// The percepts of the frame that arrived by tick `tick` (ticks of `period_us`) of a robot
    /// whose team defends the −x goal when `defends_negative_x`, its trunk at `tilt` and twisted
    /// by `gaze` rad; `None` when no new frame came. The tilt matters: a camera pitched 0.1 rad
    /// forward and taken as level puts a ball 1.5 m away at about 2.2 m.
    pub fn percepts(
        &mut self,
        tick: u64,
        period_us: u64,
        defends_negative_x: bool,
        tilt: Attitude,
        gaze: f64,
    ) -> Option<Percepts> {
        let frame: &Frame = match &mut self.source {
            Source::None => return None,
            Source::Files { frames, fps, shown } => {
                // Frame k is shown from k / fps seconds of the robot's logical time on.
                let k = tick.saturating_mul(period_us).saturating_mul(u64::from(*fps)) / 1_000_000;
                if *shown == Some(k) {
                    return None;
                }
                *shown = Some(k);
                &frames[(k % frames.len() as u64) as usize]
            }
            #[cfg(feature = "v4l2")]
            Source::Device(device, frame) => match device.next_frame(frame) {
                Ok(true) => &*frame,
                Ok(false) => return None,
                Err(_) => {
                    self.bad_frames += 1;
                    return None;
                }
            },
        };
        let pipeline = self.vision.as_mut()?;
        let model = CameraModel::new(Lens::nimbro(), MOUNTS[0], tilt, gaze);
        let detections = pipeline.process(frame, &model);
        let fused = fuse_cameras(&[detections]);
        let own = End::defended(defends_negative_x);
        Some(camera_percepts(&self.field, own, &fused, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEVEL: Attitude = Attitude { roll: 0.0, pitch: 0.0 };

    /// A rendered frame of the paper's field with the ball 1.5 m ahead of the front camera of a
    /// robot on the centre mark, its trunk at `tilt`.
    fn ball_frame_at(tilt: Attitude) -> Frame {
        use nbh_vision::synth::{Noise, Pose, Scene, render};
        let scene = Scene::kid_size(Some(nbalgebra(1.5, 0.1)));
        let model = CameraModel::new(Lens::nimbro(), MOUNTS[0], tilt, 0.0);
        render(&scene, Pose { x: 0.0, y: 0.0, theta: 0.0 }, &model, &Noise { sigma: 0.0, salt: 0.0, seed: 1 })
    }

    fn ball_frame() -> Frame {
        ball_frame_at(LEVEL)
    }

    /// A camera with one frame file, `frame`.
    fn one_frame_camera(name: &str, frame: &Frame) -> (Camera, PathBuf) {
        let dir = std::env::temp_dir().join(format!("nbh-camera-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.yuv"), frame.data()).unwrap();
        let camera = Camera::open(&CameraConfig::Files { directory: dir.clone(), fps: 10 }).expect("camera");
        (camera, dir)
    }

    #[test]
    fn the_trunks_tilt_and_twist_are_the_cameras() {
        // The trunk leans 0.1 rad forward: taken as level, the ball 1.5 m ahead is seen much
        // farther (the camera looks down more, so the ball lies higher in the image, nearer the
        // horizon); with the tilt, where it is.
        let leaning = Attitude { roll: 0.0, pitch: 0.1 };
        let (mut camera, dir) = one_frame_camera("tilt", &ball_frame_at(leaning));
        let level = camera.percepts(0, 12_000, true, LEVEL, 0.0).expect("frame").ball;
        let (mut camera, _) = one_frame_camera("tilt", &ball_frame_at(leaning));
        let tilted = camera.percepts(0, 12_000, true, leaning, 0.0).expect("frame").ball;
        assert!(level.conf > 0.3 && tilted.conf > 0.3, "{level:?} {tilted:?}");
        assert!((tilted.pos - nbalgebra(1.5, 0.1)).norm() < 0.2, "{:?}", tilted.pos);
        assert!(level.pos.norm() > 1.9, "level: {:?}", level.pos);
        // The trunk twisted 0.3 rad left (the cameras with it): the same image shows the ball
        // 0.3 rad further left of the robot's heading.
        let (mut camera, _) = one_frame_camera("tilt", &ball_frame_at(leaning));
        let twisted = camera.percepts(0, 12_000, true, leaning, 0.3).expect("frame").ball;
        let bearing = |p: nalgebra::Vector2<f64>| p.y.atan2(p.x);
        assert!((bearing(twisted.pos) - bearing(tilted.pos) - 0.3).abs() < 0.03, "{:?} {:?}", twisted.pos, tilted.pos);
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn nbalgebra(x: f64, y: f64) -> nalgebra::Vector2<f64> {
        nalgebra::Vector2::new(x, y)
    }

    #[test]
    fn files_are_shown_at_their_rate_in_name_order_and_repeated() {
        let dir = std::env::temp_dir().join(format!("nbh-camera-files-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let ball = ball_frame();
        std::fs::write(dir.join("b.yuv"), ball.data()).unwrap();
        std::fs::write(dir.join("a.yuv"), Frame::new(WIDTH, HEIGHT).data()).unwrap();
        std::fs::write(dir.join("notes.txt"), "not a frame").unwrap();
        let mut camera = Camera::open(&CameraConfig::Files { directory: dir.clone(), fps: 10 }).expect("camera");
        // 12 ms ticks at 10 fps: a new frame on ticks 0, 9 (108 ms), 17 (204 ms), ...
        let new: Vec<u64> = (0..30).filter(|&t| camera.percepts(t, 12_000, true, LEVEL, 0.0).is_some()).collect();
        assert_eq!(new, [0, 9, 17, 25]);
        // Frame 0 is `a.yuv` (nothing), frame 1 `b.yuv` (the ball), frame 2 `a.yuv` again.
        let mut camera = Camera::open(&CameraConfig::Files { directory: dir.clone(), fps: 10 }).expect("camera");
        let first = camera.percepts(0, 12_000, true, LEVEL, 0.0).expect("frame 0");
        let second = camera.percepts(9, 12_000, true, LEVEL, 0.0).expect("frame 1");
        let third = camera.percepts(17, 12_000, true, LEVEL, 0.0).expect("frame 2");
        assert_eq!(first.ball.conf, 0.0);
        assert!(second.ball.conf > 0.3, "{:?}", second.ball);
        assert!((second.ball.pos - nbalgebra(1.5, 0.1)).norm() < 0.3, "{:?}", second.ball.pos);
        assert_eq!(third.ball.conf, 0.0);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_directory_without_frames_or_with_a_bad_frame_is_refused_at_open() {
        let dir = std::env::temp_dir().join(format!("nbh-camera-bad-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let open = |dir: &Path| Camera::open(&CameraConfig::Files { directory: dir.to_path_buf(), fps: 30 }).err();
        assert!(open(&dir).is_some_and(|e| e.contains("has no .png or .yuv frames")));
        std::fs::write(dir.join("short.yuv"), [0u8; 100]).unwrap();
        let e = open(&dir).expect("refused");
        assert!(e.contains("short.yuv") && e.contains("721920"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn no_camera_gives_no_percepts() {
        let mut camera = Camera::open(&CameraConfig::None).unwrap();
        assert!(camera.percepts(0, 12_000, true, LEVEL, 0.0).is_none());
    }
}
