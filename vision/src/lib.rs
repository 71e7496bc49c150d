//! nbh-vision: the native vision pipeline of the NimbRo robots (paper, section 4.2), from YUYV
//! pixels to percepts in the robot frame (docs/vision.md).
//!
//! - [`frame`]: YUYV 4:2:2 frames, BT.601 RGB ↔ YUV.
//! - [`colour`]: colour classes, their TOML calibration, the look-up table.
//! - [`segment`]: run-length encoding, region merging (union-find), region statistics.
//! - [`detect`]: ball, goals and posts, free goal area, landmark poles, obstacles, field marks.
//! - [`pipeline`]: all of the above for one camera, without allocation per frame.
//! - [`camera`]: the fisheye lens, mounts, attitude; pixel ↔ ray ↔ ground point.
//! - [`fusion`]: one percept per object from the three cameras; [`track`]: the ball filter.
//! - [`calibrate`]: colour classes fitted to sample pixels; [`io`], [`annotate`]: files and pictures.
//! - [`render`]: the fast camera renderer (scene, lighting, noise, motion blur) for the simulator.
//! - [`synth`]: synthetic frames with known ground truth (tests, benchmarks), the renderer's
//!   per-pixel reference.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod annotate;
pub mod bounded;
pub mod calibrate;
pub mod camera;
pub mod colour;
pub mod detect;
pub mod frame;
pub mod fusion;
pub mod io;
pub mod pipeline;
pub mod render;
pub mod segment;
pub mod synth;
pub mod track;
