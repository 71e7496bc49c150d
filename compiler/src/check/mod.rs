//! Semantic checks: names, types and the structural rules of `semantics.md`.
//!
//! Order: global items (types, constants, functions, components, ports and the `hardware`
//! blocks' Rust types) → agents, children
//! first (each layer: sensors, actuators, behaviors, inhibition, sensor order) → the hierarchy
//! between agents (periods, mirrors, masters and slaves) → programs (instance trees, physical
//! bindings) → `test` blocks → warnings. Every step reports into one [`Diagnostics`] and keeps going, so one
//! run reports every problem; a step skips only what an earlier error made meaningless.

pub mod agents;
pub mod arrays;
pub mod builtins;
pub mod consts;
pub mod exclusive;
pub mod expr;
pub mod hardware;
pub mod inhibition;
pub mod layer;
pub mod parts;
pub mod programs;
pub mod rust_names;
pub mod sensors;
pub mod siblings;
pub mod tests;
pub mod warnings;
pub mod writers;

use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::resolve::Globals;
use consts::Value;
use layer::LayerCx;

/// What every check can read: the global names, the checked global items, constant values.
pub struct Env<'a> {
    pub g: &'a Globals<'a>,
    pub hir: &'a Hir,
    pub const_values: &'a [Option<Value>],
}

/// Checks the parsed files of one compilation.
pub fn check(files: &[ast::File], diags: &mut Diagnostics) -> Hir {
    let g = Globals::collect(files, diags);
    let mut hir = Hir::default();
    globals(&g, &mut hir, diags);
    let mut const_values = Vec::new();
    // Constants in order; each may use the ones before it.
    for c in &g.consts {
        let env = Env { g: &g, hir: &hir, const_values: &const_values };
        let ty = g.ty(&c.ty, diags);
        let mut cx = LayerCx::constant(&env, diags, &[], "a `const` item");
        cx.params_allowed = false;
        let value = cx.typed_constant(&c.value, ty, "a `const` item");
        let v = match consts::fold(&value, &const_values, None) {
            Ok(v) => Some(v),
            Err(why) => {
                let what = format!("the value of `{}`", c.name.name);
                match consts::no_value_diagnostic(why, &what) {
                    Some(d) => diags.push(d),
                    // Something the folder cannot compute, not reported by the type checker.
                    None if value.ty != Ty::Error => diags.push(Diagnostic::error(
                        Code::NotConstant,
                        format!("{what} cannot be computed at compile time"),
                        c.value.span,
                        "not computable",
                    )),
                    None => {}
                }
                None
            }
        };
        const_values.push(v);
        hir.consts.push(ConstDef { name: c.name.name.clone(), ty, value, span: c.name.span });
    }
    let env = Env { g: &g, hir: &hir, const_values: &const_values };
    let (order, in_cycle) = agents::order(&env, diags);
    let mut built: Vec<Option<AgentDef>> = vec![None; g.agents.len()];
    let mut uses: Vec<Option<agents::SensorUse>> = vec![None; g.agents.len()];
    for id in order {
        let (def, used) = agents::check_agent(&env, diags, g.agents[id.index()], &built);
        built[id.index()] = Some(def);
        uses[id.index()] = Some(used);
    }
    agents::hierarchy(&env, diags, &built);
    let programs = programs::check(&env, diags, &built, &in_cycle);
    rust_names::clashes(&env, diags, &built);
    let tests = tests::check(&env, diags, &built, &programs, in_cycle.iter().any(|&c| c));
    warnings::unused_sensors(diags, &built, &uses);
    hir.agents = built.into_iter().zip(&g.agents).map(|(a, ast)| a.unwrap_or_else(|| empty_agent(ast))).collect();
    hir.programs = programs;
    hir.const_values = const_values;
    hir.tests = tests;
    hir
}

fn empty_agent(a: &ast::Agent) -> AgentDef {
    AgentDef { name: a.name.name.clone(), params: Vec::new(), parts: Vec::new(), layers: Vec::new(), span: a.span }
}

