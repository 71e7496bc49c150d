//! Name resolution of the top level: every item of every file gets an id in one global
//! namespace, and type names resolve to [`Ty`].
//!
//! Guarantees: each name in [`Globals::names`] is defined exactly once (a second definition is
//! reported as E0202 with both places and left out); built-in names cannot be redefined; ids
//! index the per-kind vectors in declaration order (files in load order). Names of items that
//! failed to parse, and items left out for taking a built-in's name, are [`Globals::is_broken`]:
//! their error is reported, so a use of them reports nothing more.

use std::collections::BTreeMap;

use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::span::Span;
use crate::suggest;

/// What a global name refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Global {
    Enum(EnumId),
    Struct(StructId),
    Const(ConstId),
    Fn(FnId),
    Component(ComponentId),
    Port(PortId),
    Agent(AgentId),
    Program(u32),
}

/// The items of a compilation, by kind, borrowed from the ASTs.
#[derive(Default)]
pub struct Globals<'a> {
    pub names: BTreeMap<String, (Global, Span)>,
    pub enums: Vec<&'a ast::EnumDef>,
    pub structs: Vec<&'a ast::StructDef>,
    pub consts: Vec<&'a ast::Const>,
    pub fns: Vec<&'a ast::ExternFn>,
    pub components: Vec<&'a ast::ComponentDef>,
    pub ports: Vec<&'a ast::Port>,
    /// Every `hardware` block, in order (their ports are in `ports`).
    pub hardware: Vec<&'a ast::Hardware>,
    pub agents: Vec<&'a ast::Agent>,
    pub programs: Vec<&'a ast::Program>,
    /// Names declared by items that are not in `names` because their error was reported.
    pub broken: std::collections::BTreeSet<String>,
    /// Every `test` block, in order. Tests are not in the namespace: they name nothing that a
    /// program could use.
    pub tests: Vec<&'a ast::Test>,
}

/// Names the language defines itself.
pub const BUILTIN_TYPES: &[&str] = &["bool", "int", "real", "vec2", "vec3", "pose2"];

impl<'a> Globals<'a> {
    pub fn collect(files: &'a [ast::File], diags: &mut Diagnostics) -> Self {
        let mut g = Globals::default();
        // Each item kind: the next id is the length of its vector; a rejected duplicate is left out.
        macro_rules! register {
            ($list:ident, $item:expr, $kind:expr, $what:literal) => {{
                let id = $kind(g.$list.len() as u32);
                if g.define(&$item.name, id, $what, diags) {
                    g.$list.push($item);
                }
            }};
        }
        for file in files {
            g.broken.extend(file.broken.iter().filter_map(|b| b.name.as_ref()).map(|n| n.name.clone()));
            for item in &file.items {
                match item {
                    ast::Item::Use(_) => {}
                    ast::Item::Enum(e) => register!(enums, e, |i| Global::Enum(EnumId(i)), "enum"),
                    ast::Item::Struct(s) => register!(structs, s, |i| Global::Struct(StructId(i)), "struct"),
                    ast::Item::Const(c) => register!(consts, c, |i| Global::Const(ConstId(i)), "constant"),
                    ast::Item::ExternFn(f) => register!(fns, f, |i| Global::Fn(FnId(i)), "function"),
                    ast::Item::Component(c) => {
                        register!(components, c, |i| Global::Component(ComponentId(i)), "component")
                    }
                    ast::Item::Hardware(h) => {
                        g.hardware.push(h);
                        g.broken.extend(h.broken.iter().filter_map(|b| b.name.as_ref()).map(|n| n.name.clone()));
                        for p in &h.ports {
                            register!(ports, p, |i| Global::Port(PortId(i)), "hardware port");
                        }
                    }
                    ast::Item::Agent(a) => register!(agents, a, |i| Global::Agent(AgentId(i)), "agent"),
                    ast::Item::Program(p) => register!(programs, p, Global::Program, "program"),
                    ast::Item::Test(t) => g.tests.push(t),
                }
            }
        }
        g
    }

