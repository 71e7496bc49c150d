//! The fast renderer (`nbh_vision::render`) against its per-pixel reference (`synth::render_scene`,
//! every pixel's exact ray traced against the whole scene): the same image up to pixels on the
//! edge between two surfaces (its blended rays are within 0.03 px of the exact ones), its
//! effects (lighting, noise, blur) as documented, and the pipeline finding what it drew.

use nalgebra::Vector2;
use nbh_vision::camera::{Attitude, Camera, Lens, MOUNTS};
use nbh_vision::colour::Calibration;
use nbh_vision::detect::{GoalColour, Marker};
use nbh_vision::frame::{Frame, HEIGHT, WIDTH};
use nbh_vision::pipeline::Pipeline;
use nbh_vision::render::{Effects, Pose, Renderer, Scene, SceneBall, reference_materials};
use nbh_vision::synth::{Noise, paper_scene, render_scene, robot};

fn scene() -> Scene {
    let mut s = paper_scene();
    s.ball = Some(SceneBall { pos: Vector2::new(1.2, 0.3), radius: 0.075 });
    s.robots.push(robot(Vector2::new(2.0, -1.3), Marker::Magenta));
    s.robots.push(robot(Vector2::new(0.6, 1.1), Marker::Cyan));
    s
}

/// Views from around the field: (pose, camera, attitude, gaze).
fn views() -> Vec<(Pose, Camera)> {
    let cam = |i: usize, roll: f64, pitch: f64, gaze: f64| {
        Camera::new(Lens::nimbro(), MOUNTS[i], Attitude { roll, pitch }, gaze)
    };
    vec![
        (Pose { x: -1.0, y: 0.0, theta: 0.0 }, cam(0, 0.0, 0.0, 0.0)),
        (Pose { x: -2.2, y: 0.5, theta: 0.2 }, cam(0, 0.03, -0.02, 0.3)),
        (Pose { x: 0.5, y: -1.0, theta: 2.0 }, cam(1, -0.02, 0.04, -0.2)),
        (Pose { x: 2.5, y: 0.0, theta: 3.1 }, cam(0, 0.0, 0.02, 0.0)),
        (Pose { x: 0.0, y: 1.5, theta: -1.2 }, cam(2, 0.01, 0.0, 0.1)),
    ]
}

#[test]
fn the_fast_renderer_draws_what_the_reference_traces() {
    let scene = scene();
    let mut renderer = Renderer::new(Lens::nimbro());
    let mut frame = Frame::new(WIDTH, HEIGHT);
    for (i, (pose, camera)) in views().into_iter().enumerate() {
        renderer.render(&scene, pose, &camera, &Effects::CLEAN, &mut frame);
        let reference = render_scene(&scene, pose, &camera).with_noise(&Noise::CLEAN);
        let materials = reference_materials(&scene, pose, &camera);
        let (mut differ, mut off_edge) = (0, 0);
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                if frame.yuv(x, y) == reference.yuv(x, y) {
                    continue;
                }
                differ += 1;
                // A pixel may differ only where the reference changes material within a pixel
                // of it (its pair's chroma is shared with the neighbour, so two columns).
                let m = materials[y * WIDTH + x];
                let near = |dx: i64, dy: i64| {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    (0..WIDTH as i64).contains(&nx)
                        && (0..HEIGHT as i64).contains(&ny)
                        && materials[ny as usize * WIDTH + nx as usize] != m
                };
                let edge = (-2..=2).any(|dx| (-1..=1).any(|dy| near(dx, dy)));
                off_edge += usize::from(!edge);
            }
        }
        let share = differ as f64 / (WIDTH * HEIGHT) as f64;
        eprintln!("view {i}: {differ} pixels differ ({:.3} %), {off_edge} away from an edge", 100.0 * share);
        assert_eq!(off_edge, 0, "view {i}: pixels away from any edge differ");
        assert!(share < 0.002, "view {i}: {:.3} % of the pixels differ", 100.0 * share);
    }
}

