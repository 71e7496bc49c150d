//! `nbhc`: the nbh compiler's command line.
//!
//! `nbhc check FILE...` checks a program: exit 0 when clean (warnings allowed), 1 when there
//! are errors, 2 for usage or I/O problems.
//!
//! `nbhc graph FILE... --format dot|svg -o OUT [--program NAME]` draws the program's agent
//! and layer hierarchy (see docs/graph.md); the same exit codes.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use nbh_compiler::diagnostics::{self, Code, Color};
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
    /// Explain a diagnostic code, e.g. `nbhc explain E0401`.
    Explain {
        /// The code, like E0401 or W0501.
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
        Command::Graph { files, format, out, program } => graph(&files, format, &out, program.as_deref()),
        Command::Explain { code } => explain(&code),
    }
}

fn check(files: &[PathBuf], output: &OutputArgs) -> ExitCode {
    let checked = match nbh_compiler::check_files(files, &mut FsLoader) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!("  = help: check the path; nbhc reads UTF-8 text files");
            return ExitCode::from(2);
        }
    };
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

/// `nbhc graph`: diagnostics like `check` (exit 1), usage and I/O problems exit 2.
fn graph(files: &[PathBuf], format: GraphFormat, out: &std::path::Path, program: Option<&str>) -> ExitCode {
    let checked = match nbh_compiler::check_files(files, &mut FsLoader) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!("  = help: check the path; nbhc reads UTF-8 text files");
            return ExitCode::from(2);
        }
    };
    if checked.has_errors() {
        let color = if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() {
            Color::Always
        } else {
            Color::Never
        };
        let ds = &checked.diagnostics;
        let mut err = std::io::stderr().lock();
        let _ = err.write_all(diagnostics::render_human(&checked.sources, ds, color).as_bytes());
        if let Some(summary) = diagnostics::summary(ds) {
            let _ = writeln!(err, "error: {summary}");
        }
        let _ = writeln!(err, "error: no graph written: fix the errors above first");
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
        std::fs::write(out, text.as_bytes())
    };
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write the graph to `{}`: {e}", out.display());
            eprintln!("  = help: check that the directory exists and is writable, or use `-o -` for stdout");
            ExitCode::from(2)
        }
    }
}

fn explain(code: &str) -> ExitCode {
    match Code::ALL.iter().find(|c| c.as_str().eq_ignore_ascii_case(code)) {
        Some(c) => {
            println!("{}: {}", c.as_str(), c.title());
            println!("See docs/language.md, section \"Diagnostics\", for an example and the fix.");
            ExitCode::SUCCESS
        }
        None => {
            eprintln!("error: `{code}` is not an nbh diagnostic code");
            eprintln!("  = help: codes look like E0401 (errors) or W0501 (warnings); see docs/language.md");
            ExitCode::from(2)
        }
    }
}
