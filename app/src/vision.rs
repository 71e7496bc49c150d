//! `nbh vision ...`: the vision pipeline on image files (`docs/vision.md`).
//!
//! - `detect IMAGE`: runs the pipeline on a raw YUYV 752 × 480 frame (`.yuv`) or a PNG (RGB →
//!   YUV, BT.601), prints what it found (text or `--json`) and with `--out` draws it on the image
//!   (boxes and labels, like the paper's Fig. 3).
//! - `calibrate --image IMG --region CLASS:x0,y0,x1,y1 ... -o CALIB.toml`: fits the colour
//!   classes to the pixels of marked rectangles; each `--region` marks the `--image` before it.
//! - `render --seed S --robot R --camera C [--tick T] -o FRAME.png|.yuv`: a camera frame of a
//!   seeded match, as `--vision pixels` renders it (`render.rs`).
//!
//! Exit codes: 0 success; 1 an output could not be written; 2 bad arguments or bad input (an
//! image or calibration that cannot be read, a region outside its image). Outputs are written
//! atomically (`nbh_runtime::output::AtomicFile`) and opened before the work starts.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Arg, ArgAction, ArgMatches, Args, Subcommand, value_parser};
use nbh_runtime::output::AtomicFile;
use nbh_vision::calibrate::{Calibrator, K_RANGE, Sample};
use nbh_vision::camera::{Attitude, Camera, Lens, MOUNTS, polar};
use nbh_vision::colour::Calibration;
use nbh_vision::detect::{Detections, MarkKind, Marker};
use nbh_vision::frame::{HEIGHT, WIDTH};
use nbh_vision::pipeline::Pipeline;
use serde_json::{Value, json};

mod render;

#[derive(Args)]
pub struct VisionArgs {
    #[command(subcommand)]
    command: VisionCommand,
}

#[derive(Subcommand)]
enum VisionCommand {
    /// Find the ball, goals, posts, poles, robots and field marks in an image.
    Detect(DetectArgs),
    /// Fit a colour calibration to marked regions of sample images.
    Calibrate(CalibrateArgs),
    /// Render a camera frame of a seeded match (as `--vision pixels` sees it).
    Render(render::RenderArgs),
}

#[derive(Args)]
struct DetectArgs {
    /// The image: raw YUYV 4:2:2 `.yuv` (752 × 480, 721920 bytes) or PNG (752 × 480).
    image: PathBuf,
    /// Colour calibration (TOML); default: vision/calib/default.toml.
    #[arg(long, value_name = "FILE")]
    calib: Option<PathBuf>,
    /// Print the detections as JSON.
    #[arg(long)]
    json: bool,
    /// Write the image with the detections drawn on it (PNG).
    #[arg(long, value_name = "ANNOTATED.png")]
    out: Option<PathBuf>,
    /// The camera that took the image: 0 front, 1 left (+120°), 2 right (−120°).
    #[arg(long, default_value_t = 0, value_parser = value_parser!(u8).range(0..=2))]
    camera: u8,
    /// Trunk roll when the image was taken, degrees (positive leans right).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_angle)]
    roll: f64,
    /// Trunk pitch when the image was taken, degrees (positive leans forward).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_angle)]
    pitch: f64,
}

fn parse_angle(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(a) if a.is_finite() && a.abs() <= 45.0 => Ok(a),
        _ => Err(format!("an attitude angle is a number of degrees from -45 to 45, not `{text}`")),
    }
}

pub fn run(args: VisionArgs) -> ExitCode {
    let result = match args.command {
        VisionCommand::Detect(a) => detect(&a),
        VisionCommand::Calibrate(a) => calibrate(&a),
        VisionCommand::Render(a) => render::render(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Output(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
    }
}

#[derive(Debug)]
enum Failure {
    Input(String),
    Output(String),
}

fn load_calibration(path: Option<&Path>) -> Result<Calibration, Failure> {
    match path {
        Some(p) => Calibration::load(p).map_err(|e| Failure::Input(e.to_string())),
        None => Ok(Calibration::default()),
    }
}

fn detect(a: &DetectArgs) -> Result<(), Failure> {
    let out = a.out.as_deref().map(AtomicFile::create).transpose().map_err(|e| Failure::Output(e.to_string()))?;
    let calibration = load_calibration(a.calib.as_deref())?;
    let frame = nbh_vision::io::load_image(&a.image).map_err(|e| Failure::Input(e.to_string()))?;
    let attitude = Attitude { roll: a.roll.to_radians(), pitch: a.pitch.to_radians() };
    let camera = Camera::new(Lens::nimbro(), MOUNTS[a.camera as usize], attitude, 0.0);
    let mut pipeline = Pipeline::new(&calibration, WIDTH, HEIGHT);
    let d = pipeline.process(&frame, &camera);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&to_json(d)).expect("JSON values serialise"));
    } else {
        print!("{}", describe(d));
    }
    if let Some(mut file) = out {
        let rgb = nbh_vision::annotate::annotate(&frame, d, &camera);
        nbh_vision::io::write_png(&mut file, WIDTH, HEIGHT, &rgb)
            .map_err(|e| Failure::Output(file.error(e).to_string()))?;
        let path = file.path().display().to_string();
        file.commit().map_err(|e| Failure::Output(e.to_string()))?;
        eprintln!("wrote {path}");
    }
    Ok(())
}

