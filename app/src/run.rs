//! `nbh run PROGRAM`: runs a program on the virtual clock and writes its trace as MCAP, CSV and/or
//! a plot. Useful to look at what a program's layers do step by step.
//!
//! `PROGRAM` is a compiled program of `nbh-behaviors` (`example`, `kid-size`), whose physical
//! inputs stay at rest, or a path to any program's `.nbh` files (a directory, files, or
//! `PATH:Program`), which is checked (the compiler's diagnostics and exit status 1 when it has
//! errors) and run by the interpreter; its inputs come per port from `--inputs FILE` (CSV or MCAP,
//! see `nbh_interp::inputs` and docs/interpreter.md), the ports no column names at their defaults.
//!
//! Every output is opened (as an `AtomicFile`) before the first tick, and the inputs file read
//! whole, so a bad path or file fails at once (exit 2), and outputs appear whole when the run is
//! over, or not at all. MCAP and CSV stream during the run (`TraceStream`) in bounded memory;
//! only a plot keeps the whole trace in memory.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use nbh_interp::inputs::InputFeed;
use nbh_runtime::output::AtomicFile;
use nbh_runtime::program::Program;
use nbh_runtime::trace::{CsvSink, McapOptions, McapSink, MemorySink, TraceLayout, TraceRecorder, TraceStream};

#[derive(Args)]
pub struct RunArgs {
    /// The program: `example` or `kid-size` (compiled), or a path to `.nbh` files (a directory,
    /// files, or `PATH:Program`), run by the interpreter.
    program: String,
    /// Number of base ticks to run (12 ms each for the shipped programs).
    #[arg(long, default_value_t = 1000)]
    ticks: u64,
    /// Physical inputs per port, from a CSV or MCAP trace file whose columns are named by port
    /// (`ball.pos.x`, `servo[3].temperature`); only for a program given by path.
    #[arg(long, value_name = "FILE")]
    inputs: Option<PathBuf>,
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
    /// permitted) and print the period jitter and overruns, as on the robot (compiled programs).
    #[arg(long)]
    realtime: bool,
}

/// Physical inputs at rest, outputs dropped: no simulator or robot is attached yet.
struct Idle;

impl<P: Program> nbh_runtime::program::Plant<P> for Idle {
    fn sense(&mut self, _tick: nbh_runtime::clock::Tick, _inputs: &mut P::Inputs) {}
    fn actuate(&mut self, _tick: nbh_runtime::clock::Tick, _outputs: &P::Outputs) {}
}

/// The compiled programs `nbh run` knows by name.
const COMPILED: [(&str, &str); 2] = [
    ("example", "`behaviors/programs/example`: one leg with six joints and a player layer"),
    ("kid-size", "`behaviors/programs/kid_size`: the full KidSize robot"),
];

/// Most ticks of a run (a billion: 139 days at 12 ms; MCAP and CSV stream in bounded memory).
const MAX_TICKS: u64 = 1_000_000_000;

/// Most ticks of a run with `--plot`, whose whole trace stays in memory (a 10-minute half of the
/// KidSize robot at 83.3 Hz fits).
const MAX_PLOT_TICKS: u64 = 1 << 20;

pub fn run(args: RunArgs) -> ExitCode {
    let max = if args.plot.is_some() { MAX_PLOT_TICKS } else { MAX_TICKS };
    if args.ticks == 0 || args.ticks > max {
        let with = if args.plot.is_some() { " with --plot" } else { "" };
        eprintln!("error: --ticks must be between 1 and {max}{with}, not {}", args.ticks);
        return ExitCode::from(2);
    }
    let compiled = COMPILED.iter().any(|(name, _)| *name == args.program);
    let result = if compiled && args.inputs.is_some() {
        Err("--inputs feeds a program given by path (e.g. `nbh run behaviors/programs/example --inputs FILE`); \
             the compiled programs run with their inputs at rest"
            .to_string())
    } else if args.program == "example" {
        execute::<nbh_behaviors::example::example::Robot>(&args)
    } else if args.program == "kid-size" {
        execute::<nbh_behaviors::kid_size::kid_size::Robot>(&args)
    } else if nbh_interp::Source::looks_like_path(&args.program) {
        return interpret(&args);
    } else {
        let known: Vec<String> = COMPILED.iter().map(|(n, what)| format!("`{n}` ({what})")).collect();
        Err(format!(
            "unknown program `{}`: give {} or a path to a program's `.nbh` files",
            args.program,
            known.join(", ")
        ))
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
    }
}

/// The outputs asked for, as one sink: MCAP, CSV, and the whole trace in memory for a plot.
type RunSink = (Option<McapSink<AtomicFile>>, Option<CsvSink<AtomicFile>>, Option<MemorySink>);

