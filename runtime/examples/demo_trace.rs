//! Records the demo program for 10 s of logical time and writes its trace as MCAP, CSV, SVG and
//! PNG: `cargo run -p nbh-runtime --example demo_trace -- OUT_DIR` (default `target/demo-trace`).
//! Each file appears whole or not at all (`output::AtomicFile`): a failed or interrupted run never
//! leaves a truncated file, nor replaces an older one.

use std::path::PathBuf;
use std::process::ExitCode;

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::output::AtomicFile;
use nbh_runtime::plot::{PlotOptions, write_plot};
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
    let mut mcap = AtomicFile::create(&dir.join("demo.mcap"))?;
    write_mcap(&rec, &mut mcap)?;
    mcap.commit()?;
    let mut csv = AtomicFile::create(&dir.join("demo.csv"))?;
    write_csv(&rec, &mut csv)?;
    csv.commit()?;
    // `write_plot` writes through an `AtomicFile` too; the extension picks SVG or PNG.
    let options = PlotOptions::default();
    write_plot(&rec, &dir.join("demo.svg"), &options)?;
    write_plot(&rec, &dir.join("demo.png"), &options)?;
    println!("wrote demo.mcap, demo.csv, demo.svg and demo.png to {}", dir.display());
    Ok(())
}
