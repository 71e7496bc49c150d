//! `nbhc`: the nbh compiler's command line.
//!
//! `nbhc check FILE...` checks a program: exit 0 when clean (warnings allowed), 1 when there
//! are errors, 2 for usage or I/O problems. `nbhc build FILE... -o DIR` also writes the
//! generated Rust; `nbhc graph FILE... --format dot|svg -o OUT [--program NAME]` draws the
//! agent and layer hierarchy (docs/graph.md); `nbhc plot TRACE -o OUT.svg|png` plots a trace;
//! `nbhc explain CODE` prints the explanation of a diagnostic code (docs/language.md §15.3);
//! `nbhc test FILE|DIR...` runs the `test` blocks in the interpreter (docs/language.md §19): exit 0
//! when every test passes, 1 when one fails, 2 when the files do not check or cannot be read.
#![deny(clippy::unwrap_used)] // code users run: an error names its cause (tests may unwrap, clippy.toml)

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use nbh_compiler::diagnostics::{self, Color};
use nbh_compiler::loader::FsLoader;

#[derive(Parser)]
#[command(name = "nbhc", version, about = "The nbh compiler: checks .nbh behavior programs and lowers them to Rust")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and check .nbh files (and every file they `use`) as one program.
    Check {
        /// The files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Check .nbh files and generate Rust for their programs into a directory.
    Build {
        /// The files to compile (one program set; `use`d files come along).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Directory to write `<program>.rs` into (created if missing); the file is named after the
        /// program, or after the first file's directory when the files define several programs.
        #[arg(short = 'o', long = "out-dir", value_name = "DIR")]
        out_dir: PathBuf,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Plot the behavior activations of a trace (MCAP or CSV) to SVG or PNG, like the paper's Fig. 5.
    Plot {
        /// A trace written by `nbh run --mcap/--csv` (or any nbh program's recorder).
        trace: PathBuf,
        /// The image: `NAME.svg` or `NAME.png`.
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: PathBuf,
        /// Only this time span, in seconds: `--from 2.0 --to 5.0`.
        #[arg(long)]
        from: Option<f64>,
        #[arg(long)]
        to: Option<f64>,
        /// Also draw the desired activations (before inhibition) as lines.
        #[arg(long)]
        desired: bool,
    },
    /// Draw the agent and layer hierarchy of a program (Fig. 5 and 9 of the paper) as DOT or SVG.
    Graph {
        /// The files of the program.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// DOT for Graphviz, or SVG drawn by nbhc itself.
        #[arg(long, value_enum, default_value_t = GraphFormat::Svg)]
        format: GraphFormat,
        /// Where to write the drawing; `-` for stdout.
        #[arg(short = 'o', long = "output", required = true)]
        out: PathBuf,
        /// The program to draw when the files declare several (default: the only one; with
        /// no program at all, the agent definitions are drawn).
        #[arg(long)]
        program: Option<String>,
    },
    /// Check .nbh files and run their `test` blocks in the interpreter (docs/language.md §19).
    Test {
        /// The files, or directories of `.nbh` files (one compilation, with what they `use`).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Colour of the report and of diagnostics: on terminals by default, never when piped or
        /// with NO_COLOR set.
        #[arg(long, value_enum, default_value_t = ColorChoice::Auto)]
        color: ColorChoice,
    },
    /// Explain a diagnostic code with an example and its fix, e.g. `nbhc explain E0401`.
    Explain {
        /// The code, like E0401 or W0501 (any case; the number alone, 0401, also works).
        code: String,
    },
}

#[derive(clap::Args)]
struct OutputArgs {
    /// How to print diagnostics: rustc-style text, or one JSON object per line on stdout.
    #[arg(long, value_enum, default_value_t = MessageFormat::Human)]
    message_format: MessageFormat,
    /// Colour for text output: on terminals by default, never when piped or with NO_COLOR set.
    #[arg(long, value_enum, default_value_t = ColorChoice::Auto)]
    color: ColorChoice,
    /// Treat warnings as errors (exit 1 if there are any).
    #[arg(long)]
    deny_warnings: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum GraphFormat {
    Dot,
    Svg,
}

#[derive(Clone, Copy, ValueEnum)]
enum MessageFormat {
    Human,
    Json,
}

#[derive(Clone, Copy, ValueEnum)]
enum ColorChoice {
    Auto,
    Always,
    Never,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Check { files, output } => check(&files, &output),
        Command::Build { files, out_dir, output } => build(&files, &out_dir, &output),
        Command::Plot { trace, output, from, to, desired } => plot(&trace, &output, from, to, desired),
        Command::Graph { files, format, out, program } => graph(&files, format, &out, program.as_deref()),
        Command::Explain { code } => explain(&code),
        Command::Test { files, color } => test(&files, color),
    }
}

/// `nbhc test`: the report on standard output; diagnostics on standard error, as `check` prints
/// them. Files that do not check run no test (exit 2).
fn test(paths: &[PathBuf], color: ColorChoice) -> ExitCode {
    let files = match nbh_interp::load::files_of(paths) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let checked = match load(&files) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let human = OutputArgs { message_format: MessageFormat::Human, color, deny_warnings: false };
    if checked.has_errors() {
        report(&checked, &human);
        eprintln!("error: no test runs: fix the errors above first");
        return ExitCode::from(2);
    }
    if !checked.diagnostics.is_empty() {
        report(&checked, &human);
    }
    let outcome = match nbh_interp::test_runner::run(&checked) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let color = match color {
        ColorChoice::Always => Color::Always,
        ColorChoice::Never => Color::Never,
        ColorChoice::Auto if std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none() => Color::Always,
        ColorChoice::Auto => Color::Never,
    };
    let text = nbh_interp::test_runner::render(&checked, &outcome, color);
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    ExitCode::from(if outcome.failed() == 0 { 0 } else { 1 })
}

/// Loads and checks `files`; a file that cannot be read is reported here (exit 2).
fn load(files: &[PathBuf]) -> Result<nbh_compiler::Checked, ExitCode> {
    nbh_compiler::check_files(files, &mut FsLoader).map_err(|e| {
        eprintln!("error: {e}");
        eprintln!("  = help: check the path; nbhc reads UTF-8 text files");
        ExitCode::from(2)
    })
}

fn check(files: &[PathBuf], output: &OutputArgs) -> ExitCode {
    let checked = match load(files) {
        Ok(c) => c,
        Err(code) => return code,
    };
    report(&checked, output)
}

fn build(files: &[PathBuf], out_dir: &std::path::Path, output: &OutputArgs) -> ExitCode {
    let (checked, code) = match nbh_compiler::build_files(files, &mut FsLoader) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!("  = help: check the path; nbhc reads UTF-8 text files");
            return ExitCode::from(2);
        }
    };
    let status = report(&checked, output);
    let Some(code) = code else { return status };
    let path = out_dir.join(format!("{}.rs", output_stem(&checked, files)));
    let written = std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create the directory `{}`: {e}", out_dir.display()))
        .and_then(|_| nbh_runtime::output::write_atomic(&path, code.as_bytes()).map_err(|e| e.to_string()));
    match written {
        Ok(()) => {
            eprintln!("wrote {}", path.display());
            status
        }
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!("  = help: check that the output directory is writable");
            ExitCode::from(2)
        }
    }
}

