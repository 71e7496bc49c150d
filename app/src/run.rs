//! `nbh run PROGRAM`: runs a compiled program of `nbh-behaviors` on the virtual clock, with its
//! physical inputs at rest (no simulator is attached yet), and writes its trace as MCAP, CSV
//! and/or a plot. Useful to look at what a program's layers do step by step.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use nbh_runtime::program::Program;
use nbh_runtime::trace::{TraceRecorder, TraceTable};

#[derive(Args)]
pub struct RunArgs {
    /// The program to run.
    #[arg(value_enum)]
    program: ProgramName,
    /// Number of base ticks to run (12 ms each for these programs).
    #[arg(long, default_value_t = 1000)]
    ticks: u64,
    /// Write the trace as MCAP (open it in Foxglove or PlotJuggler).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
    /// Write the trace as CSV.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Plot the activations to FILE.svg or FILE.png.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Pace the ticks on the wall clock (absolute deadlines, SCHED_FIFO and locked memory when
    /// permitted) and print the period jitter and overruns, as on the robot.
    #[arg(long)]
    realtime: bool,
}

/// Physical inputs at rest, outputs dropped: no simulator or robot is attached yet.
struct Idle;

impl<P: Program> nbh_runtime::program::Plant<P> for Idle {
    fn sense(&mut self, _tick: nbh_runtime::clock::Tick, _inputs: &mut P::Inputs) {}
    fn actuate(&mut self, _tick: nbh_runtime::clock::Tick, _outputs: &P::Outputs) {}
}

#[derive(Clone, Copy, ValueEnum)]
enum ProgramName {
    /// `behaviors/programs/example`: one leg with six joints and a player layer.
    Example,
    /// `behaviors/programs/kid_size`: the full KidSize robot.
    KidSize,
}

/// Most ticks a trace keeps in memory (a whole 10-minute half at 83.3 Hz fits).
const MAX_TICKS: u64 = 1 << 20;

pub fn run(args: RunArgs) -> ExitCode {
    if args.ticks == 0 || args.ticks > MAX_TICKS {
        eprintln!("error: --ticks must be between 1 and {MAX_TICKS}, not {}", args.ticks);
        return ExitCode::from(2);
    }
    let result = match args.program {
        ProgramName::Example => execute::<nbh_behaviors::example::example::Robot>(&args),
        ProgramName::KidSize => execute::<nbh_behaviors::kid_size::kid_size::Robot>(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
    }
}

fn execute<P: Program + Default>(args: &RunArgs) -> Result<(), String> {
    let mut program = P::default();
    let mut recorder = TraceRecorder::new(P::SCHEMA, args.ticks).map_err(|e| e.to_string())?;
    if args.realtime {
        let rt = nbh_runtime::clock::RtOptions::default();
        let mut driver = nbh_runtime::clock::WallClockDriver::<P, _>::new(nbh_runtime::clock::SystemClock, &rt);
        let status = driver.realtime();
        println!("real time: SCHED_FIFO {}, memory locked {}", status.sched_fifo, status.memory_locked);
        for warning in &status.warnings {
            eprintln!("warning: {warning}");
        }
        driver.run(&mut program, &mut Idle, args.ticks, Some(&mut recorder));
        println!("{}", driver.report());
    } else {
        let inputs = P::Inputs::default();
        let mut outputs = P::Outputs::default();
        for _ in 0..args.ticks {
            program.step(&inputs, &mut outputs, Some(&mut recorder));
        }
    }
    println!(
        "ran {} ticks of `{}` ({} layers), {} non-finite values held back",
        program.tick(),
        P::SCHEMA.program,
        recorder.layer_count(),
        program.faults()
    );
    if let Some(path) = &args.mcap {
        let file = std::fs::File::create(path).map_err(|e| format!("cannot create `{}`: {e}", path.display()))?;
        nbh_runtime::trace::write_mcap(&recorder, std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.csv {
        let file = std::fs::File::create(path).map_err(|e| format!("cannot create `{}`: {e}", path.display()))?;
        nbh_runtime::trace::write_csv(&recorder, std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.plot {
        nbh_runtime::plot::write_plot(&recorder, path, &Default::default()).map_err(|e| e.to_string())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
