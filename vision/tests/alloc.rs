//! The pipeline and the renderer allocate nothing per frame after warm-up: a counting global
//! allocator around `Pipeline::process` on frames with every kind of object, Gaussian noise and
//! salt, and around `Renderer::render` of the paper's field with a ball and robots, noise and blur.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use nalgebra::Vector2;
use nbh_vision::camera::{Attitude, Camera, Lens, MOUNTS};
use nbh_vision::colour::Calibration;
use nbh_vision::detect::Marker;
use nbh_vision::frame::Frame;
use nbh_vision::frame::{HEIGHT, WIDTH};
use nbh_vision::pipeline::Pipeline;
use nbh_vision::render::{Effects, Renderer, SceneBall};
use nbh_vision::synth::{Noise, Pose, Scene, SceneRobot, paper_scene, render_clean, robot};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn processing_a_frame_allocates_nothing_after_warm_up() {
    let camera = Camera::new(Lens::nimbro(), MOUNTS[0], Attitude::default(), 0.0);
    let mut scene = Scene::kid_size(Some(Vector2::new(2.0, 0.2)));
    scene.robots.push(SceneRobot { pos: Vector2::new(3.8, -0.3), marker: Marker::Cyan });
    let clean = render_clean(&scene, Pose { x: 0.5, y: 0.0, theta: 0.0 }, &camera);
    let frames: Vec<_> = (0..4).map(|seed| clean.with_noise(&Noise { sigma: 4.0, salt: 0.05, seed })).collect();
    let mut pipeline = Pipeline::new(&Calibration::default(), WIDTH, HEIGHT);
    // Warm-up: the buffers grow to what these frames need.
    for frame in &frames {
        pipeline.process(frame, &camera);
    }
    ALLOCATIONS.store(0, Ordering::Relaxed);
    COUNTING.store(true, Ordering::Relaxed);
    let mut seen = 0;
    for frame in frames.iter().chain(&frames) {
        let d = pipeline.process(frame, &camera);
        seen += d.ball.is_some() as usize + d.goals.iter().flatten().count() + d.obstacles.len();
    }
    COUNTING.store(false, Ordering::Relaxed);
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0, "allocations while processing 8 frames");
    assert_eq!(seen, 8 * 3, "each frame shows the ball, the blue goal and the robot");

    // The renderer, after its construction.
    let mut scene = paper_scene();
    scene.ball = Some(SceneBall { pos: Vector2::new(1.0, 0.2), radius: 0.075 });
    scene.robots.push(robot(Vector2::new(2.0, -0.5), Marker::Cyan));
    let mut renderer = Renderer::new(Lens::nimbro());
    let mut frame = Frame::new(WIDTH, HEIGHT);
    let effects = |seed: u64| Effects { lighting: 0.97, blur: 3.0 * (seed % 2) as f64, noisy: true, noise_seed: seed };
    renderer.render(&scene, Pose { x: -1.0, y: 0.0, theta: 0.0 }, &camera, &effects(0), &mut frame);
    ALLOCATIONS.store(0, Ordering::Relaxed);
    COUNTING.store(true, Ordering::Relaxed);
    for seed in 0..6 {
        let pose = Pose { x: -1.5 + 0.3 * seed as f64, y: 0.2, theta: 0.4 * seed as f64 };
        renderer.render(&scene, pose, &camera, &effects(seed), &mut frame);
    }
    COUNTING.store(false, Ordering::Relaxed);
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0, "allocations while rendering 6 frames");
}