/// The generated file's name: the program's (snake case) when the files define one, else the
/// directory of the first file (a team directory holds several programs), else `programs`.
fn output_stem(checked: &nbh_compiler::Checked, files: &[PathBuf]) -> String {
    if let [program] = checked.hir.programs.as_slice() {
        return nbh_compiler::codegen::names::snake(&program.name);
    }
    let dir = files
        .first()
        .and_then(|f| std::fs::canonicalize(f).ok())
        .and_then(|f| f.parent().and_then(|d| d.file_name()).map(|n| n.to_string_lossy().into_owned()));
    dir.map_or_else(|| "programs".to_string(), |d| nbh_compiler::codegen::names::snake(&d))
}

fn report(checked: &nbh_compiler::Checked, output: &OutputArgs) -> ExitCode {
    let ds = &checked.diagnostics;
    match output.message_format {
        MessageFormat::Json => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(diagnostics::render_json(&checked.sources, ds).as_bytes());
        }
        MessageFormat::Human => {
            let color = match output.color {
                ColorChoice::Always => Color::Always,
                ColorChoice::Never => Color::Never,
                ColorChoice::Auto if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() => {
                    Color::Always
                }
                ColorChoice::Auto => Color::Never,
            };
            let mut err = std::io::stderr().lock();
            let _ = err.write_all(diagnostics::render_human(&checked.sources, ds, color).as_bytes());
            if let Some(summary) = diagnostics::summary(ds) {
                let word = if checked.has_errors() { "error" } else { "warning" };
                let _ = writeln!(err, "{word}: {summary}");
            }
        }
    }
    let failed = checked.has_errors() || (output.deny_warnings && !ds.is_empty());
    ExitCode::from(if failed { 1 } else { 0 })
}