fn at(p: nalgebra::Vector2<f64>) -> String {
    let q = polar(p);
    format!("{:.2} m at {:+.1}° (x {:.2}, y {:.2})", q.distance, q.angle.to_degrees(), p.x, p.y)
}

/// The detections as text, one object per line.
fn describe(d: &Detections) -> String {
    let mut s = String::new();
    match &d.ball {
        Some(b) => s += &format!("ball: {}, conf {:.2}\n", at(b.pos), b.conf),
        None => s += &format!("ball: none ({} candidates)\n", d.ball_candidates),
    }
    for g in d.goals.iter().flatten() {
        s += &format!("{} goal: bearing {:+.1}°, conf {:.2}\n", g.colour.name(), g.bearing.to_degrees(), g.conf);
        for (side, post) in [("left", g.left), ("right", g.right)] {
            if let Some(p) = post {
                s += &format!("  {side} post: {}\n", at(p.pos));
            }
        }
        if let Some(f) = g.free {
            s += &format!(
                "  free: {:+.1}° to {:+.1}°, aim {:+.1}° ({:.0} % of the goal)\n",
                f.left.to_degrees(),
                f.right.to_degrees(),
                f.centre.to_degrees(),
                100.0 * f.fraction
            );
        }
    }
    for p in d.poles.iter() {
        let order =
            if p.outer == nbh_vision::detect::GoalColour::Yellow { "yellow-blue-yellow" } else { "blue-yellow-blue" };
        s += &format!("pole {order}: {}, conf {:.2}\n", at(p.pos), p.conf);
    }
    for o in d.obstacles.iter() {
        let marker = match o.marker {
            Some(Marker::Cyan) => ", cyan marker",
            Some(Marker::Magenta) => ", magenta marker",
            None => "",
        };
        s += &format!(
            "robot: {}{marker}{}, conf {:.2}\n",
            at(o.pos),
            if o.cut { " (feet not in view)" } else { "" },
            o.conf
        );
    }
    for m in d.marks.iter() {
        match m.kind {
            MarkKind::Spot => s += &format!("spot: {}\n", at(m.pos)),
            MarkKind::Line => s += &format!("line: {} points\n", m.points.len()),
        }
    }
    s
}

fn xy(p: nalgebra::Vector2<f64>) -> Value {
    json!([p.x, p.y])
}

fn bbox(b: nbh_vision::detect::BBox) -> Value {
    json!([b.x0, b.y0, b.x1, b.y1])
}

fn to_json(d: &Detections) -> Value {
    let goals: Vec<Value> = d
        .goals
        .iter()
        .flatten()
        .map(|g| {
            json!({
                "colour": g.colour.name(), "bbox": bbox(g.bbox), "conf": g.conf, "bearing": g.bearing,
                "left_post": g.left.map(|p| xy(p.pos)), "right_post": g.right.map(|p| xy(p.pos)),
                "centre": g.centre.map(xy),
                "free": g.free.map(|f| json!({"left": f.left, "right": f.right, "centre": f.centre, "fraction": f.fraction})),
            })
        })
        .collect();
    let poles: Vec<Value> = d
        .poles
        .iter()
        .map(|p| json!({"outer": p.outer.name(), "pos": xy(p.pos), "bbox": bbox(p.bbox), "conf": p.conf}))
        .collect();
    let obstacles: Vec<Value> = d
        .obstacles
        .iter()
        .map(|o| {
            let marker = o.marker.map(|m| if m == Marker::Cyan { "cyan" } else { "magenta" });
            json!({"pos": xy(o.pos), "bbox": bbox(o.bbox), "left": o.left, "right": o.right, "marker": marker, "cut": o.cut, "conf": o.conf})
        })
        .collect();
    let marks: Vec<Value> = d
        .marks
        .iter()
        .map(|m| {
            let kind = if m.kind == MarkKind::Spot { "spot" } else { "line" };
            let points: Vec<Value> = m.points.iter().map(|p| xy(*p)).collect();
            json!({"kind": kind, "pos": xy(m.pos), "bbox": bbox(m.bbox), "points": points, "conf": m.conf})
        })
        .collect();
    json!({
        "ball": d.ball.map(|b| json!({"pos": xy(b.pos), "pixel": xy(b.pixel), "bbox": bbox(b.bbox), "conf": b.conf})),
        "ball_candidates": d.ball_candidates,
        "goals": goals, "poles": poles, "obstacles": obstacles, "marks": marks,
    })
}

