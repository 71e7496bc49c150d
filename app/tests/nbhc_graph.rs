//! `nbhc graph` from the outside: exit codes (0 drawn, 1 errors in the program, 2 usage and
//! I/O problems), `-o -` on stdout, files written, deterministic bytes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nbhc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nbhc")).args(args).env("NO_COLOR", "1").output().expect("nbhc runs")
}

fn valid(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../compiler/tests/ui/valid").join(name);
    p.to_string_lossy().into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("nbhc_graph");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

#[test]
fn draws_to_stdout_and_files() {
    let robot = valid("full_robot.nbh");
    let dot = nbhc(&["graph", &robot, "--format", "dot", "-o", "-"]);
    assert_eq!(code(&dot), 0, "{}", String::from_utf8_lossy(&dot.stderr));
    let text = String::from_utf8_lossy(&dot.stdout);
    assert!(text.starts_with("digraph \"program KidSize\" {"), "{text}");
    let again = nbhc(&["graph", &robot, "--format", "dot", "-o", "-"]);
    assert_eq!(dot.stdout, again.stdout, "same input, same bytes");

    let out = scratch("robot.svg");
    let svg = nbhc(&["graph", &robot, "--format", "svg", "-o", &out.to_string_lossy()]);
    assert_eq!(code(&svg), 0, "{}", String::from_utf8_lossy(&svg.stderr));
    assert!(svg.stdout.is_empty());
    let written = std::fs::read_to_string(&out).expect("SVG written");
    assert!(written.starts_with("<svg ") && written.trim_end().ends_with("</svg>"));
    assert!(written.contains(">PositionBehindBall</text>"));
}

#[test]
fn errors_in_the_program_exit_1_with_diagnostics() {
    let bad = scratch("bad.nbh");
    std::fs::write(
        &bad,
        "agent A { layer main period 12 ms { behavior B { activation = nope; } } }\nprogram P { root a: A; }\n",
    )
    .expect("write");
    let out = scratch("bad.svg");
    let o = nbhc(&["graph", &bad.to_string_lossy(), "-o", &out.to_string_lossy()]);
    assert_eq!(code(&o), 1);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("error[E") && err.contains("nope"), "{err}");
    assert!(err.contains("no graph written"), "{err}");
    assert!(!out.exists(), "nothing written for a broken program");
}

#[test]
fn usage_and_io_problems_exit_2() {
    let robot = valid("full_robot.nbh");
    let missing = nbhc(&["graph", "no/such/file.nbh", "-o", "-"]);
    assert_eq!(code(&missing), 2);
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no such file"));

    let unknown = nbhc(&["graph", &robot, "--program", "Nope", "-o", "-"]);
    assert_eq!(code(&unknown), 2);
    let err = String::from_utf8_lossy(&unknown.stderr);
    assert!(err.contains("no program `Nope`") && err.contains("KidSize"), "{err}");

    let unwritable = nbhc(&["graph", &robot, "-o", "/nonexistent-dir/x/graph.svg"]);
    assert_eq!(code(&unwritable), 2);
    assert!(String::from_utf8_lossy(&unwritable.stderr).contains("cannot write the graph"));

    assert_eq!(code(&nbhc(&["graph", &robot, "--format", "png", "-o", "-"])), 2, "unknown format");
    assert_eq!(code(&nbhc(&["graph", &robot])), 2, "no -o");
    assert_eq!(code(&nbhc(&["graph", "-o", "-"])), 2, "no file");
}

#[test]
fn picks_a_program_and_draws_definitions_without_one() {
    let two = scratch("two.nbh");
    std::fs::write(
        &two,
        "agent A { layer main period 12 ms { actuator a: real = 0.0; behavior B { activation = 1; a <- 1.0; } } }\n\
         program P { root a: A; }\nprogram Q { root q: A; }\n",
    )
    .expect("write");
    let two = two.to_string_lossy().into_owned();
    let several = nbhc(&["graph", &two, "-o", "-"]);
    assert_eq!(code(&several), 2);
    assert!(String::from_utf8_lossy(&several.stderr).contains("--program"));
    let q = nbhc(&["graph", &two, "--program", "Q", "--format", "dot", "-o", "-"]);
    assert_eq!(code(&q), 0);
    assert!(String::from_utf8_lossy(&q.stdout).contains("q: A"));

    let none = scratch("none.nbh");
    std::fs::write(
        &none,
        "agent A { layer main period 12 ms { actuator a: real = 0.0; behavior B { activation = 1; a <- 1.0; } } }\n",
    )
    .expect("write");
    let o = nbhc(&["graph", &none.to_string_lossy(), "--format", "dot", "-o", "-"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("agent definitions"));
}
