//! The nbh compiler: `.nbh` behavior programs in, checked programs and Rust code out.
//!
//! The pipeline, one module per pass:
//!
//! 1. [`loader`]: read the root files and everything they `use`;
//! 2. [`parse`]: text → [`parse::ast`] with every syntax error reported (pest grammar
//!    `parse/nbh.pest`, Pratt parsing of expressions, recovery per statement);
//! 3. [`resolve`]: one global namespace of items, type names → [`hir::Ty`];
//! 4. [`check`]: names, types, rates, inhibition, master/slave, phases → [`hir::Hir`];
//! 5. [`lower`]: one program → the instance-level [`ir::Ir`] with its static schedule;
//! 6. [`codegen`]: HIR and IR → Rust source (quote → syn → prettyplease);
//! 7. [`testplan`]: each `test` block, checked with the program, as a plan for a runner;
//! 8. [`diagnostics`]: every problem as one [`diagnostics::Diagnostic`] type with stable codes,
//!    rendered for terminals or as JSON.
//!
//! The library has no CLI dependencies: `behaviors/build.rs` links it directly.
#![deny(clippy::unwrap_used)] // library code: an error names its cause (tests may unwrap, clippy.toml)

pub mod check;
pub mod codegen;
pub mod diagnostics;
pub mod expand;
pub mod explain;
pub mod graph;
pub mod hir;
pub mod ir;
pub mod loader;
pub mod lower;
pub mod parse;
pub mod resolve;
pub mod span;
pub mod suggest;
pub mod synth;
pub mod testplan;

use std::path::PathBuf;

use diagnostics::{Diagnostic, Diagnostics};
use loader::{LoadError, Loader};
use span::SourceMap;

/// The result of checking a set of files.
pub struct Checked {
    pub sources: SourceMap,
    pub hir: hir::Hir,
    /// Sorted by position; errors and warnings.
    pub diagnostics: Vec<Diagnostic>,
    /// Files that hold `test` blocks and nothing of a program (only tests and `use`s): the
    /// generated code does not name them, so adding tests beside a program changes none of it.
    pub test_files: Vec<span::FileId>,
}

impl Checked {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// Stack for the compiler thread: recursion is bounded by the parser's depth limits, but the
/// bounds are generous and test threads have small stacks.
const STACK_BYTES: usize = 256 << 20;

/// Loads, parses and checks `roots` and everything they `use`.
pub fn check_files(roots: &[PathBuf], loader: &mut (dyn Loader + Send)) -> Result<Checked, LoadError> {
    on_big_stack(move || {
        let mut loaded = loader::load(roots, loader)?;
        let mut diags = Diagnostics::new();
        for d in std::mem::take(&mut loaded.diagnostics) {
            diags.push(d);
        }
        expand::expand(&mut loaded.files, &mut diags);
        let hir = check::check(&loaded.files, &mut diags);
        let mut diagnostics = diags.finish();
        // Like rustc's lints, warnings wait until the program is otherwise correct: next to
        // errors they are mostly consequences of them.
        if diagnostics.iter().any(Diagnostic::is_error) {
            diagnostics.retain(Diagnostic::is_error);
        }
        let test_files = loaded
            .files
            .iter()
            .enumerate()
            .filter(|(_, f)| {
                use parse::ast::Item;
                f.items.iter().any(|i| matches!(i, Item::Test(_)))
                    && f.items.iter().all(|i| matches!(i, Item::Test(_) | Item::Use(_)))
            })
            .map(|(i, _)| span::FileId(i as u32))
            .collect();
        Ok(Checked { sources: loaded.sources, hir, diagnostics, test_files })
    })
}

/// Checks `roots` and, when there is no error, generates the Rust for all their programs.
/// `Ok(None)` means the check reported errors (they are in `Checked::diagnostics`).
pub fn build_files(
    roots: &[PathBuf],
    loader: &mut (dyn Loader + Send),
) -> Result<(Checked, Option<String>), LoadError> {
    let checked = check_files(roots, loader)?;
    if checked.has_errors() {
        return Ok((checked, None));
    }
    let names: Vec<String> = checked
        .sources
        .files()
        .filter(|(id, _)| !checked.test_files.contains(id))
        .map(|(_, f)| f.name.clone())
        .collect();
    let hir = &checked.hir;
    let code = codegen::generate(hir, &names);
    match code {
        Ok(code) => Ok((checked, Some(code))),
        // The check guarantees what code generation needs (clashing Rust names are E0424
        // there), so a failure here is the compiler's, not the program's.
        Err(e) => {
            let mut checked = checked;
            checked.diagnostics.push(Diagnostic::internal(format!("code generation failed: {e}")));
            Ok((checked, None))
        }
    }
}

/// Checks in-memory sources (`(name, text)` pairs); `use` resolves among them.
pub fn check_sources(sources: &[(&str, &str)]) -> Checked {
    let mut memory = loader::MemoryLoader::new(sources.iter().map(|(n, t)| (n.to_string(), t.to_string())));
    let roots: Vec<PathBuf> = sources.iter().map(|(n, _)| PathBuf::from(n)).collect();
    match check_files(&roots, &mut memory) {
        Ok(c) => c,
        // Unreachable: every root is in memory. Keep the contract anyway.
        Err(e) => Checked {
            sources: SourceMap::new(),
            hir: hir::Hir::default(),
            test_files: Vec::new(),
            diagnostics: vec![Diagnostic::internal(format!("an in-memory source could not be loaded: {e}"))],
        },
    }
}

pub(crate) fn on_big_stack<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|scope| {
        match std::thread::Builder::new().name("nbh-compiler".into()).stack_size(STACK_BYTES).spawn_scoped(scope, f) {
            Ok(handle) => match handle.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            },
            Err(_) => unreachable_thread(),
        }
    })
}

#[cold]
fn unreachable_thread() -> ! {
    // Spawning fails only when the OS is out of threads or memory; nothing sensible is left.
    panic!("nbh: cannot start the compiler thread (out of memory or threads)")
}
