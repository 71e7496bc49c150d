//! Generates the glue between each program `nbh-behaviors` compiles (every directory of
//! `behaviors/programs/` and every `compiler/tests/codegen/*.nbh`, the units of
//! `behaviors/build.rs`) and the interpreter's port buffers: per program, a driver that fills the
//! generated `Inputs` from the input words, steps the generated `Robot`, and reads the generated
//! `Outputs` into the output words.
//!
//! The words follow the interpreter's layout (`interp/src/layout.rs`, `program.rs`): ports in
//! declaration order, an array's elements one after the other, reals as bits, ints as two's
//! complement, bools 0 or 1, enums by variant index, vectors and poses by component, structs by
//! field in declaration order. The glue writes Rust by field and variant name, so a layout that
//! differed from the interpreter's would show as a difference in the tests, not go unnoticed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nbh_compiler::codegen::names::{ident, snake};
use nbh_compiler::hir::{Hir, PortDirection, Ty};
use nbh_compiler::loader::FsLoader;

fn nbh_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "nbh")).collect())
        .unwrap_or_default();
    files.sort();
    files
}

/// `behaviors/build.rs`'s module name of a directory or case.
fn module_name(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect()
}

struct Unit {
    /// `nbh_behaviors::chaser`, `nbh_behaviors::codegen_cases::timers`.
    module: String,
    label: String,
    roots: Vec<PathBuf>,
}

fn width(hir: &Hir, ty: Ty) -> usize {
    match ty {
        Ty::Bool | Ty::Int | Ty::Real | Ty::Enum(_) => 1,
        Ty::Vec2 => 2,
        Ty::Vec3 | Ty::Pose2 => 3,
        Ty::Struct(id) => hir.structs[id.index()].fields.iter().map(|(_, t)| width(hir, *t)).sum(),
        Ty::Error => 0,
    }
}

fn r(at: usize) -> String {
    format!("f64::from_bits(w[{at}])")
}

/// A Rust expression of type `ty` read from the words at `at`.
fn decode(hir: &Hir, unit: &str, ty: Ty, at: usize) -> String {
    match ty {
        Ty::Real => r(at),
        Ty::Int => format!("(w[{at}] as i64)"),
        Ty::Bool => format!("(w[{at}] != 0)"),
        Ty::Vec2 => format!("::nbh_runtime::Vec2::new({}, {})", r(at), r(at + 1)),
        Ty::Vec3 => format!("::nbh_runtime::Vec3::new({}, {}, {})", r(at), r(at + 1), r(at + 2)),
        Ty::Pose2 => format!("::nbh_runtime::Pose2::new({}, {}, {})", r(at), r(at + 1), r(at + 2)),
        Ty::Enum(id) => {
            let e = &hir.enums[id.index()];
            let name = ident(&e.name);
            let arms: String =
                e.variants.iter().enumerate().map(|(i, v)| format!("{i} => {unit}::{name}::{}, ", ident(v))).collect();
            format!("(match w[{at}] {{ {arms}_ => ::core::default::Default::default() }})")
        }
        Ty::Struct(id) => {
            let s = &hir.structs[id.index()];
            let mut out = format!("{{ let mut v: {unit}::{} = ::core::default::Default::default(); ", ident(&s.name));
            let mut off = at;
            for (f, fty) in &s.fields {
                let _ = write!(out, "v.{} = {}; ", ident(f), decode(hir, unit, *fty, off));
                off += width(hir, *fty);
            }
            out.push_str("v }");
            out
        }
        Ty::Error => "()".into(),
    }
}

