//! The fast renderer's speed on 752 × 480 frames of the paper's field (`synth::paper_scene`): a
//! seeded set of views from robots on the field (random poses, gaze and camera, a ball and three
//! other robots), each rendered with lighting and noise, half of them with motion blur. Prints
//! the median per frame (wall clock and the thread's CPU time) of the renderer alone and of the
//! renderer and the vision pipeline together, the share of blocks filled without tracing, and
//! the frames per second one core sustains. Asserts nothing.
//!
//! `cargo bench -p nbh-vision --bench render`
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::time::Instant;

use nalgebra::Vector2;
use nbh_vision::camera::{Attitude, Camera, Lens, MOUNTS};
use nbh_vision::colour::Calibration;
use nbh_vision::detect::Marker;
use nbh_vision::frame::{Frame, HEIGHT, WIDTH};
use nbh_vision::pipeline::Pipeline;
use nbh_vision::render::effects::SplitMix;
use nbh_vision::render::{Effects, Pose, Renderer, Scene, SceneBall};
use nbh_vision::synth::{paper_scene, robot};

const VIEWS: usize = 64;
/// Rounds over the views (`NBH_RENDER_ROUNDS` overrides, e.g. 1 under valgrind).
fn rounds() -> usize {
    std::env::var("NBH_RENDER_ROUNDS").ok().and_then(|r| r.parse().ok()).unwrap_or(15)
}

fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into `t`, which lives for the call.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

struct ViewCase {
    scene: Scene,
    pose: Pose,
    camera: Camera,
    effects: Effects,
}

