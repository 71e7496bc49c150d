//! `nbh vision render`: one camera frame of a seeded match, as `--vision pixels` renders it.
//!
//! The match (`--home`, `--away`, `--players`, `--config`, `--vision` as for `nbh match`) is
//! played from its start to tick `--tick` (default: kick-off, the first tick of the first half's
//! playing state); then camera `--camera` of robot `--robot` (the world's index: the home robots
//! first) is rendered, with the lighting, noise and motion blur of that moment, and written as a
//! PNG or a raw YUYV `.yuv` (by the output's extension) through an `AtomicFile` opened before
//! the match is played.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use nbh_app::game::{BusMode, Robots, TeamName, VisionMode};
use nbh_runtime::output::AtomicFile;
use nbh_sim::{GameState, RobotCommand, SimConfig, World};

use super::Failure;

#[derive(Args)]
pub struct RenderArgs {
    /// Seed of the match (as for `nbh match`).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = nbh_app::cli::parse_seed)]
    seed: u64,
    /// The robot whose camera it is: its index in the world, home robots first (0 to 2·players − 1).
    #[arg(long)]
    robot: usize,
    /// The camera: 0 front, 1 left (+120°), 2 right (−120°).
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=2))]
    camera: u8,
    /// The tick to render (12 ms each from the start of the match); default: kick-off.
    #[arg(long)]
    tick: Option<u64>,
    /// The frame to write: `.png` or raw YUYV `.yuv` (752 × 480).
    #[arg(short = 'o', long = "output", value_name = "FRAME.png|FRAME.yuv")]
    output: PathBuf,
    /// Home team.
    #[arg(long, default_value = "nimbro", value_parser = TeamName::parse)]
    home: TeamName,
    /// Away team.
    #[arg(long, default_value = "chaser", value_parser = TeamName::parse)]
    away: TeamName,
    /// Players per team (1 to 11).
    #[arg(long, default_value_t = 2)]
    players: usize,
    /// Simulator configuration (TOML, see docs/sim.md).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Where the robots' percepts come from while the match is played to the tick.
    #[arg(long, default_value = "simulated", value_parser = VisionMode::parse)]
    vision: VisionMode,
}

/// The output formats, by extension.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    Png,
    Yuv,
}

pub(super) fn render(a: &RenderArgs) -> Result<(), Failure> {
    let format = match a.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Format::Png,
        Some("yuv") => Format::Yuv,
        _ => {
            return Err(Failure::Input(format!(
                "the output `{}` must end in .png or .yuv (raw YUYV 4:2:2)",
                a.output.display()
            )));
        }
    };
    if !(1..=11).contains(&a.players) {
        return Err(Failure::Input(format!("--players must be between 1 and 11, not {}", a.players)));
    }
    if a.robot >= 2 * a.players {
        return Err(Failure::Input(format!(
            "--robot {} does not exist: a match of {} v {} has robots 0 to {} (home first)",
            a.robot,
            a.players,
            a.players,
            2 * a.players - 1
        )));
    }
    let config = match &a.config {
        Some(path) => SimConfig::load(path).map_err(|e| Failure::Input(e.to_string()))?,
        None => SimConfig::kid_size(),
    };
    let mut file = AtomicFile::create(&a.output).map_err(|e| Failure::Output(e.to_string()))?;
    let world = play_to(&config, a)?;
    let index = (world.time() * nbh_app::teams::pixels::FPS).floor() as u64;
    let frame = nbh_app::teams::pixels::render_frame(&world, a.robot, usize::from(a.camera), a.seed, index)
        .ok_or_else(|| Failure::Input(format!("robot {} has no camera {}", a.robot, a.camera)))?;
    let written = match format {
        Format::Png => nbh_vision::io::write_png(&mut file, frame.width(), frame.height(), &frame.to_rgb()),
        Format::Yuv => file.write_all(frame.data()),
    };
    written.map_err(|e| Failure::Output(file.error(e).to_string()))?;
    let path = file.path().display().to_string();
    file.commit().map_err(|e| Failure::Output(e.to_string()))?;
    let state = world.game().state();
    eprintln!(
        "wrote {path}: robot {} camera {} at tick {} ({:.2} s, {})",
        a.robot,
        a.camera,
        world.tick(),
        world.time(),
        format!("{state:?}").to_uppercase()
    );
    Ok(())
}

/// The world of the match at the requested tick.
fn play_to(config: &SimConfig, a: &RenderArgs) -> Result<World, Failure> {
    let n = a.players;
    let fail = |e: String| Failure::Input(e);
    config.validate().map_err(|e| fail(e.to_string()))?;
    let mut world = World::new(config, a.seed, n, n).map_err(|e| fail(e.to_string()))?;
    let teams: Vec<TeamName> = (0..2 * n).map(|i| if i < n { a.home } else { a.away }).collect();
    let mut robots = Robots::new(config, &teams, a.seed, BusMode::Direct, n).map_err(fail)?;
    robots.set_vision(a.vision, a.seed);
    let mut commands = vec![RobotCommand::default(); 2 * n];
    loop {
        let reached = match a.tick {
            Some(t) => world.tick() >= t,
            None => world.game().state() == GameState::Playing,
        };
        if reached {
            return Ok(world);
        }
        if world.game().over() {
            return Err(fail(format!(
                "the match is over at tick {}, before tick {}; give a smaller --tick",
                world.tick(),
                a.tick.unwrap_or(0)
            )));
        }
        robots.think(&mut world, &mut commands);
        world.step(&commands);
    }
}