    fn define(&mut self, name: &ast::Ident, id: Global, what: &str, diags: &mut Diagnostics) -> bool {
        if BUILTIN_TYPES.contains(&name.name.as_str()) || crate::check::builtins::is_builtin_name(&name.name) {
            diags.push(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("`{}` is a built-in name", name.name),
                    name.span,
                    format!("this {what} would hide the built-in"),
                )
                .with_help("choose another name"),
            );
            // Uses of the item mean the item, not the built-in: they report nothing more.
            self.broken.insert(name.name.clone());
            return false;
        }
        if let Some((_, first)) = self.names.get(&name.name) {
            diags.push(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("`{}` is defined more than once", name.name),
                    name.span,
                    format!("this {what} reuses the name"),
                )
                .with_label(*first, "first defined here")
                .with_help("names of items are global across all files of a program; rename one of them"),
            );
            return false;
        }
        self.names.insert(name.name.clone(), (id, name.span));
        true
    }

    pub fn lookup(&self, name: &str) -> Option<Global> {
        self.names.get(name).map(|(g, _)| *g)
    }

    /// Whether `name` is not defined because its definition failed (and was reported): an item
    /// that did not parse, or one that took a built-in's name. Its uses are not errors of their
    /// own.
    pub fn is_broken(&self, name: &str) -> bool {
        !self.names.contains_key(name) && self.broken.contains(name)
    }

    /// Resolves a written type.
    pub fn ty(&self, t: &ast::TypeRef, diags: &mut Diagnostics) -> Ty {
        match t.name.as_str() {
            "bool" => Ty::Bool,
            "int" => Ty::Int,
            "real" => Ty::Real,
            "vec2" => Ty::Vec2,
            "vec3" => Ty::Vec3,
            "pose2" => Ty::Pose2,
            name if self.is_broken(name) => Ty::Error,
            name => match self.lookup(name) {
                Some(Global::Enum(id)) => Ty::Enum(id),
                Some(Global::Struct(id)) => Ty::Struct(id),
                Some(other) => {
                    diags.push(
                        Diagnostic::error(
                            Code::UnknownType,
                            format!("`{name}` is not a type"),
                            t.span,
                            format!("this is {}", describe(other)),
                        )
                        .with_help("types are bool, int, real, vec2, vec3, pose2, enums and structs"),
                    );
                    Ty::Error
                }
                None => {
                    let candidates = BUILTIN_TYPES.iter().copied().chain(
                        self.names
                            .iter()
                            .filter(|(_, (g, _))| matches!(g, Global::Enum(_) | Global::Struct(_)))
                            .map(|(n, _)| n.as_str()),
                    );
                    let mut d = Diagnostic::error(
                        Code::UnknownType,
                        format!("unknown type `{name}`"),
                        t.span,
                        "not a known type",
                    );
                    d = match suggest::help(name, candidates) {
                        Some(h) => d.with_help(h),
                        None => d.with_help("types are bool, int, real, vec2, vec3, pose2, enums and structs"),
                    };
                    diags.push(d);
                    Ty::Error
                }
            },
        }
    }

    /// Names of one kind, for suggestions.
    pub fn names_of(&self, kind: fn(&Global) -> bool) -> impl Iterator<Item = &str> {
        self.names.iter().filter(move |(_, (g, _))| kind(g)).map(|(n, _)| n.as_str())
    }
}

/// "an agent", "a constant", ... for messages.
pub fn describe(g: Global) -> &'static str {
    match g {
        Global::Enum(_) => "an enum",
        Global::Struct(_) => "a struct",
        Global::Const(_) => "a constant",
        Global::Fn(_) => "a function",
        Global::Component(_) => "a component",
        Global::Port(_) => "a hardware port",
        Global::Agent(_) => "an agent",
        Global::Program(_) => "a program",
    }
}
