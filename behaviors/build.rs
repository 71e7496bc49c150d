//! Compiles the `.nbh` programs of this crate into Rust in `OUT_DIR`.
//!
//! Units: every directory `programs/<name>/` is one compilation (all its `.nbh` files are roots;
//! what they `use` comes along) and becomes the module `nbh_behaviors::<name>`; every
//! `../compiler/tests/codegen/<case>.nbh` becomes `nbh_behaviors::codegen_cases::<case>`, so
//! the code generator's snapshot cases are compiled by rustc for real. On errors the compiler's
//! diagnostics are printed and the build fails.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nbh_compiler::diagnostics::{Color, render_human, summary};
use nbh_compiler::loader::FsLoader;

struct Unit {
    module: String,
    roots: Vec<PathBuf>,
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
    println!("cargo::rerun-if-changed={}", cases.display());

    let mut units = Vec::new();
    for dir in subdirs(&programs) {
        println!("cargo::rerun-if-changed={}", dir.display());
        let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        units.push(Unit { module: module_name(&name), roots: nbh_files(&dir) });
    }
    let mut case_units = Vec::new();
    for file in nbh_files(&cases) {
        let stem = file.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        case_units.push(Unit { module: module_name(&stem), roots: vec![file] });
    }

    let mut index = String::new();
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
                Ok(file) => {
                    let _ = writeln!(
                        index,
                        "#[allow(dead_code, unused, non_snake_case, non_camel_case_types, non_upper_case_globals, clippy::all)]\npub mod {} {{ include!(concat!(env!(\"OUT_DIR\"), \"/{file}\")); }}",
                        unit.module
                    );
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
    if failed {
        eprintln!("error: the .nbh programs of nbh-behaviors do not compile (see the diagnostics above)");
        std::process::exit(1);
    }
    if let Err(e) = std::fs::write(out_dir.join("units.rs"), index) {
        eprintln!("error: cannot write {}: {e}", out_dir.display());
        std::process::exit(1);
    }
}

fn compile(unit: &Unit, out_dir: &Path) -> Result<String, String> {
    let (checked, code) = nbh_compiler::build_files(&unit.roots, &mut FsLoader).map_err(|e| format!("error: {e}"))?;
    for (_, file) in checked.sources.files() {
        println!("cargo::rerun-if-changed={}", file.name);
    }
    let rendered = render_human(&checked.sources, &checked.diagnostics, Color::Never);
    let Some(code) = code else {
        return Err(format!("{rendered}{}", summary(&checked.diagnostics).unwrap_or_default()));
    };
    if !checked.diagnostics.is_empty() {
        // Warnings: show them in cargo's output without failing the build.
        for line in rendered.lines() {
            println!("cargo::warning={line}");
        }
    }
    let file = format!("{}.rs", unit.module);
    std::fs::write(out_dir.join(&file), code).map_err(|e| format!("error: cannot write {file}: {e}"))?;
    Ok(file)
}
