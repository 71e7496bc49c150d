//! `nbhc`: the nbh compiler's command line.
//!
//! `nbhc check FILE...` checks a program: exit 0 when clean (warnings allowed), 1 when there
//! are errors, 2 for usage or I/O problems.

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
