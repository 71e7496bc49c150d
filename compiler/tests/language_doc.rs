//! docs/language.md and the README stay true: every ```nbh block is checked, and must give exactly
//! the diagnostic codes its `<!-- expect: ... -->` comment names (`clean` for none). Blocks marked
//! `<!-- file: NAME -->` are support files that other blocks `use`. `<!-- expect: CODES; build -->`
//! also generates the Rust, as `nbhc build` does (a failure of code generation is only found there).
//!
//! The entries of §15.3 ("Every code"), which `nbhc explain` prints, are checked for their shape:
//! one per code of `Code::ALL`, titled like the code table, with prose, an example that gives
//! exactly that code, "To fix it", and (except where only prose can say the fix) an example that
//! checks clean; `nbhc explain` prints every one of their examples.

use std::collections::BTreeSet;
use std::path::PathBuf;

use nbh_compiler::diagnostics::{Code, Color, render_human};

#[test]
fn every_example_of_the_language_reference_gives_what_it_claims() {
    let checked = check_examples("docs/language.md");
    assert!(checked >= 110, "only {checked} checked examples");
}

#[test]
fn the_readme_program_checks_clean() {
    assert_eq!(check_examples("README.md"), 1);
}

/// Codes whose fix is a change outside the program (the file system), said in prose only.
const FIX_IN_PROSE: &[Code] = &[Code::UseNotFound];

/// Codes that no program gives (internal compiler errors): prose and "To fix it" only.
const NO_EXAMPLE: &[Code] = &[Code::InternalError];

