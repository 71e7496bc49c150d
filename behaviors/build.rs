//! Compiles the `.nbh` programs of this crate into Rust in `OUT_DIR`.
//!
//! Units: every directory `programs/<name>/` is one compilation (all its `.nbh` files are roots;
//! what they `use` comes along) and becomes the module `nbh_behaviors::<name>`; every
//! `../compiler/tests/codegen/<case>.nbh` becomes `nbh_behaviors::codegen_cases::<case>`, so
//! the code generator's snapshot cases are compiled by rustc for real. On errors the compiler's
//! diagnostics are printed and the build fails.
//!
//! Teams: a program directory whose one program is written against the robot interface (its
//! hardware is `extern hardware { ... } = "nbh_runtime::robot::Inputs", "nbh_runtime::robot::Outputs"`,
//! which `use "../../lib/robot.nbh";` brings) is a team, listed in `nbh_behaviors::TEAMS` under
//! its directory's name; dropping such a directory into `programs/` adds a team. The build
//! reruns when any file a program loads changes, including the library in `lib/`, and when a
//! file is added to or removed from `programs/`, a program directory or `lib/`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nbh_compiler::diagnostics::{Color, render_human, summary};
use nbh_compiler::loader::FsLoader;

struct Unit {
    module: String,
    /// The directory's name, for a program directory (its team name if it is a team).
    team: Option<String>,
    roots: Vec<PathBuf>,
}

/// The robot interface's Rust structs: a program whose hardware is these is a team.
const INTERFACE: (&str, &str) = ("nbh_runtime::robot::Inputs", "nbh_runtime::robot::Outputs");

/// A compiled unit: its file in `OUT_DIR`, and its program's Rust name if it is written against
/// the robot interface (exactly one program, with the interface's hardware).
struct Compiled {
    file: String,
    interface_program: Option<(String, String)>,
    /// For a unit with one program: the inhibition structure of its layer instances as JSON
    /// (`nbh_compiler::graph::live`), for live views.
    live: Option<String>,
}

fn nbh_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "nbh")).collect())
        .unwrap_or_default();
    files.sort();
    files
}

fn subdirs(dir: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect())
        .unwrap_or_default();
    dirs.sort();
    dirs
}

fn module_name(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect()
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let programs = manifest.join("programs");
    let cases = manifest.join("../compiler/tests/codegen");
    println!("cargo::rerun-if-changed={}", programs.display());
    println!("cargo::rerun-if-changed={}", manifest.join("lib").display());
    println!("cargo::rerun-if-changed={}", cases.display());

    let mut units = Vec::new();
    for dir in subdirs(&programs) {
        println!("cargo::rerun-if-changed={}", dir.display());
        let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        units.push(Unit { module: module_name(&name), team: Some(name), roots: nbh_files(&dir) });
    }
    let mut case_units = Vec::new();
    for file in nbh_files(&cases) {
        let stem = file.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        case_units.push(Unit { module: module_name(&stem), team: None, roots: vec![file] });
    }

    let mut index = String::new();
    let mut teams = Vec::new();
    let mut graphs = Vec::new();
    let mut failed = false;
    for (group, list) in [(None, &units), (Some("codegen_cases"), &case_units)] {
        if let Some(g) = group {
            let _ = writeln!(
                index,
                "/// The code generator's snapshot cases (`compiler/tests/codegen/`), compiled for real.\npub mod {g} {{"
            );
        }
        for unit in list.iter() {
            if unit.roots.is_empty() {
                continue;
            }
            match compile(unit, &out_dir) {
                Ok(Compiled { file, interface_program, live }) => {
                    if let (Some(dir), Some(live), None) = (&unit.team, live, group) {
                        graphs.push(format!("    ({dir:?}, {live:?}),\n"));
                    }
                    let _ = writeln!(
                        index,
                        "#[allow(dead_code, unused, non_snake_case, non_camel_case_types, non_upper_case_globals, clippy::all)]\npub mod {} {{ include!(concat!(env!(\"OUT_DIR\"), \"/{file}\")); }}",
                        unit.module
                    );
                    if let (Some(team), Some((program, module))) = (&unit.team, interface_program) {
                        teams.push(format!(
                            "    ::nbh_runtime::robot::TeamProgram {{ name: {team:?}, program: {program:?}, new: || ::std::boxed::Box::new({}::{module}::Robot::new()) }},\n",
                            unit.module
                        ));
                    }
                }
                Err(message) => {
                    eprintln!("{message}");
                    failed = true;
                }
            }
        }
        if group.is_some() {
            index.push_str("}\n");
        }
    }
    let _ = write!(
        index,
        "/// The team programs: every directory of `programs/` written against the robot interface\n\
         /// (`lib/robot.nbh`), by directory name, in name order.\n\
         pub const TEAMS: &[::nbh_runtime::robot::TeamProgram] = &[\n{}];\n",
        teams.concat()
    );
    let _ = write!(
        index,
        "/// The inhibition structure of every program directory with one program, by directory name:\n\
         /// JSON from `nbh_compiler::graph::live`, for live views (`nbh match --monitor`).\n\
         pub const GRAPHS: &[(&str, &str)] = &[\n{}];\n",
        graphs.concat()
    );
    if failed {
        eprintln!("error: the .nbh programs of nbh-behaviors do not compile (see the diagnostics above)");
        std::process::exit(1);
    }
    if let Err(e) = std::fs::write(out_dir.join("units.rs"), index) {
        eprintln!("error: cannot write {}: {e}", out_dir.display());
        std::process::exit(1);
    }
}

fn compile(unit: &Unit, out_dir: &Path) -> Result<Compiled, String> {
    let (checked, code) = nbh_compiler::build_files(&unit.roots, &mut FsLoader).map_err(|e| format!("error: {e}"))?;
    for (_, file) in checked.sources.files() {
        println!("cargo::rerun-if-changed={}", file.name);
    }
    let rendered = render_human(&checked.sources, &checked.diagnostics, Color::Never);
    let Some(code) = code else {
        return Err(format!("{rendered}{}", summary(&checked.diagnostics).unwrap_or_default()));
    };
    // Warnings of program directories: shown in cargo's output without failing the build. The
    // codegen cases exercise overshooting blends and ties on purpose; their warnings are the
    // compiler's snapshot tests' business, not news on every build.
    if !checked.diagnostics.is_empty() && unit.team.is_some() {
        for line in rendered.lines() {
            println!("cargo::warning={line}");
        }
    }
    let file = format!("{}.rs", unit.module);
    std::fs::write(out_dir.join(&file), code).map_err(|e| format!("error: cannot write {file}: {e}"))?;
    let hir = &checked.hir;
    let on_interface = hir.hardware.as_ref().is_some_and(|h| (h.inputs.as_str(), h.outputs.as_str()) == INTERFACE);
    let interface_program = match (on_interface, hir.programs.as_slice()) {
        (true, [program]) => Some((program.name.clone(), nbh_compiler::codegen::names::snake(&program.name))),
        (true, _) => {
            println!(
                "cargo::warning={}: {} programs on the robot interface; a team directory has exactly one, so it is not a team",
                unit.module,
                hir.programs.len()
            );
            None
        }
        (false, _) => None,
    };
    let live = match hir.programs.as_slice() {
        [program] => Some(nbh_compiler::graph::live::live_json(
            hir,
            &nbh_compiler::lower::lower(hir, program).map_err(|e| format!("error: {}: {e}", unit.module))?,
        )),
        _ => None,
    };
    Ok(Compiled { file, interface_program, live })
}