fn views() -> Vec<ViewCase> {
    let mut rng = SplitMix::new(2007);
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
    (0..VIEWS)
        .map(|i| {
            let mut scene = paper_scene();
            scene.ball = Some(SceneBall { pos: Vector2::new(u(-2.8, 2.8), u(-1.8, 1.8)), radius: 0.075 });
            for k in 0..3 {
                let marker = if k == 0 { Marker::Cyan } else { Marker::Magenta };
                scene.robots.push(robot(Vector2::new(u(-2.8, 2.8), u(-1.8, 1.8)), marker));
            }
            let pose = Pose { x: u(-2.8, 2.8), y: u(-1.8, 1.8), theta: u(-3.1, 3.1) };
            let attitude = Attitude { roll: u(-0.03, 0.03), pitch: u(-0.03, 0.03) };
            let camera = Camera::new(Lens::nimbro(), MOUNTS[i % 3], attitude, u(-0.5, 0.5));
            let blur = if i % 2 == 0 { u(2.0, 5.0) } else { 0.0 };
            let effects = Effects { lighting: u(0.94, 1.05), blur, noisy: true, noise_seed: i as u64 };
            ViewCase { scene, pose, camera, effects }
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let cases = views();
    if let Ok(rounds) = std::env::var("NBH_RENDER_CARPET") {
        let rounds: usize = rounds.parse().unwrap_or(20);
        let mut renderer = Renderer::new(Lens::nimbro());
        let mut frame = Frame::new(WIDTH, HEIGHT);
        let t = thread_cpu_seconds();
        for _ in 0..rounds {
            for c in &cases {
                let mut scene = c.scene.clone();
                scene.robots.clear();
                scene.ball = None;
                scene.poles.clear();
                for g in &mut scene.field.goals {
                    g.line_x = 100.0;
                    g.back_x = 100.0;
                }
                let fx = Effects { noisy: false, blur: 0.0, ..c.effects };
                renderer.render(&scene, c.pose, &c.camera, &fx, &mut frame);
            }
        }
        println!("carpet only: {:.3} ms CPU per frame", (thread_cpu_seconds() - t) * 1e3 / (rounds * VIEWS) as f64);
        return;
    }
    let mut renderer = Renderer::new(Lens::nimbro());
    let mut pipeline = Pipeline::new(&Calibration::default(), WIDTH, HEIGHT);
    let mut frame = Frame::new(WIDTH, HEIGHT);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "nbh-vision render, {WIDTH} × {HEIGHT}, one core, {VIEWS} views × {} rounds (load average {})",
        rounds(),
        load.trim()
    );
    let (mut render_wall, mut render_cpu, mut both_wall, mut both_cpu) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut filled, mut blocks) = (0usize, 0usize);
    let mut traced = [0usize; 3];
    let mut tests = 0usize;
    for round in 0..rounds() + 2 {
        for c in &cases {
            let (t, cpu) = (Instant::now(), thread_cpu_seconds());
            renderer.render(&c.scene, c.pose, &c.camera, &c.effects, &mut frame);
            let (rt, rc) = (t.elapsed().as_secs_f64(), thread_cpu_seconds() - cpu);
            std::hint::black_box(pipeline.process(&frame, &c.camera));
            let (bt, bc) = (t.elapsed().as_secs_f64(), thread_cpu_seconds() - cpu);
            if round >= 2 {
                render_wall.push(rt * 1e3);
                render_cpu.push(rc * 1e3);
                both_wall.push(bt * 1e3);
                both_cpu.push(bc * 1e3);
                filled += renderer.stats.filled;
                blocks += renderer.stats.blocks;
                let st = renderer.stats;
                tests += st.prim_tests;
                for (t, n) in traced.iter_mut().zip([st.traced_prims, st.traced_ground, st.traced_horizon]) {
                    *t += n;
                }
            }
        }
    }
    let frames = (VIEWS * rounds()) as f64;
    let (r, rc, b, bc) = (median(render_wall), median(render_cpu), median(both_wall), median(both_cpu));
    println!("render: median {r:.3} ms per frame (CPU {rc:.3} ms)");
    println!("  {:.2} primitive tests per traced pixel near objects", tests as f64 / traced[0].max(1) as f64);
    let all: usize = traced.iter().sum();
    println!(
        "  {:.1} % of the blocks filled without tracing; {:.0} pixels traced per frame ({:.1} % of the image): \
         {:.0} near objects, {:.0} near lines, of which {:.0} across the horizon",
        100.0 * filled as f64 / blocks as f64,
        all as f64 / frames,
        100.0 * all as f64 / frames / (WIDTH * HEIGHT) as f64,
        traced[0] as f64 / frames,
        traced[1] as f64 / frames,
        traced[2] as f64 / frames,
    );
    println!("render + pipeline: median {b:.3} ms per frame (CPU {bc:.3} ms), {:.0} frames/s on one core", 1e3 / bc);
    if std::env::var("NBH_RENDER_DIAG").is_ok() {
        for (name, strip) in
            [("no noise, no blur", 0), ("empty field", 1), ("empty, no noise", 2), ("carpet only, no noise", 3)]
        {
            let mut times = Vec::new();
            for _ in 0..5 {
                for c in &cases {
                    let mut scene = c.scene.clone();
                    let mut fx = c.effects;
                    if strip != 1 {
                        fx.noisy = false;
                        fx.blur = 0.0;
                    }
                    if strip >= 1 {
                        scene.robots.clear();
                        scene.ball = None;
                    }
                    if strip >= 3 {
                        scene.poles.clear();
                        for g in &mut scene.field.goals {
                            g.height = 0.0;
                            g.wall_height = 0.0;
                            g.line_x = 100.0;
                            g.back_x = 100.0;
                        }
                    }
                    let cpu = thread_cpu_seconds();
                    renderer.render(&scene, c.pose, &c.camera, &fx, &mut frame);
                    times.push((thread_cpu_seconds() - cpu) * 1e3);
                }
            }
            println!("  diag {name}: CPU {:.3} ms", median(times));
        }
    }
    println!(
        "  a 2 v 2 match at 32 frames/s per robot (128 frames per simulated second): {:.1}x real time for the vision alone",
        1e3 / (bc * 128.0)
    );
}

#[allow(dead_code)]
fn diagnostics() {}