#[test]
fn frames_are_deterministic_and_the_effects_do_what_they_say() {
    let scene = scene();
    let (pose, camera) = views()[0];
    let mut renderer = Renderer::new(Lens::nimbro());
    let render = |r: &mut Renderer, fx: Effects| {
        let mut frame = Frame::new(WIDTH, HEIGHT);
        r.render(&scene, pose, &camera, &fx, &mut frame);
        frame
    };
    let noisy = Effects { lighting: 1.0, blur: 0.0, noisy: true, noise_seed: 5 };
    let a = render(&mut renderer, noisy);
    assert_eq!(a, render(&mut renderer, noisy), "the same frame twice");
    assert_eq!(a, render(&mut Renderer::new(Lens::nimbro()), noisy), "a new renderer draws the same");
    assert_ne!(a, render(&mut renderer, Effects { noise_seed: 6, ..noisy }));
    // Noise: σ = 3 levels around the clean frame, never more than 9.
    let clean = render(&mut renderer, Effects::CLEAN);
    let diffs: Vec<f64> = a.data().iter().zip(clean.data()).map(|(&n, &c)| f64::from(n) - f64::from(c)).collect();
    let sigma = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!((sigma - 3.0).abs() < 0.3, "noise σ {sigma}");
    assert!(diffs.iter().all(|d| d.abs() <= 9.0));
    // Lighting scales the carpet's luma (shade 1) and is clamped to its range.
    let carpet = |f: &Frame| f.yuv(376, 470)[0];
    let dim = render(&mut renderer, Effects { lighting: 0.94, ..Effects::CLEAN });
    let bright = render(&mut renderer, Effects { lighting: 2.0, ..Effects::CLEAN });
    assert_eq!((carpet(&clean), carpet(&dim), carpet(&bright)), (100, 94, 105));
    // Blur: an edge becomes a ramp of about the smear's width; uniform areas stay as they were.
    let blurred = render(&mut renderer, Effects { blur: 6.0, ..Effects::CLEAN });
    let changed = blurred.data().iter().zip(clean.data()).filter(|(b, c)| b != c).count();
    assert!(changed > 1000 && changed < clean.data().len() / 10, "{changed} bytes changed by the blur");
    assert_eq!(carpet(&blurred), carpet(&clean));
}

#[test]
fn the_pipeline_finds_the_papers_field_in_rendered_frames() {
    let scene = scene();
    let mut renderer = Renderer::new(Lens::nimbro());
    let mut frame = Frame::new(WIDTH, HEIGHT);
    let mut pipeline = Pipeline::new(&Calibration::default(), WIDTH, HEIGHT);
    // Just behind the centre, facing the blue goal: the ball, the goal with both posts and a
    // robot; the landmark poles are just beyond the image's sides (near its sides the fisheye
    // slants a pole so much that the pipeline does not recognise it, and may take one of its
    // segments for a goal).
    let pose = Pose { x: -0.5, y: 0.0, theta: 0.0 };
    let camera = Camera::new(Lens::nimbro(), MOUNTS[0], Attitude::default(), 0.0);
    let fx = Effects { lighting: 0.97, blur: 0.0, noisy: true, noise_seed: 3 };
    renderer.render(&scene, pose, &camera, &fx, &mut frame);
    let d = pipeline.process(&frame, &camera).clone();
    let truth = |p: Vector2<f64>| pose.to_robot(p);
    let within = |found: Vector2<f64>, truth: Vector2<f64>, base: f64, per_m: f64, what: &str| {
        let e = (found - truth).norm();
        assert!(e <= base + per_m * truth.norm(), "{what}: {found} vs {truth}: {e:.3} m");
    };
    let ball = d.ball.expect("the ball");
    within(ball.pos, truth(Vector2::new(1.2, 0.3)), 0.02, 0.015, "ball");
    let goal = d.goal(GoalColour::Blue).expect("the blue goal");
    let (left, right) = (goal.left.expect("left post"), goal.right.expect("right post"));
    within(left.pos, truth(Vector2::new(3.0, 0.8)), 0.06, 0.04, "left post");
    within(right.pos, truth(Vector2::new(3.0, -0.8)), 0.06, 0.04, "right post");
    assert!(d.goal(GoalColour::Yellow).is_none(), "the yellow goal is behind: {:?}", d.goal(GoalColour::Yellow));
    assert!(d.obstacles.iter().any(|o| o.marker == Some(Marker::Magenta)), "{:?}", d.obstacles);
    // Facing the pole at +y: yellow-blue-yellow (the yellow goal is on its left).
    let pose = Pose { x: -1.5, y: 0.5, theta: 1.9f64.atan2(1.5) };
    renderer.render(&scene, pose, &camera, &fx, &mut frame);
    let d = pipeline.process(&frame, &camera).clone();
    let pole = d.poles.iter().find(|p| p.outer == GoalColour::Yellow).expect("the yellow-blue-yellow pole");
    within(pole.pos, pose.to_robot(Vector2::new(0.0, 2.4)), 0.06, 0.04, "pole");
    assert!(d.poles.iter().all(|p| p.outer == GoalColour::Yellow), "{:?}", d.poles);
    // Without the ball, no ball in any camera from any view, in 24 noisy frames.
    let mut empty = scene.clone();
    empty.ball = None;
    for (k, (pose, camera)) in views().into_iter().enumerate() {
        for seed in 0..4 {
            let fx = Effects {
                lighting: 0.95 + 0.02 * seed as f64,
                blur: 3.0 * (seed % 2) as f64,
                noisy: true,
                noise_seed: seed,
            };
            renderer.render(&empty, pose, &camera, &fx, &mut frame);
            assert!(pipeline.process(&frame, &camera).ball.is_none(), "a ball in view {k}, seed {seed}");
        }
    }
}