/// `calibrate`: images and the regions that follow each of them.
struct CalibrateArgs {
    images: Vec<(PathBuf, Vec<String>)>,
    base: Option<PathBuf>,
    sigma: f64,
    output: PathBuf,
}

impl Args for CalibrateArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        cmd.arg(
            Arg::new("image")
                .long("image")
                .value_name("IMG")
                .required(true)
                .action(ArgAction::Append)
                .value_parser(value_parser!(PathBuf))
                .help("A sample image (.yuv or PNG, 752 × 480); the --region arguments after it mark it"),
        )
        .arg(
            Arg::new("region")
                .long("region")
                .value_name("CLASS:x0,y0,x1,y1")
                .required(true)
                .action(ArgAction::Append)
                .help("A rectangle of one colour class in the image before it, corners inclusive"),
        )
        .arg(
            Arg::new("base")
                .long("base")
                .value_name("CALIB")
                .value_parser(value_parser!(PathBuf))
                .help("Calibration for the classes without regions (default: the shipped one)"),
        )
        .arg(
            Arg::new("sigma")
                .long("sigma")
                .value_name("K")
                .default_value("3")
                .value_parser(parse_sigma)
                .help("Class ranges are the samples' mean ± K standard deviations"),
        )
        .arg(
            Arg::new("output")
                .short('o')
                .long("output")
                .value_name("CALIB.toml")
                .required(true)
                .value_parser(value_parser!(PathBuf))
                .help("The calibration to write"),
        )
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

fn parse_sigma(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(k) if (K_RANGE.0..=K_RANGE.1).contains(&k) => Ok(k),
        _ => Err(format!("K is a number from {} to {}, not `{text}`", K_RANGE.0, K_RANGE.1)),
    }
}

impl clap::FromArgMatches for CalibrateArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let images: Vec<(usize, PathBuf)> = m
            .indices_of("image")
            .into_iter()
            .flatten()
            .zip(m.get_many::<PathBuf>("image").into_iter().flatten().cloned())
            .collect();
        let mut grouped: Vec<(PathBuf, Vec<String>)> = images.iter().map(|(_, p)| (p.clone(), Vec::new())).collect();
        let regions =
            m.indices_of("region").into_iter().flatten().zip(m.get_many::<String>("region").into_iter().flatten());
        for (index, region) in regions {
            let Some(owner) = images.iter().rposition(|(i, _)| *i < index) else {
                return Err(clap::Error::raw(
                    clap::error::ErrorKind::ArgumentConflict,
                    format!("--region {region} comes before any --image; each --region marks the --image before it\n"),
                ));
            };
            grouped[owner].1.push(region.clone());
        }
        if let Some((path, _)) = grouped.iter().find(|(_, r)| r.is_empty()) {
            return Err(clap::Error::raw(
                clap::error::ErrorKind::MissingRequiredArgument,
                format!("--image {} has no --region after it\n", path.display()),
            ));
        }
        Ok(CalibrateArgs {
            images: grouped,
            base: m.get_one::<PathBuf>("base").cloned(),
            sigma: *m.get_one::<f64>("sigma").expect("sigma has a default"),
            output: m.get_one::<PathBuf>("output").expect("output is required").clone(),
        })
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