/// Enums, structs, functions, components and ports.
fn globals(g: &Globals, hir: &mut Hir, diags: &mut Diagnostics) {
    for e in &g.enums {
        let mut seen = std::collections::BTreeMap::new();
        for v in &e.variants {
            if let Some(first) = seen.insert(v.name.as_str(), v.span) {
                diags.push(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("variant `{}` appears twice in enum `{}`", v.name, e.name.name),
                        v.span,
                        "again here",
                    )
                    .with_label(first, "first here"),
                );
            }
        }
        check_rust_path(diags, e.is_extern, e.rust_path.as_ref(), &e.name, "enum");
        hir.enums.push(EnumDef {
            name: e.name.name.clone(),
            variants: e.variants.iter().map(|v| v.name.clone()).collect(),
            rust_path: e.rust_path.as_ref().map(|p| p.path.clone()),
            span: e.name.span,
        });
    }
    // Struct fields may name structs declared later: register all first, then resolve fields.
    for s in &g.structs {
        check_rust_path(diags, s.is_extern, s.rust_path.as_ref(), &s.name, "struct");
        hir.structs.push(StructDef {
            name: s.name.name.clone(),
            fields: Vec::new(),
            rust_path: s.rust_path.as_ref().map(|p| p.path.clone()),
            span: s.name.span,
        });
    }
    for (i, s) in g.structs.iter().enumerate() {
        let mut seen = std::collections::BTreeMap::new();
        let mut fields = Vec::new();
        for f in &s.fields {
            if let Some(first) = seen.insert(f.name.name.as_str(), f.name.span) {
                diags.push(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("field `{}` appears twice in struct `{}`", f.name.name, s.name.name),
                        f.name.span,
                        "again here",
                    )
                    .with_label(first, "first here"),
                );
                continue;
            }
            let ty = g.ty(&f.ty, diags);
            if ty == Ty::Struct(StructId(i as u32)) {
                diags.push(
                    Diagnostic::error(
                        Code::StructCycle,
                        format!("struct `{}` contains itself", s.name.name),
                        f.ty.span,
                        "a field of its own type",
                    )
                    .with_help("a value type cannot contain itself"),
                );
                // Kept with an unknown type: reads of the field report nothing more.
                fields.push((f.name.name.clone(), Ty::Error));
                continue;
            }
            fields.push((f.name.name.clone(), ty));
        }
        hir.structs[i].fields = fields;
    }
    struct_cycles(g, hir, diags);
    for f in &g.fns {
        hir.functions.push(FnDef {
            name: f.name.name.clone(),
            params: params(g, &f.params, diags),
            ret: g.ty(&f.ret, diags),
            rust_path: f.rust_path.path.clone(),
            span: f.name.span,
        });
        rust_path_shape(diags, &f.rust_path);
    }
    for c in &g.components {
        rust_path_shape(diags, &c.rust_path);
        let mut seen = std::collections::BTreeMap::new();
        let mut methods = Vec::new();
        for m in &c.methods {
            if let Some(first) = seen.insert(m.name.name.as_str(), m.name.span) {
                diags.push(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("method `{}` declared twice in component `{}`", m.name.name, c.name.name),
                        m.name.span,
                        "again here",
                    )
                    .with_label(first, "first here"),
                );
                continue;
            }
            methods.push(FnDef {
                name: m.name.name.clone(),
                params: params(g, &m.params, diags),
                ret: g.ty(&m.ret, diags),
                rust_path: m.name.name.clone(),
                span: m.name.span,
            });
        }
        hir.components.push(ComponentDef {
            name: c.name.name.clone(),
            params: params(g, &c.params, diags),
            rust_path: c.rust_path.path.clone(),
            methods,
            span: c.name.span,
        });
    }
    for p in &g.ports {
        match p.size {
            Some((0, span)) => diags.push(
                Diagnostic::error(
                    Code::BadIndex,
                    format!("port array `{}` has size 0", p.name.name),
                    span,
                    "empty array",
                )
                .with_help("give the number of ports, e.g. `[24]`"),
            ),
            Some((size, span)) if size > MAX_PORT_ARRAY => diags.push(
                Diagnostic::error(
                    Code::BadIndex,
                    format!("port array `{}` is too large: more than {MAX_PORT_ARRAY} elements", p.name.name),
                    span,
                    "too large",
                )
                .with_help("a robot has tens of servos; check the size"),
            ),
            _ => {}
        }
        hir.ports.push(PortDef {
            name: p.name.name.clone(),
            direction: match p.direction {
                ast::PortDirection::In => PortDirection::In,
                ast::PortDirection::Out => PortDirection::Out,
            },
            size: p.size.map(|(n, _)| n),
            ty: g.ty(&p.ty, diags),
            span: p.name.span,
        });
    }
    hir.hardware = hardware::types(g, diags);
}

