//! Every valid program the repository holds (the compiler's UI cases that check clean, the
//! `nbh` examples of the docs marked clean) builds for the interpreter and runs on random inputs
//! without a panic; programs the interpreter cannot run are refused with a message that says why.

mod common;

use std::path::{Path, PathBuf};

use common::Rng;
use nbh_interp::inputs::input_scalars;
use nbh_interp::layout::Scalar;
use nbh_interp::load::load_sources;
use nbh_interp::{LoadFailure, Machine, Plan};

fn nbh_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable").flatten() {
        let path = entry.path();
        if path.is_dir() {
            nbh_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "nbh") {
            out.push(path);
        }
    }
}

/// Runs `ticks` ticks of `plan` on random input words.
fn run_random(plan: &std::sync::Arc<Plan>, seed: u64, ticks: u64) -> u64 {
    let mut machine = Machine::new(plan.clone());
    let scalars = input_scalars(plan);
    let mut rng = Rng(seed);
    let mut recorder = nbh_runtime::trace::TraceRecorder::new(plan.schema(), 64).expect("schema");
    for _ in 0..ticks {
        for s in &scalars {
            machine.inputs_mut()[s.word] = match s.scalar {
                Scalar::Real => (rng.real(-4.0, 4.0)).to_bits(),
                Scalar::Int => rng.below(40),
                Scalar::Bool => rng.below(2),
                Scalar::Enum(n) => rng.below(u64::from(n)),
            };
        }
        machine.step(Some(&mut recorder));
    }
    machine.tick()
}

/// The self-contained `nbh` blocks of a Markdown file marked `<!-- expect: clean -->`.
fn clean_blocks(markdown: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut lines = markdown.lines();
    while let Some(line) = lines.next() {
        if line.trim() == "<!-- expect: clean -->" && lines.next().is_some_and(|l| l.trim() == "```nbh") {
            let body: Vec<&str> = lines.by_ref().take_while(|l| l.trim() != "```").collect();
            blocks.push(body.join("\n"));
        }
    }
    blocks
}

#[test]
fn every_valid_program_of_the_repository_builds_and_runs() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut sources: Vec<(String, String)> = Vec::new();
    let mut files = Vec::new();
    nbh_files(&root.join("compiler/tests/ui"), &mut files);
    files.sort();
    for f in files {
        sources.push((f.display().to_string(), std::fs::read_to_string(&f).expect("readable")));
    }
    for doc in ["docs/language.md", "README.md"] {
        let text = std::fs::read_to_string(root.join(doc)).expect("readable");
        for (i, block) in clean_blocks(&text).into_iter().enumerate() {
            sources.push((format!("{doc} block {i}.nbh"), block));
        }
    }
    let (mut built, mut programs) = (0, 0);
    let mut refused = Vec::new();
    for (name, text) in &sources {
        let checked = nbh_compiler::check_sources(&[(name, text)]);
        if checked.has_errors() {
            continue;
        }
        for program in &checked.hir.programs {
            programs += 1;
            match load_sources(&[(name, text)], Some(&program.name)) {
                Ok(loaded) => {
                    built += 1;
                    assert_eq!(run_random(&loaded.plan, built as u64, 200), 200, "{name}");
                }
                // Examples of `extern` declarations name natives that exist only on paper (rustc
                // would refuse them too): refused, saying which.
                Err(e)
                    if e.message().contains("the interpreter has no such native")
                        || e.message().contains("but the native takes") =>
                {
                    refused.push(name.clone());
                }
                Err(e) => panic!("{name}: program `{}` checks but does not build: {e}", program.name),
            }
        }
    }
    assert!(built >= 20, "{built} of {programs} programs built");
    assert!(refused.len() * 10 <= programs, "refused: {refused:?}");
    eprintln!("{built} of {programs} programs built and ran 200 random ticks each; refused for natives: {refused:?}");
}

#[test]
fn what_the_interpreter_cannot_run_is_refused_with_the_reason() {
    let unknown = "
extern component Radar(range: real) = \"my_crate::Radar\" { fn step(x: real) -> real; }
hardware { out y: real; }
agent A {
    layer main period 12 ms {
        component radar: Radar(range = 2.0);
        sensor echo = radar.step(1.0);
        actuator y: real = 0.0 -> y;
        behavior B { activation = 1; y <- echo; }
    }
}
program P { root a: A; }
";
    let e = load_sources(&[("radar.nbh", unknown)], None).err().expect("refused");
    assert!(matches!(e, LoadFailure::Rejected(_)));
    assert_eq!(e.exit_code(), 1);
    assert!(
        e.message()
            .contains("`extern component Radar` = \"my_crate::Radar\": the interpreter has no such native component"),
        "{e}"
    );
    assert!(e.message().contains("nbh_hal::body::GaitEngine"), "it names what it knows: {e}");

    let reordered = "
extern enum Side { Right, Left } = \"nbh_hal::body::Side\";
hardware { out y: real; }
agent A {
    layer main period 12 ms {
        sensor s = Side::Left;
        actuator y: real = 0.0 -> y;
        behavior B { activation = if s == Side::Left { 1 } else { 0 }; y <- 1.0; }
    }
}
program P { root a: A; }
";
    let e = load_sources(&[("side.nbh", reordered)], None).err().expect("refused");
    assert!(e.message().contains("must list the variants of `nbh_hal::body::Side` in their Rust order"), "{e}");

    let wrong_field = "
extern struct LegJoints { knee: real, hip_twist: real } = \"nbh_hal::body::LegJoints\";
extern enum Side { Left, Right } = \"nbh_hal::body::Side\";
extern struct LegPose { roll: real, pitch: real, yaw: real, foot_roll: real, foot_pitch: real, extension: real } = \"nbh_hal::body::LegPose\";
extern fn leg_to_joints(pose: LegPose, side: Side) -> LegJoints = \"nbh_hal::body::kinematics::leg_to_joints\";
hardware { out y: real; }
agent A {
    layer main period 12 ms {
        sensor j = leg_to_joints(LegPose { roll: 0.0, pitch: 0.0, yaw: 0.0, foot_roll: 0.0, foot_pitch: 0.0, extension: 0.2 }, Side::Left);
        actuator y: real = 0.0 -> y;
        behavior B { activation = 1; y <- j.knee; }
    }
}
program P { root a: A; }
";
    let e = load_sources(&[("leg.nbh", wrong_field)], None).err().expect("refused");
    assert!(e.message().contains("`nbh_hal::body::LegJoints` has no field `hip_twist`"), "{e}");

    let broken = load_sources(&[("broken.nbh", "agent A { layer main period 12 ms { sensor x = y; } }")], None);
    let e = broken.err().expect("refused");
    assert!(e.message().contains("error[E0201]"), "the compiler's diagnostics: {e}");
    let none = load_sources(&[("none.nbh", "agent A { layer main period 12 ms { } }")], None);
    assert!(none.err().expect("refused").message().contains("defines no program"));
}
