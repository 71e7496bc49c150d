//! The `test` blocks of `.nbh` files run in the interpreter (`nbh_interp::test_runner`, what
//! `nbhc test` runs): every shipped team and the example team pass their tests; the runner's
//! timing (writes before a tick, expectations after it, inputs held, a fresh robot per test);
//! snapshots of the report of failed expectations.

use std::path::{Path, PathBuf};

use nbh_compiler::Checked;
use nbh_compiler::diagnostics::{Color, render_human};
use nbh_compiler::loader::FsLoader;
use nbh_interp::test_runner::{self, Outcome};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn check_dir(dir: &Path) -> Checked {
    let files = nbh_interp::load::files_of(&[dir.to_path_buf()]).unwrap_or_else(|e| panic!("{e}"));
    let checked = nbh_compiler::check_files(&files, &mut FsLoader).unwrap_or_else(|e| panic!("{e}"));
    assert!(!checked.has_errors(), "{}", render_human(&checked.sources, &checked.diagnostics, Color::Never));
    checked
}

fn check_sources(sources: &[(&str, &str)]) -> Checked {
    let checked = nbh_compiler::check_sources(sources);
    assert!(!checked.has_errors(), "{}", render_human(&checked.sources, &checked.diagnostics, Color::Never));
    checked
}

fn run(checked: &Checked) -> (Outcome, String) {
    let outcome = test_runner::run(checked).unwrap_or_else(|e| panic!("{e}"));
    let report = test_runner::render(checked, &outcome, Color::Never);
    (outcome, report)
}

#[test]
fn every_shipped_team_and_the_example_pass_their_tests() {
    let mut dirs: Vec<PathBuf> = Vec::new();
    for parent in ["behaviors/programs", "behaviors/examples"] {
        let mut found: Vec<PathBuf> = std::fs::read_dir(workspace().join(parent))
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        found.sort();
        dirs.extend(found);
    }
    let mut counts = Vec::new();
    for dir in dirs {
        let checked = check_dir(&dir);
        if checked.hir.tests.is_empty() {
            continue;
        }
        let (outcome, report) = run(&checked);
        assert_eq!(outcome.failed(), 0, "{}:\n{report}", dir.display());
        assert!(report.ends_with(&format!("test result: ok. {} passed; 0 failed\n", outcome.passed())), "{report}");
        counts.push((dir.file_name().unwrap().to_string_lossy().into_owned(), outcome.passed()));
    }
    // The teams carry tests of their main behaviors; none may lose them unnoticed.
    let count = |name: &str| counts.iter().find(|(n, _)| n == name).map_or(0, |(_, c)| *c);
    assert!(
        count("nimbro") >= 10 && count("chaser") >= 6 && count("osaka") >= 5 && count("striker") >= 2,
        "{counts:?}"
    );
}

/// A program whose values a test can predict tick by tick: a counter of its own steps, an input
/// copied through, a layer at twice the base period.
const COUNTER: &str = r#"
hardware { in x: real; out y: real; out steps: int; }
agent Counter {
    layer fast period 12 ms {
        input x = x;
        sensor count: int = prev(count) + 1 init 0;
        actuator y: real = 0.0 -> y;
        actuator steps: int = 0 -> steps;
        behavior Copy { activation = 1; y <- x; steps <- count; }
    }
}
agent Robot {
    part counter: Counter;
    layer slow period 24 ms {
        sensor seen = last(counter.count);
        actuator mode: bool = false;
        behavior Quarter { activation = if seen % 4 == 1 { 1 } else { 0 }; mode <- true; }
    }
}
program P { period 12 ms; root robot: Robot; }
"#;

#[test]
fn writes_come_before_their_tick_and_expectations_after_it() {
    let tests = r#"use "counter.nbh";
    test "timing" {
        // Tick 0: the write is read in the same tick, the counter has counted tick 0.
        at 0 s: x = 1.5, expect y == 1.5, expect steps == 1, expect x == 1.5;
        // The input keeps its value until written again.
        at 36 ms: expect y == 1.5, expect steps == 4;
        at 48 ms: x = -2.0, expect y == -2.0, expect steps == 5;
        // The 24 ms layer ran at tick 4 (seen 5) and keeps its values at tick 5.
        after 12 ms: expect active(Quarter) == 1.0, expect slow.seen == 5, expect robot.slow.mode;
        after 12 ms: expect active(Quarter) == 0.0, expect seen == 7, expect !mode;
    }
    test "a fresh robot for every test" {
        at 0 s: expect steps == 1, expect y == 0.0;
    }"#;
    let checked = check_sources(&[("counter.nbh", COUNTER), ("tests.nbh", tests)]);
    let (outcome, report) = run(&checked);
    assert_eq!(outcome.failed(), 0, "{report}");
    assert_eq!(outcome.passed(), 2);
}

/// Expectations that fail: once and over a range, with the values read, a NaN, a division by zero.
const FAILING: &str = r#"use "counter.nbh";
test "the copy is late" {
    at 0 s: x = 1.0;
    at 0 s: expect y == 1.0 && steps > 1, expect x > 0.0;
}
test "a range that fails at some ticks" {
    during 0 s .. 0.1 s: expect steps % 3 != 0 || active(Quarter) < 0.5;
}
test "values that cannot be computed" {
    at 0 s: x = 0.0;
    at 12 ms: expect 10 / (steps - 2) > 0;
    at 0.1 s: x = 1.0e308;
    after 0 s: expect y * 10.0 > 0.0;
}
test "this one passes" {
    at 0 s: expect steps == 1;
}
"#;

#[test]
fn failed_expectations_are_shown_at_their_place_with_the_values_they_read() {
    let checked = check_sources(&[("counter.nbh", COUNTER), ("failing.nbh", FAILING)]);
    let (outcome, report) = run(&checked);
    assert_eq!((outcome.passed(), outcome.failed()), (1, 3));
    let failures: Vec<(usize, u64, u64)> = outcome
        .results
        .iter()
        .flat_map(|r| r.failures.iter().map(move |f| (r.test, f.tick, f.failing_ticks)))
        .collect();
    // Ticks 0 to 8 have steps 1 to 9; `steps % 3 == 0` at ticks 2, 5 and 8, where `Quarter`
    // (`seen % 4 == 1` of the 24 ms layer's latest step, at ticks 2, 4 and 8) is 0, 1 and 1.
    assert_eq!(failures, [(0, 0, 1), (1, 5, 2), (2, 1, 1), (2, 9, 1)]);
    insta::assert_snapshot!(report);
}

#[test]
fn the_tests_in_the_language_reference_pass() {
    let doc = std::fs::read_to_string(workspace().join("docs/language.md")).unwrap();
    let lines: Vec<&str> = doc.lines().collect();
    let mut ran = 0;
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() == "<!-- expect: clean -->" && lines.get(i + 1).is_some_and(|l| l.starts_with("```nbh")) {
            let start = i + 2;
            let end = start + lines[start..].iter().position(|l| l.starts_with("```")).unwrap();
            let body = lines[start..end].join("\n") + "\n";
            if body.contains("\ntest \"") {
                let name = format!("language_md_line{start}.nbh");
                let checked = check_sources(&[(name.as_str(), body.as_str())]);
                let (outcome, report) = run(&checked);
                assert_eq!(outcome.failed(), 0, "docs/language.md line {start}:\n{report}");
                ran += outcome.passed();
            }
            i = end;
        }
        i += 1;
    }
    assert!(ran >= 7, "only {ran} tests in docs/language.md");
}
