//! Loading a program to interpret: a path (a directory: every `.nbh` file in it; or files), checked
//! by the compiler, one program chosen, built into a [`Plan`].
//!
//! Guarantees: a path that cannot be read is [`LoadFailure::Unreadable`] (exit status 2); a program
//! with errors is [`LoadFailure::Rejected`] with the compiler's diagnostics rendered rustc-style,
//! and so is a program the interpreter cannot run, or a choice of program that is missing or
//! ambiguous (exit status 1), each saying what to do; nothing runs before the whole program
//! checked and built.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nbh_compiler::Checked;
use nbh_compiler::diagnostics::{Color, render_human, summary};
use nbh_compiler::loader::FsLoader;

use crate::program::Plan;

/// What to load: files or directories, and optionally the program to run (`PATH:Program`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Source {
    pub paths: Vec<PathBuf>,
    pub program: Option<String>,
}

impl Source {
    /// `PATH` or `PATH:Program`. A path that exists as written is taken whole (so a `:` in a file
    /// name still works); otherwise a suffix `:Name` that is an identifier names the program.
    pub fn parse(arg: &str) -> Source {
        if !Path::new(arg).exists()
            && let Some((path, program)) = arg.rsplit_once(':')
            && !path.is_empty()
            && is_identifier(program)
        {
            return Source { paths: vec![PathBuf::from(path)], program: Some(program.to_string()) };
        }
        Source { paths: vec![PathBuf::from(arg)], program: None }
    }

    /// Whether a command-line argument names a path rather than a team or program name: it
    /// exists, or it looks like one (a `/`, or a `.nbh` file).
    pub fn looks_like_path(arg: &str) -> bool {
        let path = arg.rsplit_once(':').map_or(arg, |(p, _)| p);
        Path::new(arg).exists() || arg.contains('/') || path.ends_with(".nbh") || Path::new(path).is_dir()
    }

    fn describe(&self) -> String {
        let paths: Vec<String> = self.paths.iter().map(|p| p.display().to_string()).collect();
        paths.join(", ")
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Why nothing was loaded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LoadFailure {
    /// A path cannot be read (exit status 2).
    Unreadable(String),
    /// The program does not check, cannot be interpreted or cannot be chosen (exit status 1);
    /// the compiler's diagnostics, rendered, when it does not check.
    Rejected(String),
}

impl LoadFailure {
    /// The exit status a command reports for this failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            LoadFailure::Unreadable(_) => 2,
            LoadFailure::Rejected(_) => 1,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            LoadFailure::Unreadable(m) | LoadFailure::Rejected(m) => m,
        }
    }
}

impl std::fmt::Display for LoadFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

/// A checked program, built for the interpreter.
pub struct Loaded {
    pub plan: Arc<Plan>,
    /// The program's name.
    pub program: String,
    /// The root files that were checked (what they `use` came along).
    pub files: Vec<PathBuf>,
    /// The compiler's warnings, rendered (empty when there are none).
    pub warnings: String,
    pub checked: Checked,
}

/// The `.nbh` files of `paths`: a directory's `.nbh` files (not its subdirectories), in name order,
/// and files as given.
pub fn files_of(paths: &[PathBuf]) -> Result<Vec<PathBuf>, LoadFailure> {
    let mut files = Vec::new();
    for path in paths {
        let meta = std::fs::metadata(path)
            .map_err(|e| LoadFailure::Unreadable(format!("cannot read `{}`: {e}", path.display())))?;
        if meta.is_dir() {
            let entries = std::fs::read_dir(path)
                .map_err(|e| LoadFailure::Unreadable(format!("cannot read the directory `{}`: {e}", path.display())))?;
            let mut found: Vec<PathBuf> = entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "nbh"))
                .collect();
            if found.is_empty() {
                return Err(LoadFailure::Unreadable(format!(
                    "`{}` holds no `.nbh` file: pass a directory of `.nbh` files or the files themselves",
                    path.display()
                )));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(path.clone());
        }
    }
    Ok(files)
}

/// Loads, checks and builds `source`.
pub fn load(source: &Source, color: Color) -> Result<Loaded, LoadFailure> {
    let files = files_of(&source.paths)?;
    let checked =
        nbh_compiler::check_files(&files, &mut FsLoader).map_err(|e| LoadFailure::Unreadable(e.to_string()))?;
    finish(checked, files, source, color)
}

/// Checks and builds in-memory sources (`(name, text)` pairs, `use` among them), for tests.
pub fn load_sources(sources: &[(&str, &str)], program: Option<&str>) -> Result<Loaded, LoadFailure> {
    let checked = nbh_compiler::check_sources(sources);
    let files: Vec<PathBuf> = sources.iter().map(|(n, _)| PathBuf::from(n)).collect();
    let source = Source { paths: files.clone(), program: program.map(str::to_string) };
    finish(checked, files, &source, Color::Never)
}

fn finish(checked: Checked, files: Vec<PathBuf>, source: &Source, color: Color) -> Result<Loaded, LoadFailure> {
    let rendered = render_human(&checked.sources, &checked.diagnostics, color);
    if checked.has_errors() {
        let summary = summary(&checked.diagnostics).unwrap_or_default();
        return Err(LoadFailure::Rejected(format!("{rendered}error: {summary}; `{}` is not run", source.describe())));
    }
    let programs = &checked.hir.programs;
    let names: Vec<&str> = programs.iter().map(|p| p.name.as_str()).collect();
    let chosen = match (&source.program, programs.as_slice()) {
        (Some(name), _) => programs.iter().find(|p| p.name == *name).ok_or_else(|| {
            LoadFailure::Rejected(format!(
                "error: no program `{name}` in {}; it defines {}",
                source.describe(),
                if names.is_empty() { "none".to_string() } else { names.join(", ") }
            ))
        })?,
        (None, [one]) => one,
        (None, []) => {
            return Err(LoadFailure::Rejected(format!(
                "error: {} defines no program: add one, e.g. `program Team {{ period 12 ms; root team: Team; }}`",
                source.describe()
            )));
        }
        (None, _) => {
            return Err(LoadFailure::Rejected(format!(
                "error: {} defines {} programs ({}); choose one with `{}:{}`",
                source.describe(),
                names.len(),
                names.join(", "),
                source.describe(),
                names[0]
            )));
        }
    };
    let plan = Plan::build(&checked.hir, chosen)
        .map_err(|e| LoadFailure::Rejected(format!("error: the interpreter cannot run {}: {e}", source.describe())))?;
    let warnings = match summary(&checked.diagnostics) {
        Some(s) if !checked.diagnostics.is_empty() => format!("{rendered}warning: {s}\n"),
        _ => String::new(),
    };
    Ok(Loaded { plan: Arc::new(plan), program: chosen.name.clone(), files, warnings, checked })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_program_suffix_is_split_off_only_when_the_path_does_not_exist() {
        assert_eq!(
            Source::parse("teams/mine:Striker"),
            Source { paths: vec![PathBuf::from("teams/mine")], program: Some("Striker".into()) }
        );
        assert_eq!(Source::parse("teams/mine").program, None);
        assert_eq!(Source::parse("teams/mine:").program, None);
        assert_eq!(Source::parse("a:b c").program, None);
        assert!(Source::looks_like_path("./x") && Source::looks_like_path("a.nbh:P"));
        assert!(!Source::looks_like_path("nimbro"));
    }
}
