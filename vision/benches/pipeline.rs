//! The vision pipeline's speed on one 752 × 480 frame, one core: median of 400 runs of
//! classification → detections on a clean synthetic frame and on one with 5 % salt noise, by
//! stage and by UV quantisation, side by side with OpenCV (`opencv_compare.py`, same frame, same
//! classes as boxes) when `python3` has cv2. Prints the figures; asserts nothing.
//!
//! `cargo bench -p nbh-vision --bench pipeline`
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use nalgebra::Vector2;
use nbh_vision::camera::{Attitude, Camera, Lens, MOUNTS};
use nbh_vision::colour::{CLASS_COUNT, Calibration, ColourClass, ColourTable, DEFAULT_UV_BITS};
use nbh_vision::detect::Marker;
use nbh_vision::frame::{Frame, HEIGHT, WIDTH};
use nbh_vision::pipeline::Pipeline;
use nbh_vision::segment::Segmenter;
use nbh_vision::synth::{Noise, Pose, Scene, SceneRobot, render_clean};

const RUNS: usize = 400;

/// This thread's CPU time, s: unlike the wall clock it does not count the time the thread waits
/// for a core that other processes hold.
fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into `t`, which lives for the call.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Medians of the wall-clock and the CPU time of `RUNS` runs of each of three stages, run in
/// turn (after 20 warm-up rounds), ms.
fn interleaved_medians(stage: &mut impl FnMut(usize)) -> [Median; 3] {
    let mut wall: [Vec<f64>; 3] = Default::default();
    let mut cpu: [Vec<f64>; 3] = Default::default();
    for run in 0..RUNS + 20 {
        for k in 0..3 {
            let (t, c) = (Instant::now(), thread_cpu_seconds());
            stage(k);
            if run >= 20 {
                wall[k].push(t.elapsed().as_secs_f64() * 1e3);
                cpu[k].push((thread_cpu_seconds() - c) * 1e3);
            }
        }
    }
    std::array::from_fn(|k| {
        wall[k].sort_by(f64::total_cmp);
        cpu[k].sort_by(f64::total_cmp);
        Median { wall: wall[k][RUNS / 2], cpu: cpu[k][RUNS / 2] }
    })
}

#[derive(Clone, Copy)]
struct Median {
    wall: f64,
    cpu: f64,
}

impl std::fmt::Display for Median {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3} ms (CPU {:.3} ms)", self.wall, self.cpu)
    }
}

/// The classes as YUV boxes: the Y range and the bounding box of the UV ellipse.
fn boxes_json(cal: &Calibration) -> String {
    let boxes: Vec<String> = ColourClass::ALL
        .iter()
        .map(|&c| {
            let r = cal.class(c);
            let (s, co) = r.angle.to_radians().sin_cos();
            let (a, b) = (r.axes[0], r.axes[1]);
            let hu = (a * a * co * co + b * b * s * s).sqrt();
            let hv = (a * a * s * s + b * b * co * co).sqrt();
            let lo = |x: f64| x.floor().clamp(0.0, 255.0) as u8;
            let hi = |x: f64| x.ceil().clamp(0.0, 255.0) as u8;
            format!(
                "[[{},{},{}],[{},{},{}]]",
                r.y[0],
                lo(r.uv[0] - hu),
                lo(r.uv[1] - hv),
                r.y[1],
                hi(r.uv[0] + hu),
                hi(r.uv[1] + hv)
            )
        })
        .collect();
    format!("[{}]", boxes.join(","))
}

fn opencv_median(frame: &Frame, cal: &Calibration, name: &str) -> Result<f64, String> {
    let dir = std::env::temp_dir().join(format!("nbh-vision-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let (frame_path, classes_path) = (dir.join(format!("{name}.yuv")), dir.join("classes.json"));
    std::fs::write(&frame_path, frame.data()).map_err(|e| e.to_string())?;
    std::fs::write(&classes_path, boxes_json(cal)).map_err(|e| e.to_string())?;
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/opencv_compare.py");
    let out = Command::new("python3")
        .arg(script)
        .arg("--frame")
        .arg(&frame_path)
        .arg("--classes")
        .arg(&classes_path)
        .args(["--runs", &RUNS.to_string()])
        .output()
        .map_err(|e| format!("cannot run python3: {e}"))?;
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).trim().to_string());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let json: serde_json::Value = serde_json::from_str(text.trim()).map_err(|e| format!("{e}: {text}"))?;
    println!("  opencv {} ({name}): components per class {}", json["cv2"], json["regions"]);
    json["median_ms"].as_f64().ok_or_else(|| format!("no median in {text}"))
}

