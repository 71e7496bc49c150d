//! The example team of docs/teams.md ("Writing a team without Rust"): the page shows the files
//! exactly as they are, the team stays small, and it checks clean with its tests.

use std::path::{Path, PathBuf};

use nbh_compiler::diagnostics::{Color, render_human};
use nbh_compiler::loader::FsLoader;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(path: &str) -> String {
    std::fs::read_to_string(workspace().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_page_shows_the_example_files_as_they_are() {
    let page = read("docs/teams.md");
    for file in ["behaviors/examples/striker/striker.nbh", "behaviors/examples/striker/tests.nbh"] {
        let text = read(file);
        assert!(page.contains(&format!("```nbh\n{text}```")), "docs/teams.md does not show {file} as it is");
    }
}

#[test]
fn the_example_team_is_short_and_checks_clean_with_its_tests() {
    let team = read("behaviors/examples/striker/striker.nbh");
    // 30 lines of code, besides comments and blank lines (docs/teams.md says so).
    let code = team.lines().filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with("//")).count();
    assert!(code <= 30, "the example team has {code} lines of code");
    let dir = workspace().join("behaviors/examples/striker");
    let roots = [dir.join("striker.nbh"), dir.join("tests.nbh")];
    let checked = nbh_compiler::check_files(&roots, &mut FsLoader).unwrap();
    let rendered = render_human(&checked.sources, &checked.diagnostics, Color::Never);
    assert!(checked.diagnostics.is_empty(), "{rendered}");
    assert_eq!(checked.hir.programs.len(), 1);
    assert_eq!(checked.hir.hardware.as_ref().map(|h| h.inputs.as_str()), Some("nbh_runtime::robot::Inputs"));
    assert_eq!(checked.hir.tests.len(), 2);
}