/// Largest port array accepted.
pub const MAX_PORT_ARRAY: u32 = 65_536;

/// Structs that contain each other (through any chain of fields) have no finite size.
fn struct_cycles(g: &Globals, hir: &Hir, diags: &mut Diagnostics) {
    let adjacency: Vec<Vec<usize>> = hir
        .structs
        .iter()
        .map(|s| {
            let mut v: Vec<usize> = s
                .fields
                .iter()
                .filter_map(|(_, t)| if let Ty::Struct(id) = t { Some(id.index()) } else { None })
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    for component in inhibition::strongly_connected(&adjacency) {
        if component.len() < 2 {
            continue;
        }
        let cycle = inhibition::shortest_cycle(&adjacency, &component, component[0]);
        let path = cycle.iter().map(|&i| hir.structs[i].name.as_str()).collect::<Vec<_>>().join(" → ");
        let first = g.structs[cycle[0]];
        let field = first
            .fields
            .iter()
            .find(|f| f.ty.name == hir.structs[cycle[1]].name)
            .map_or(first.name.span, |f| f.ty.span);
        diags.push(
            Diagnostic::error(
                Code::StructCycle,
                format!("structs contain each other: {path}"),
                field,
                "a field of a struct in the cycle",
            )
            .with_help("a value type cannot contain itself; break the cycle"),
        );
    }
}

pub(crate) fn params(g: &Globals, ps: &[ast::Param], diags: &mut Diagnostics) -> Vec<(String, Ty)> {
    let mut seen = std::collections::BTreeMap::new();
    let mut out = Vec::new();
    for p in ps {
        if let Some(first) = seen.insert(p.name.name.as_str(), p.name.span) {
            diags.push(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("parameter `{}` declared twice", p.name.name),
                    p.name.span,
                    "again here",
                )
                .with_label(first, "first here"),
            );
        }
        out.push((p.name.name.clone(), g.ty(&p.ty, diags)));
    }
    out
}

fn check_rust_path(
    diags: &mut Diagnostics,
    is_extern: bool,
    path: Option<&ast::RustPath>,
    name: &ast::Ident,
    what: &str,
) {
    match (is_extern, path) {
        (true, None) => diags.push(
            Diagnostic::error(
                Code::SyntaxError,
                format!("extern {what} `{}` needs a Rust path", name.name),
                name.span,
                "no `= \"path\"`",
            )
            .with_help(format!("write `extern {what} {} {{ ... }} = \"crate::module::{}\";`", name.name, name.name)),
        ),
        (false, Some(p)) => diags.push(
            Diagnostic::error(
                Code::SyntaxError,
                format!("{what} `{}` has a Rust path but is not `extern`", name.name),
                p.span,
                "only extern items name Rust types",
            )
            .with_help(format!(
                "write `extern {what}` to use an existing Rust type, or remove the path to generate one"
            )),
        ),
        (true, Some(p)) => rust_path_shape(diags, p),
        (false, None) => {}
    }
}

/// A Rust path: `ident(::ident)*`.
pub(crate) fn rust_path_shape(diags: &mut Diagnostics, p: &ast::RustPath) {
    let ok = !p.path.is_empty()
        && p.path.split("::").all(|seg| {
            let mut chars = seg.chars();
            chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if !ok {
        diags.push(
            Diagnostic::error(
                Code::BadLiteral,
                format!("`{}` is not a Rust path", p.path),
                p.span,
                "not a path like `crate::module::item`",
            )
            .with_help("name the Rust item with its full path, e.g. \"nbh_hal::body::GaitEngine\""),
        );
    }
}