/// Opens the outputs, runs `ticks` (given the recorder when anything is recorded), writes them.
fn with_outputs(
    args: &RunArgs,
    program: &str,
    layout: TraceLayout,
    ticks: impl FnOnce(Option<&mut TraceRecorder>),
) -> Result<(), String> {
    // Every output is opened before the first tick.
    if let Some(path) = &args.plot {
        nbh_runtime::plot::check_plot_path(path).map_err(|e| e.to_string())?;
    }
    let open = |path: &Option<PathBuf>| path.as_deref().map(AtomicFile::create).transpose().map_err(|e| e.to_string());
    let (mcap, csv, plot) = (open(&args.mcap)?, open(&args.csv)?, open(&args.plot)?);
    let mcap =
        mcap.map(|file| McapSink::new(file, program, McapOptions::default())).transpose().map_err(|e| e.to_string())?;
    let sink: RunSink = (mcap, csv.map(CsvSink::new), plot.is_some().then(MemorySink::new));
    let recording = sink.0.is_some() || sink.1.is_some() || sink.2.is_some();
    let stream = TraceStream::new(sink).map_err(|e| e.to_string())?;
    let mut recorder = if recording { Some(stream.recorder(layout).map_err(|e| e.to_string())?) } else { None };
    ticks(recorder.as_mut());
    let (mcap, csv, memory) = stream.finish(recorder).map_err(|e| e.to_string())?;
    let wrote = |path: &Option<PathBuf>| println!("wrote {}", path.as_deref().unwrap_or(Path::new("")).display());
    if let Some(sink) = mcap {
        sink.into_inner().commit().map_err(|e| e.to_string())?;
        wrote(&args.mcap);
    }
    if let Some(sink) = csv {
        sink.into_inner().commit().map_err(|e| e.to_string())?;
        wrote(&args.csv);
    }
    if let (Some(file), Some(memory)) = (plot, memory) {
        nbh_runtime::plot::write_plot_to(&memory.into_trace(), file, &Default::default()).map_err(|e| e.to_string())?;
        wrote(&args.plot);
    }
    Ok(())
}

fn execute<P: Program + Default>(args: &RunArgs) -> Result<(), String> {
    with_outputs(args, P::SCHEMA.program, TraceLayout::from_schema(P::SCHEMA), |mut recorder| {
        let mut program = P::default();
        if args.realtime {
            let rt = nbh_runtime::clock::RtOptions::default();
            let mut driver = nbh_runtime::clock::WallClockDriver::<P, _>::new(nbh_runtime::clock::SystemClock, &rt);
            let status = driver.realtime();
            println!("real time: SCHED_FIFO {}, memory locked {}", status.sched_fifo, status.memory_locked);
            for warning in &status.warnings {
                eprintln!("warning: {warning}");
            }
            driver.run(&mut program, &mut Idle, args.ticks, recorder.as_deref_mut());
            println!("{}", driver.report());
        } else {
            let inputs = P::Inputs::default();
            let mut outputs = P::Outputs::default();
            for _ in 0..args.ticks {
                program.step(&inputs, &mut outputs, recorder.as_deref_mut());
            }
        }
        println!(
            "ran {} ticks of `{}` ({} layers), {} non-finite values held back",
            program.tick(),
            P::SCHEMA.program,
            P::SCHEMA.layers.len(),
            program.faults()
        );
    })
}

/// `nbh run PATH`: check, build, feed the inputs file, run in the interpreter.
fn interpret(args: &RunArgs) -> ExitCode {
    let fail = |code: u8, message: &str| {
        eprintln!("{}", message.trim_end());
        ExitCode::from(code)
    };
    if args.realtime {
        return fail(
            2,
            "error: --realtime paces the compiled programs (`example`, `kid-size`); a program given by path runs on the virtual clock",
        );
    }
    let source = nbh_interp::Source::parse(&args.program);
    let loaded = match nbh_interp::load(&source, nbh_app::cli::diagnostic_color()) {
        Ok(l) => l,
        Err(failure) => return fail(failure.exit_code(), failure.message()),
    };
    eprint!("{}", loaded.warnings);
    let plan = loaded.plan;
    let mut feed = match args.inputs.as_deref().map(|path| InputFeed::read(path, &plan)).transpose() {
        Ok(f) => f,
        Err(e) => return fail(2, &format!("error: {e}")),
    };
    println!(
        "program `{}` of `{}` ({} file{}), interpreted{}",
        loaded.program,
        args.program,
        loaded.files.len(),
        if loaded.files.len() == 1 { "" } else { "s" },
        match (&feed, &args.inputs) {
            (Some(f), Some(path)) => format!("; inputs: {} columns of {}", f.columns(), path.display()),
            _ => "; inputs at their defaults".to_string(),
        }
    );
    let mut machine = nbh_interp::Machine::new(plan.clone());
    let result = with_outputs(args, plan.program(), plan.trace_layout().clone(), |mut recorder| {
        for tick in 0..args.ticks {
            if let Some(feed) = feed.as_mut() {
                feed.apply(tick, machine.inputs_mut());
            }
            machine.step(recorder.as_deref_mut());
        }
        println!(
            "ran {} ticks of `{}` ({} layers), {} non-finite values held back",
            machine.tick(),
            plan.program(),
            plan.trace_layout().layers.len(),
            machine.faults()
        );
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => fail(2, &format!("error: {message}")),
    }
}