/// Statements writing the value `value` of type `ty` to the words at `at`.
fn encode(hir: &Hir, unit: &str, ty: Ty, value: &str, at: usize, out: &mut String) {
    match ty {
        Ty::Real => {
            let _ = writeln!(out, "w[{at}] = ({value}).to_bits();");
        }
        Ty::Int => {
            let _ = writeln!(out, "w[{at}] = ({value}) as u64;");
        }
        Ty::Bool => {
            let _ = writeln!(out, "w[{at}] = u64::from({value});");
        }
        Ty::Vec2 | Ty::Vec3 | Ty::Pose2 => {
            let names: &[&str] = match ty {
                Ty::Vec2 => &["x", "y"],
                Ty::Vec3 => &["x", "y", "z"],
                _ => &["x", "y", "theta"],
            };
            for (i, n) in names.iter().enumerate() {
                let _ = writeln!(out, "w[{}] = ({value}).{n}.to_bits();", at + i);
            }
        }
        Ty::Enum(id) => {
            let e = &hir.enums[id.index()];
            let name = ident(&e.name);
            let arms: String =
                e.variants.iter().enumerate().map(|(i, v)| format!("{unit}::{name}::{} => {i}, ", ident(v))).collect();
            let _ = writeln!(
                out,
                "#[allow(unreachable_patterns)] {{ w[{at}] = match {value} {{ {arms}_ => u64::MAX }}; }}"
            );
        }
        Ty::Struct(id) => {
            let mut off = at;
            for (f, fty) in &hir.structs[id.index()].fields {
                encode(hir, unit, *fty, &format!("{value}.{}", ident(f)), off, out);
                off += width(hir, *fty);
            }
        }
        Ty::Error => {}
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let programs = manifest.join("../../behaviors/programs");
    let cases = manifest.join("../../compiler/tests/codegen");
    println!("cargo::rerun-if-changed={}", programs.display());
    println!("cargo::rerun-if-changed={}", cases.display());
    println!("cargo::rerun-if-changed={}", manifest.join("../../behaviors/lib").display());

    let mut units = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&programs)
        .map(|rd| rd.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect())
        .unwrap_or_default();
    dirs.sort();
    for dir in dirs {
        println!("cargo::rerun-if-changed={}", dir.display());
        let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let roots = nbh_files(&dir);
        if !roots.is_empty() {
            units.push(Unit { module: format!("::nbh_behaviors::{}", module_name(&name)), label: name, roots });
        }
    }
    for file in nbh_files(&cases) {
        let stem = file.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        units.push(Unit {
            module: format!("::nbh_behaviors::codegen_cases::{}", module_name(&stem)),
            label: format!("codegen/{stem}"),
            roots: vec![file],
        });
    }

    let mut code = String::new();
    let mut cases_list = String::new();
    for (u, unit) in units.iter().enumerate() {
        let checked = match nbh_compiler::check_files(&unit.roots, &mut FsLoader) {
            Ok(c) if !c.has_errors() => c,
            // `nbh-behaviors` reports the errors; without them there is nothing to glue.
            _ => continue,
        };
        let hir = &checked.hir;
        for (p, program) in hir.programs.iter().enumerate() {
            let m = format!("{}::{}", unit.module, snake(&program.name));
            let (mut fill, mut read) = (String::new(), String::new());
            let (mut at_in, mut at_out) = (0, 0);
            for port in &hir.ports {
                let w = width(hir, port.ty);
                let elements: Vec<String> = match port.size {
                    Some(n) => (0..n).map(|i| format!("{}[{i}]", ident(&port.name))).collect(),
                    None => vec![ident(&port.name).to_string()],
                };
                for e in elements {
                    match port.direction {
                        PortDirection::In => {
                            let _ = writeln!(fill, "inputs.{e} = {};", decode(hir, &unit.module, port.ty, at_in));
                            at_in += w;
                        }
                        PortDirection::Out => {
                            encode(hir, &unit.module, port.ty, &format!("outputs.{e}"), at_out, &mut read);
                            at_out += w;
                        }
                    }
                }
            }
            let roots: Vec<String> = unit.roots.iter().map(|r| format!("{:?}", r.display().to_string())).collect();
            let _ = write!(
                code,
                "#[allow(unused_variables, unused_mut, unused_parens, clippy::all)]\n\
                 fn fill_{u}_{p}(inputs: &mut {m}::Inputs, w: &[u64]) {{\n{fill}}}\n\
                 #[allow(unused_variables, unused_parens, clippy::all)]\n\
                 fn read_{u}_{p}(outputs: &{m}::Outputs, w: &mut [u64]) {{\n{read}}}\n\
                 fn driver_{u}_{p}() -> Driver {{\n\
                     let mut robot = {m}::Robot::new();\n\
                     let mut inputs = <{m}::Inputs as ::core::default::Default>::default();\n\
                     let mut outputs = <{m}::Outputs as ::core::default::Default>::default();\n\
                     Driver {{\n\
                         schema: &{m}::SCHEMA,\n\
                         ports: {m}::PORTS,\n\
                         step: Box::new(move |i, o, trace| {{\n\
                             fill_{u}_{p}(&mut inputs, i);\n\
                             ::nbh_runtime::program::Program::step(&mut robot, &inputs, &mut outputs, trace);\n\
                             read_{u}_{p}(&outputs, o);\n\
                             ::nbh_runtime::program::Program::faults(&robot)\n\
                         }}),\n\
                     }}\n\
                 }}\n"
            );
            let _ = writeln!(
                cases_list,
                "    Case {{ unit: {:?}, program: {:?}, roots: &[{}], inputs: {at_in}, outputs: {at_out}, driver: driver_{u}_{p} }},",
                unit.label,
                program.name,
                roots.join(", ")
            );
        }
    }
    let _ = write!(code, "/// Every program of every unit.\npub const CASES: &[Case] = &[\n{cases_list}];\n");
    if let Err(e) = std::fs::write(out_dir.join("glue.rs"), code) {
        eprintln!("error: cannot write the glue: {e}");
        std::process::exit(1);
    }
}