fn plot(
    trace: &std::path::Path,
    output: &std::path::Path,
    from: Option<f64>,
    to: Option<f64>,
    desired: bool,
) -> ExitCode {
    let table = match nbh_runtime::trace::read_trace(trace) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let time_range = match (from, to) {
        (None, None) => None,
        (f, t) => Some((f.unwrap_or(0.0), t.unwrap_or(f64::INFINITY))),
    };
    let options = nbh_runtime::plot::PlotOptions { time_range, show_desired: desired, ..Default::default() };
    match nbh_runtime::plot::write_plot(&table, output, &options) {
        Ok(()) => {
            eprintln!("wrote {}", output.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `nbhc graph`: diagnostics like `check` (exit 1), usage and I/O problems exit 2.
fn graph(files: &[PathBuf], format: GraphFormat, out: &std::path::Path, program: Option<&str>) -> ExitCode {
    let checked = match load(files) {
        Ok(c) => c,
        Err(code) => return code,
    };
    if checked.has_errors() {
        let human = OutputArgs { message_format: MessageFormat::Human, color: ColorChoice::Auto, deny_warnings: false };
        report(&checked, &human);
        eprintln!("error: no graph written: fix the errors above first");
        return ExitCode::from(1);
    }
    let g = match nbh_compiler::graph::Graph::select(&checked.hir, &checked.sources, program) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let text = match format {
        GraphFormat::Dot => nbh_compiler::graph::dot::render(&g),
        GraphFormat::Svg => nbh_compiler::graph::svg::render(&nbh_compiler::graph::layout::layout(&g)),
    };
    let written = if out == std::path::Path::new("-") {
        std::io::stdout().lock().write_all(text.as_bytes())
    } else {
        nbh_runtime::output::write_atomic(out, text.as_bytes()).map_err(std::io::Error::other)
    };
    match written {
        Ok(()) => {
            if out != std::path::Path::new("-") {
                eprintln!("wrote {}", out.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write the graph to `{}`: {e}", out.display());
            eprintln!("  = help: check that the directory exists and is writable, or use `-o -` for stdout");
            ExitCode::from(2)
        }
    }
}

/// `nbhc explain CODE`: the code's entry of docs/language.md §15.3 (embedded in the compiler),
/// for `E0401`, `e0401` or `0401`; an unknown code exits 2.
fn explain(code: &str) -> ExitCode {
    let Some(c) = nbh_compiler::explain::parse_code(code) else {
        eprintln!("error: `{code}` is not an nbh diagnostic code");
        eprintln!("  = help: codes look like E0401 (errors) or W0501 (warnings); see docs/language.md");
        return ExitCode::from(2);
    };
    // Every code has an entry (tested); the title is what is left if the docs ever lose one.
    let text = nbh_compiler::explain::explanation(c)
        .unwrap_or_else(|| format!("{}: {}\nSee docs/language.md, section \"Diagnostics\".\n", c.as_str(), c.title()));
    // A closed pipe (`nbhc explain E0401 | head`) is not an error worth a panic.
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    ExitCode::SUCCESS
}
