//! UI tests: every `tests/ui/**/*.nbh` is checked and its rendered diagnostics are compared with
//! an insta snapshot (`SOURCE` then `DIAGNOSTICS`, colour off, paths relative to the crate).
//! Files under `tests/ui/valid/` must check without any diagnostic at all.
//!
//! Add a case: write the `.nbh` file, run `cargo insta test -p nbh-compiler --review` (or
//! `INSTA_UPDATE=always cargo test -p nbh-compiler --test ui` and read the new `.snap` files).

use std::path::PathBuf;

use nbh_compiler::diagnostics::{Color, render_human, summary};
use nbh_compiler::loader::FsLoader;

fn render(path: &std::path::Path) -> (String, usize) {
    // Paths relative to the crate, so snapshots do not depend on where the repository lives.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let relative = path.strip_prefix(&root).unwrap_or(path).to_path_buf();
    let checked =
        nbh_compiler::check_files(std::slice::from_ref(&relative), &mut FsLoader).unwrap_or_else(|e| panic!("{e}"));
    let source = std::fs::read_to_string(path).unwrap_or_default();
    let mut text = format!("----- SOURCE\n{source}----- DIAGNOSTICS\n");
    text.push_str(&render_human(&checked.sources, &checked.diagnostics, Color::Never));
    if let Some(s) = summary(&checked.diagnostics) {
        text.push_str(&s);
        text.push('\n');
    }
    (text, checked.diagnostics.len())
}

#[test]
fn ui() {
    insta::glob!("ui/**/*.nbh", |path| {
        let (text, count) = render(path);
        let is_valid = path.components().any(|c| c.as_os_str() == "valid");
        if is_valid {
            assert_eq!(count, 0, "{} must check clean:\n{text}", path.display());
        } else {
            assert!(count > 0, "{} should produce a diagnostic", path.display());
        }
        insta::assert_snapshot!(text);
    });
}

#[test]
fn every_code_has_a_ui_case() {
    use nbh_compiler::diagnostics::Code;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/ui");
    let mut seen = std::collections::BTreeSet::new();
    let mut stack = vec![root];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "nbh") {
                let (text, _) = render(&p);
                for code in Code::ALL {
                    if text.contains(&format!("[{}]", code.as_str())) {
                        seen.insert(code.as_str());
                    }
                }
            }
        }
    }
    // No program gives an internal compiler error (E0901); `diagnostics.rs` tests its rendering.
    let missing: Vec<&str> = Code::ALL
        .iter()
        .filter(|c| !seen.contains(c.as_str()) && **c != Code::InternalError)
        .map(|c| c.as_str())
        .collect();
    assert!(missing.is_empty(), "no UI case shows these codes: {missing:?}");
}