#[test]
fn every_code_has_an_entry_with_prose_an_example_and_a_fix() {
    let doc = read("docs/language.md");
    let mut failures = Vec::new();
    for &code in Code::ALL {
        let Some(entry) = entry(&doc, code) else {
            failures.push(format!("{}: no `#### {} {}` entry", code.as_str(), code.as_str(), code.title()));
            continue;
        };
        let problems = entry_problems(code, &entry);
        failures.extend(problems.into_iter().map(|p| format!("{} (line {}): {p}", code.as_str(), entry.line)));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn no_entry_for_a_code_that_does_not_exist() {
    let documented = nbh_compiler::explain::documented();
    let all: BTreeSet<&str> = Code::ALL.iter().map(|c| c.as_str()).collect();
    let stale: Vec<&&str> = documented.iter().filter(|c| !all.contains(**c)).collect();
    assert!(stale.is_empty(), "docs/language.md explains codes that do not exist: {stale:?}");
    let unique: BTreeSet<&&str> = documented.iter().collect();
    assert_eq!(unique.len(), documented.len(), "a code has two entries: {documented:?}");
}

/// One `#### CODE title` entry of the reference, as written (with its annotations).
struct Entry {
    /// Line number of the heading, from 1.
    line: usize,
    title: String,
    /// Paragraphs of prose, in order, before the first example.
    prose_before_examples: usize,
    /// `(expectation, body)` of each nbh block, in order.
    examples: Vec<(String, String)>,
    /// Whether a paragraph starting "To fix it" follows the first example.
    fix_after_first_example: bool,
}

fn entry(doc: &str, code: Code) -> Option<Entry> {
    let lines: Vec<&str> = doc.lines().collect();
    let heading = format!("#### {} ", code.as_str());
    let start = lines.iter().position(|l| l.starts_with(&heading))?;
    let mut entry = Entry {
        line: start + 1,
        title: lines[start][heading.len()..].trim().to_string(),
        prose_before_examples: 0,
        examples: Vec::new(),
        fix_after_first_example: false,
    };
    let mut expect = String::new();
    let mut i = start + 1;
    let mut paragraph_open = false;
    while i < lines.len() && !lines[i].starts_with('#') {
        let line = lines[i].trim();
        if let Some(arg) = line.strip_prefix("<!-- expect:").and_then(|r| r.strip_suffix("-->")) {
            expect = arg.trim().to_string();
        } else if line.starts_with("```") {
            let mut body = String::new();
            i += 1;
            while i < lines.len() && !lines[i].starts_with("```") {
                body.push_str(lines[i]);
                body.push('\n');
                i += 1;
            }
            entry.examples.push((std::mem::take(&mut expect), body));
        } else if line.is_empty() {
            paragraph_open = false;
        } else if !paragraph_open {
            paragraph_open = true;
            if line.starts_with("To fix it") && (!entry.examples.is_empty() || NO_EXAMPLE.contains(&code)) {
                entry.fix_after_first_example = true;
            } else if entry.examples.is_empty() {
                entry.prose_before_examples += 1;
            }
        }
        i += 1;
    }
    Some(entry)
}

fn entry_problems(code: Code, entry: &Entry) -> Vec<String> {
    let mut problems = Vec::new();
    if entry.title != code.title() {
        problems.push(format!("titled `{}`, but the code table says `{}`", entry.title, code.title()));
    }
    if entry.prose_before_examples == 0 {
        problems.push("no prose before the first example".to_string());
    }
    let codes_of = |expect: &str| expect.split(';').next().unwrap_or("").trim().to_string();
    if NO_EXAMPLE.contains(&code) {
        if !entry.examples.is_empty() {
            problems.push("an example of a code that no program gives".to_string());
        }
        if !entry.fix_after_first_example {
            problems.push("no \"To fix it\"".to_string());
        }
        return problems;
    }
    match entry.examples.first() {
        None => problems.push("no example".to_string()),
        Some((expect, _)) if codes_of(expect) != code.as_str() => {
            problems.push(format!("the first example expects `{expect}`, not exactly {}", code.as_str()))
        }
        Some(_) => {}
    }
    if !entry.fix_after_first_example {
        problems.push("no \"To fix it\" after the example".to_string());
    }
    let fixes: Vec<&(String, String)> = entry.examples.iter().skip(1).collect();
    if let Some((expect, _)) = fixes.iter().find(|(e, _)| codes_of(e) != "clean") {
        problems.push(format!("a fix example expects `{expect}`, not `clean`"));
    }
    if fixes.is_empty() && !FIX_IN_PROSE.contains(&code) {
        problems.push("no fixed example (`<!-- expect: clean -->`) after \"To fix it\"".to_string());
    }
    let explained = nbh_compiler::explain::explanation(code).unwrap_or_default();
    for (_, body) in &entry.examples {
        if !explained.contains(body.as_str()) {
            problems.push(format!("`nbhc explain` does not print the example\n{body}"));
        }
    }
    problems
}

fn read(doc: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(doc);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{doc}: {e}"))
}

/// Checks every example of the markdown file `doc` (relative to the workspace root) and returns
/// how many there were.
fn check_examples(doc: &str) -> usize {
    let text = read(doc);
    let lines: Vec<&str> = text.lines().collect();
    let mut pending: Option<(String, String)> = None;
    let mut support: Vec<(String, String)> = Vec::new();
    let mut cases: Vec<(usize, String, String)> = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        if let Some(rest) = line.strip_prefix("<!--").and_then(|r| r.strip_suffix("-->")) {
            let rest = rest.trim();
            for kind in ["expect:", "file:"] {
                if let Some(arg) = rest.strip_prefix(kind) {
                    pending = Some((kind.to_string(), arg.trim().to_string()));
                }
            }
        } else if line.starts_with("```nbh") {
            let start = i + 1;
            let mut body = String::new();
            i += 1;
            while i < lines.len() && !lines[i].starts_with("```") {
                body.push_str(lines[i]);
                body.push('\n');
                i += 1;
            }
            let (kind, arg) =
                pending.take().unwrap_or_else(|| panic!("line {start}: an nbh block needs an expect or file comment"));
            if kind == "file:" {
                support.push((arg, body));
            } else {
                cases.push((start, arg, body));
            }
        }
        i += 1;
    }
    let mut failures = Vec::new();
    for (line, expect, body) in &cases {
        let mut parts = expect.split(';');
        let codes = parts.next().unwrap_or("").trim();
        let mut build = false;
        for modifier in parts.map(str::trim) {
            match modifier {
                "build" => build = true,
                other => failures.push(format!("{doc} line {line}: unknown modifier `{other}` (known: build)")),
            }
        }
        let name = format!("example_line{line}.nbh");
        let mut sources: Vec<(&str, &str)> = support.iter().map(|(n, b)| (n.as_str(), b.as_str())).collect();
        sources.insert(0, (name.as_str(), body.as_str()));
        // Support files are loaded through `use` only; check the example alone as the root.
        let checked = run(&sources[..1], build);
        let checked = if checked.diagnostics.iter().any(|d| d.code == Code::UseNotFound) {
            run(&sources, build)
        } else {
            checked
        };
        let got: BTreeSet<&str> = checked.diagnostics.iter().map(|d| d.code.as_str()).collect();
        let want: BTreeSet<&str> = if codes == "clean" { BTreeSet::new() } else { codes.split_whitespace().collect() };
        if got != want {
            failures.push(format!(
                "{doc} line {line}: expected {want:?}, got {got:?}\n{}",
                render_human(&checked.sources, &checked.diagnostics, Color::Never)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    cases.len()
}

/// Checks `sources` (all of them roots, as with `nbhc check a.nbh b.nbh`), and with `build` also
/// generates the Rust, reporting what `nbhc build` would.
fn run(sources: &[(&str, &str)], build: bool) -> nbh_compiler::Checked {
    if !build {
        return nbh_compiler::check_sources(sources);
    }
    let mut memory = nbh_compiler::loader::MemoryLoader::new(sources.iter().map(|(n, t)| (*n, *t)));
    let roots: Vec<PathBuf> = sources.iter().map(|(n, _)| PathBuf::from(n)).collect();
    match nbh_compiler::build_files(&roots, &mut memory) {
        Ok((checked, _code)) => checked,
        Err(e) => panic!("the files of an example are in memory: {e}"),
    }
}
