//! Records the demo program for 10 s of logical time and writes its trace as MCAP, CSV, SVG and
//! PNG: `cargo run -p nbh-runtime --example demo_trace -- OUT_DIR` (default `target/demo-trace`).

use std::path::PathBuf;
use std::process::ExitCode;

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::plot::{PlotOptions, activations_png, activations_svg};
use nbh_runtime::trace::{TraceRecorder, write_csv, write_mcap};

fn main() -> ExitCode {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/demo-trace".into()));
    match run(&dir) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(dir: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    const TICKS: u64 = 834; // 10 s at 12 ms
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, TICKS)?;
    VirtualClock::new().run(&mut DemoProgram::new(), &mut DemoPlant::new(), TICKS, Some(&mut rec));
    std::fs::create_dir_all(dir)?;
    write_mcap(&rec, std::fs::File::create(dir.join("demo.mcap"))?)?;
    write_csv(&rec, std::io::BufWriter::new(std::fs::File::create(dir.join("demo.csv"))?))?;
    let options = PlotOptions::default();
    std::fs::write(dir.join("demo.svg"), activations_svg(&rec, &options))?;
    std::fs::write(dir.join("demo.png"), activations_png(&rec, &options))?;
    println!("wrote demo.mcap, demo.csv, demo.svg and demo.png to {}", dir.display());
    Ok(())
}