fn calibrate(a: &CalibrateArgs) -> Result<(), Failure> {
    let mut file = AtomicFile::create(&a.output).map_err(|e| Failure::Output(e.to_string()))?;
    let base = load_calibration(a.base.as_deref())?;
    let mut samples = Vec::new();
    for (_, regions) in &a.images {
        for r in regions {
            samples.push(Sample::parse(r).map_err(Failure::Input)?);
        }
    }
    let mut calibrator = Calibrator::default();
    let mut k = 0;
    for (path, regions) in &a.images {
        let frame = nbh_vision::io::load_image(path).map_err(|e| Failure::Input(e.to_string()))?;
        for _ in regions {
            calibrator
                .add(&frame, &samples[k])
                .map_err(|e| Failure::Input(format!("image `{}`: {e}", path.display())))?;
            k += 1;
        }
    }
    let (calibration, fits) = calibrator.fit(&base, a.sigma);
    let sources: Vec<String> = a.images.iter().map(|(p, _)| p.display().to_string()).collect();
    let header = format!(
        "nbh vision colour calibration, fitted by `nbh vision calibrate` (mean ± {} σ) from {}.\n\
         Classes without regions are those of the base calibration.",
        a.sigma,
        sources.join(", ")
    );
    file.write_all(calibration.to_toml(&header).as_bytes()).map_err(|e| Failure::Output(file.error(e).to_string()))?;
    file.commit().map_err(|e| Failure::Output(e.to_string()))?;
    for f in &fits {
        let r = f.range;
        println!(
            "{}: {} pixels, y {}..={}, uv ({:.1}, {:.1}), axes {:.1} × {:.1} at {:.0}°",
            f.class.name(),
            f.pixels,
            r.y[0],
            r.y[1],
            r.uv[0],
            r.uv[1],
            r.axes[0],
            r.axes[1],
            r.angle
        );
    }
    println!("wrote {}", a.output.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use nalgebra::Vector2;

    #[derive(Parser)]
    struct Cli {
        #[command(subcommand)]
        command: VisionCommand,
    }

    fn parse(args: &[&str]) -> Result<VisionCommand, clap::Error> {
        Cli::try_parse_from(std::iter::once("vision").chain(args.iter().copied())).map(|c| c.command)
    }

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nbh-vision-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A cheap sample image (these tests share a test binary with timing-sensitive bus tests, so
    /// they paint instead of ray-tracing): green carpet below row 120, a blue goal box above it,
    /// and an orange disc of the camera model's size where a ball at (1.0, 0.3) m would be.
    fn sample_png(dir: &Path) -> PathBuf {
        use nbh_vision::colour::{ColourClass, palette};
        let camera = Camera::new(Lens::nimbro(), MOUNTS[0], Attitude::default(), 0.0);
        let centre = nalgebra::Vector3::new(1.0, 0.3, nbh_vision::detect::BALL_RADIUS);
        let px = camera.project(centre).unwrap();
        let radius = camera.sphere_extent(centre, nbh_vision::detect::BALL_RADIUS).unwrap() / 2.0;
        let mut frame = nbh_vision::frame::Frame::new(WIDTH, HEIGHT);
        for y in 0..HEIGHT {
            for x in (0..WIDTH).step_by(2) {
                let at = |x: usize| {
                    let (dx, dy) = ((x as f64 + 0.5 - px.x) / radius.x, (y as f64 + 0.5 - px.y) / radius.y);
                    let class = if dx * dx + dy * dy <= 1.0 {
                        ColourClass::Ball
                    } else if y >= 120 {
                        ColourClass::Field
                    } else if (60..120).contains(&y) && (300..460).contains(&x) {
                        ColourClass::BlueGoal
                    } else {
                        return nbh_vision::colour::BACKGROUND;
                    };
                    palette(class)
                };
                let ([y0, u, v], [y1, _, _]) = (at(x), at(x + 1));
                frame.set_pair(x, y, y0, y1, u, v);
            }
        }
        let path = dir.join("sample.png");
        let mut bytes = Vec::new();
        nbh_vision::io::write_png(&mut bytes, WIDTH, HEIGHT, &frame.to_rgb()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn detect_finds_the_ball_in_a_png_and_draws_it() {
        let dir = temp_dir("detect");
        let image = sample_png(&dir);
        let out = dir.join("annotated.png");
        let Ok(VisionCommand::Detect(args)) =
            parse(&["detect", image.to_str().unwrap(), "--out", out.to_str().unwrap()])
        else {
            panic!("detect parses")
        };
        detect(&args).unwrap();
        let annotated = nbh_vision::io::load_image(&out).unwrap();
        assert_ne!(annotated, nbh_vision::io::load_image(&image).unwrap(), "boxes were drawn");
        let frame = nbh_vision::io::load_image(&image).unwrap();
        let camera = Camera::new(Lens::nimbro(), MOUNTS[0], Attitude::default(), 0.0);
        let mut pipeline = Pipeline::new(&Calibration::default(), WIDTH, HEIGHT);
        let d = pipeline.process(&frame, &camera);
        let ball = d.ball.expect("a ball in the PNG");
        assert!((ball.pos - Vector2::new(1.0, 0.3)).norm() < 0.05, "{:?}", ball.pos);
        let text = describe(d);
        assert!(text.starts_with("ball: 1.04 m"), "{text}");
        let json = to_json(d);
        assert!((json["ball"]["pos"][0].as_f64().unwrap() - 1.0).abs() < 0.05, "{json}");
        assert_eq!(json["goals"][0]["colour"], "blue");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn bad_inputs_are_input_errors_and_leave_no_output() {
        let dir = temp_dir("bad");
        let short = dir.join("short.yuv");
        std::fs::write(&short, [0u8; 100]).unwrap();
        let out = dir.join("out.png");
        let Ok(VisionCommand::Detect(args)) =
            parse(&["detect", short.to_str().unwrap(), "--out", out.to_str().unwrap()])
        else {
            panic!()
        };
        let Err(Failure::Input(e)) = detect(&args) else { panic!("an input error") };
        assert!(e.contains("100 bytes") && e.contains("721920"), "{e}");
        assert!(!out.exists(), "no output for a failed run");
        let bad_calib = dir.join("bad.toml");
        std::fs::write(&bad_calib, "[ball]\ny = [1, 2]\n").unwrap();
        let Ok(VisionCommand::Detect(args)) =
            parse(&["detect", short.to_str().unwrap(), "--calib", bad_calib.to_str().unwrap()])
        else {
            panic!()
        };
        let Err(Failure::Input(e)) = detect(&args) else { panic!("an input error") };
        assert!(e.contains("bad.toml") && e.contains("`ball.uv`: missing"), "{e}");
        let Ok(VisionCommand::Detect(args)) = parse(&["detect", "x.png", "--out", "/no/such/dir/out.png"]) else {
            panic!()
        };
        assert!(matches!(detect(&args), Err(Failure::Output(_))));
        assert!(parse(&["detect", "x.png", "--roll", "90"]).is_err());
        assert!(parse(&["detect", "x.png", "--camera", "3"]).is_err());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn calibrate_fits_the_marked_regions_and_writes_a_loadable_calibration() {
        let dir = temp_dir("calibrate");
        let image = sample_png(&dir);
        let out = dir.join("calib.toml");
        let (img, o) = (image.to_str().unwrap(), out.to_str().unwrap());
        let camera = Camera::new(Lens::nimbro(), MOUNTS[0], Attitude::default(), 0.0);
        let px = camera.project(nalgebra::Vector3::new(1.0, 0.3, 0.075)).unwrap();
        let ball = format!("ball:{},{},{},{}", px.x as u32 - 4, px.y as u32 - 4, px.x as u32 + 4, px.y as u32 + 4);
        let Ok(VisionCommand::Calibrate(args)) =
            parse(&["calibrate", "--image", img, "--region", "field:450,300,700,400", "--region", &ball, "-o", o])
        else {
            panic!("calibrate parses")
        };
        assert_eq!(args.images.len(), 1);
        assert_eq!(args.images[0].1.len(), 2);
        calibrate(&args).unwrap();
        let cal = Calibration::load(&out).unwrap();
        let field = cal.class(nbh_vision::colour::ColourClass::Field);
        assert!((field.uv[0] - 100.0).abs() < 1.5 && (field.uv[1] - 85.0).abs() < 1.5, "{field:?}");
        // The fitted ball class takes in (nearly) every pixel of its region.
        let frame = nbh_vision::io::load_image(&image).unwrap();
        let fitted_ball = cal.class(nbh_vision::colour::ColourClass::Ball);
        let (cx, cy) = (px.x as usize, px.y as usize);
        let inside = (cy - 4..=cy + 4).flat_map(|y| (cx - 4..=cx + 4).map(move |x| (x, y)));
        let hits = inside.filter(|&(x, y)| fitted_ball.contains(frame.yuv(x, y))).count();
        assert!(hits >= 78, "{hits} of 81 pixels: {fitted_ball:?}");
        // A region before any image, an image without regions, a region outside the image.
        assert!(parse(&["calibrate", "--region", "ball:1,1,2,2", "--image", img, "-o", o]).is_err());
        assert!(parse(&["calibrate", "--image", img, "--region", "ball:1,1,2,2", "--image", img, "-o", o]).is_err());
        let Ok(VisionCommand::Calibrate(args)) =
            parse(&["calibrate", "--image", img, "--region", "ball:740,470,760,479", "-o", o])
        else {
            panic!()
        };
        let Err(Failure::Input(e)) = calibrate(&args) else { panic!("an input error") };
        assert!(e.contains("outside the 752 × 480 image"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