fn main() {
    let camera = Camera::new(Lens::nimbro(), MOUNTS[0], Attitude::default(), 0.0);
    let mut scene = Scene::kid_size(Some(Vector2::new(2.0, 0.3)));
    scene.robots.push(SceneRobot { pos: Vector2::new(4.0, -0.3), marker: Marker::Cyan });
    scene.robots.push(SceneRobot { pos: Vector2::new(2.5, 1.2), marker: Marker::Magenta });
    let clean = render_clean(&scene, Pose { x: 0.5, y: 0.0, theta: 0.0 }, &camera);
    let frames = [
        ("clean", clean.with_noise(&Noise::CLEAN)),
        ("5% salt", clean.with_noise(&Noise { sigma: 4.0, salt: 0.05, seed: 1 })),
    ];
    let cal = Calibration::default();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("nbh-vision pipeline, {WIDTH} × {HEIGHT}, one core, median of {RUNS} runs (load average {})", load.trim());
    println!(
        "UV quantisation (whole pipeline, interleaved so that load hits all alike; misclassified share of the classified colours):"
    );
    let bits = [6u32, 7, 8];
    for (name, frame) in &frames {
        let mut pipelines: Vec<Pipeline> =
            bits.iter().map(|&b| Pipeline::with_table(ColourTable::new(&cal, b), WIDTH, HEIGHT)).collect();
        let medians = interleaved_medians(&mut |k: usize| {
            std::hint::black_box(pipelines[k].process(frame, &camera));
        });
        for (k, &b) in bits.iter().enumerate() {
            let error = pipelines[k].table.quantisation_error(&cal);
            println!(
                "  {name}, {b} bits ({:>5} B of cells): {}, {:.2} % misclassified",
                1usize << (2 * b),
                medians[k],
                100.0 * error
            );
        }
    }
    for (name, frame) in &frames {
        // The three stages' timings interleaved, so that changing load hits them alike.
        let table = ColourTable::new(&cal, DEFAULT_UV_BITS);
        let mut row = vec![0u8; WIDTH];
        let mut seg = Segmenter::new(WIDTH, HEIGHT);
        let min_area = nbh_vision::detect::Thresholds::default().min_area;
        let mut pipeline = Pipeline::new(&cal, WIDTH, HEIGHT);
        let mut stage = |k: usize| match k {
            0 => {
                for y in 0..HEIGHT {
                    table.classify_row(frame.row(y), &mut row);
                }
                std::hint::black_box(&row);
            }
            1 => seg.segment(frame, &table, &min_area),
            _ => {
                std::hint::black_box(pipeline.process(frame, &camera));
            }
        };
        let [classify, segment, total] = interleaved_medians(&mut stage);
        pipeline.process(frame, &camera);
        let d = pipeline.detections();
        println!(
            "{name}: classification {classify}, + runs, regions, statistics {segment}, + detectors = {total} \
             ({} runs, {} regions; ball {}, goals {}, obstacles {})",
            pipeline.segmenter().runs().len(),
            pipeline.segmenter().regions().len(),
            d.ball.is_some(),
            d.goals.iter().flatten().count(),
            d.obstacles.len(),
        );
        match opencv_median(frame, &cal, name) {
            Ok(cv) => println!(
                "  opencv inRange + connectedComponentsWithStats, {CLASS_COUNT} classes: {cv:.3} ms (wall); nbh-vision is {:.1}x faster (wall clock against wall clock)",
                cv / total.wall
            ),
            Err(e) => println!("  opencv: not measured ({e})"),
        }
    }
}
