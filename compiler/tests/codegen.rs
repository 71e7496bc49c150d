//! Snapshots of the generated Rust for every `compiler/tests/codegen/*.nbh` and every program
//! directory `behaviors/programs/*/`. The `nbh-behaviors` crate compiles the same code for real,
//! so a snapshot that changes is also checked by rustc.
//!
//! Review changes with `cargo insta review` (or `INSTA_UPDATE=always` and read the `.snap`).

use std::path::{Path, PathBuf};

use nbh_compiler::loader::FsLoader;

fn generate(roots: &[PathBuf]) -> String {
    let (checked, code) = nbh_compiler::build_files(roots, &mut FsLoader).unwrap_or_else(|e| panic!("{e}"));
    let rendered = nbh_compiler::diagnostics::render_human(
        &checked.sources,
        &checked.diagnostics,
        nbh_compiler::diagnostics::Color::Never,
    );
    code.unwrap_or_else(|| panic!("{roots:?} must compile:\n{rendered}"))
}

fn nbh_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "nbh"))
        .collect();
    v.sort();
    v
}

#[test]
fn codegen_cases() {
    insta::glob!("codegen/*.nbh", |path| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let relative = path.strip_prefix(root).unwrap_or(path).to_path_buf();
        let code = generate(&[relative]);
        assert!(code.starts_with("// @generated"));
        insta::assert_snapshot!(code);
    });
}

#[test]
fn behaviors_programs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../behaviors/programs");
    let mut dirs: Vec<PathBuf> =
        std::fs::read_dir(&root).unwrap().flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect();
    dirs.sort();
    for dir in dirs {
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let roots: Vec<PathBuf> = nbh_files(&dir)
            .into_iter()
            .map(|p| PathBuf::from("../behaviors/programs").join(&name).join(p.file_name().unwrap()))
            .collect();
        let code = generate(&roots);
        insta::assert_snapshot!(format!("behaviors_{name}"), code);
    }
}

#[test]
fn generation_is_deterministic() {
    let roots = [PathBuf::from("tests/ui/valid/full_robot.nbh")];
    assert_eq!(generate(&roots), generate(&roots));
}
