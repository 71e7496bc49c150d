//! Arrays of parts and of actuators, expanded into ordinary declarations before names are
//! resolved (docs/language.md §8, "Arrays of parts and actuators").
//!
//! `part joint[6]: Joint(id = first + i, mirror target = angle[i]);` becomes the parts
//! `joint[0]` … `joint[5]`, each with `i` replaced by its index; `actuator angle[6]: real = 0.0;`
//! becomes the actuators `angle[0]` … `angle[5]`; a target `angle[2] <- x;` writes `angle[2]`,
//! and `angle[k in 0..6] <- e;` writes every element with `k` replaced by its index. Wherever an
//! expression of the agent names an element by a constant index (`angle[i]`, `joint[3].load`,
//! `prev(angle[2])`), the index is replaced by the element's name, so every later pass sees only
//! ordinary names: the IR stays flat, instance paths and diagnostics name the element
//! (`leg.joint[3]`).
//!
//! Guarantees: sizes and indices here are constant ints (literals and `int` constants, E0313 and
//! E0311 otherwise), sizes 1 to [`MAX_ELEMENTS`]; nothing else of the tree changes. Sensor arrays
//! are not expanded here: `check/arrays.rs` does, with the layer's scope.

use std::collections::BTreeMap;

use crate::check::arrays::MAX_ELEMENTS;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::parse::ast::*;
use crate::span::Span;

/// The `int` constants of all files, by name (their value expressions).
type Consts = BTreeMap<String, Expr>;

/// Expands the part, actuator and target arrays of every agent of `files`.
pub fn expand(files: &mut [File], diags: &mut Diagnostics) {
    let mut consts = Consts::new();
    for f in files.iter() {
        for item in &f.items {
            if let Item::Const(c) = item
                && c.ty.name == "int"
            {
                consts.insert(c.name.name.clone(), c.value.clone());
            }
        }
    }
    let cx = Cx { consts };
    for f in files.iter_mut() {
        for item in &mut f.items {
            if let Item::Agent(a) = item {
                cx.agent(a, diags);
            }
        }
    }
}

struct Cx {
    consts: Consts,
}

/// The elements of one array declaration: the binder's name and each element's value.
struct Elements {
    binder: String,
    values: Vec<i64>,
}

impl Cx {
    fn agent(&self, agent: &mut Agent, diags: &mut Diagnostics) {
        let has_arrays = agent.parts.iter().any(|p| p.array.is_some())
            || agent.layers.iter().any(|l| {
                l.decls.iter().any(|d| match d {
                    Decl::Actuator(a) => a.array.is_some(),
                    Decl::Behavior(b) => {
                        b.body.iter().any(|s| matches!(s, BehaviorStmt::Target(t) if t.index.is_some()))
                    }
                    _ => false,
                })
            });
        // Without arrays, no `x[k]` of the agent can name a part or an actuator element.
        if !has_arrays {
            return;
        }
        // Part arrays of the agent (their elements are named in every layer's expressions).
        let mut part_arrays: BTreeMap<String, usize> = BTreeMap::new();
        let mut parts = Vec::with_capacity(agent.parts.len());
        for part in std::mem::take(&mut agent.parts) {
            let Some(spec) = &part.array else {
                parts.push(part);
                continue;
            };
            let Some(elements) = self.elements(spec, &part.name, diags) else { continue };
            part_arrays.insert(part.name.name.clone(), elements.values.len());
            for (k, v) in elements.values.iter().enumerate() {
                let args = part
                    .args
                    .iter()
                    .map(|a| NamedArg { value: subst(&a.value, &elements.binder, *v), ..a.clone() })
                    .collect();
                let name = Ident { name: format!("{}[{k}]", part.name.name), span: part.name.span };
                parts.push(Part { name, array: None, agent: part.agent.clone(), args, span: part.span });
            }
        }
        agent.parts = parts;
        for layer in &mut agent.layers {
            let actuator_arrays = self.layer(layer, diags);
            let mut arrays = part_arrays.clone();
            arrays.extend(actuator_arrays);
            // Name elements by their constant index everywhere in the layer.
            let mut rename = |e: &mut Expr| self.name_elements(e, &arrays, diags);
            for decl in &mut layer.decls {
                for_each_expr_of_decl(decl, &mut rename);
            }
        }
        // Mirror bindings name actuators of this agent (`angle[i]`) or of sibling parts.
        let mut arrays = part_arrays.clone();
        if let Some(lowest) = agent.layers.first() {
            for d in &lowest.decls {
                if let Decl::Actuator(a) = d
                    && let Some((base, _)) = a.name.name.split_once('[')
                {
                    *arrays.entry(base.to_string()).or_default() += 1;
                }
            }
        }
        for part in &mut agent.parts {
            for arg in &mut part.args {
                let mut rename = |e: &mut Expr| self.name_elements(e, &arrays, diags);
                walk_mut(&mut arg.value, &mut rename);
            }
        }
    }

    /// Expands the actuator arrays and array targets of `layer`; the actuator arrays by name
    /// and length.
    fn layer(&self, layer: &mut Layer, diags: &mut Diagnostics) -> BTreeMap<String, usize> {
        let mut arrays = BTreeMap::new();
        let mut decls = Vec::with_capacity(layer.decls.len());
        for decl in std::mem::take(&mut layer.decls) {
            match decl {
                Decl::Actuator(a) if a.array.is_some() => {
                    let Some(spec) = &a.array else { continue };
                    let Some(elements) = self.elements(spec, &a.name, diags) else {
                        layer.broken.push(Broken { keyword: "actuator", name: Some(a.name.clone()), span: a.span });
                        continue;
                    };
                    arrays.insert(a.name.name.clone(), elements.values.len());
                    for (k, v) in elements.values.iter().enumerate() {
                        let b = &elements.binder;
                        decls.push(Decl::Actuator(Actuator {
                            name: Ident { name: format!("{}[{k}]", a.name.name), span: a.name.span },
                            array: None,
                            ty: a.ty.clone(),
                            default: subst(&a.default, b, *v),
                            tau: a.tau.as_ref().map(|t| subst(t, b, *v)),
                            hold: a.hold,
                            output: a
                                .output
                                .as_ref()
                                .map(|o| PortRef { index: o.index.as_ref().map(|i| subst(i, b, *v)), ..o.clone() }),
                            span: a.span,
                        }));
                    }
                }
                Decl::Behavior(mut b) => {
                    let mut body = Vec::with_capacity(b.body.len());
                    for stmt in std::mem::take(&mut b.body) {
                        match stmt {
                            BehaviorStmt::Target(t) if t.index.is_some() => body.extend(self.targets(t, diags)),
                            other => body.push(other),
                        }
                    }
                    b.body = body;
                    decls.push(Decl::Behavior(b));
                }
                other => decls.push(other),
            }
        }
        layer.decls = decls;
        arrays
    }

    /// `angle[2] <- x;` and `angle[k in 0..6] <- e;` as targets of single actuators.
    fn targets(&self, t: Target, diags: &mut Diagnostics) -> Vec<BehaviorStmt> {
        let Some(spec) = &t.index else { return vec![BehaviorStmt::Target(t)] };
        let named = |k: i64| Ident { name: format!("{}[{k}]", t.actuator.name), span: t.actuator.span };
        match (&spec.binder, &spec.domain) {
            // `angle[2]`: one element, by its index.
            (None, Domain::Count(index)) => match self.eval(index, 0) {
                Ok(k) => vec![BehaviorStmt::Target(Target { actuator: named(k), index: None, ..t.clone() })],
                Err((span, why)) => {
                    diags.push(index_error(span, &why, &t.actuator.name));
                    Vec::new()
                }
            },
            _ => {
                let Some(elements) = self.elements(spec, &t.actuator, diags) else { return Vec::new() };
                let b = &elements.binder;
                elements
                    .values
                    .iter()
                    .map(|&v| {
                        BehaviorStmt::Target(Target {
                            actuator: named(v),
                            index: None,
                            value: subst(&t.value, b, v),
                            tau: t.tau.as_ref().map(|x| subst(x, b, v)),
                            span: t.span,
                        })
                    })
                    .collect()
            }
        }
    }

    /// The elements of `[N]`, `[k in lo..hi]` (reported when not constant or too many).
    fn elements(&self, spec: &ArraySpec, name: &Ident, diags: &mut Diagnostics) -> Option<Elements> {
        let binder = spec.binder.as_ref().map_or("i", |b| b.name.as_str()).to_string();
        let range = match &spec.domain {
            Domain::Count(n) => self.eval(n, 0).map(|n| (0, n)),
            Domain::Range(lo, hi) => self.eval(lo, 0).and_then(|lo| self.eval(hi, 0).map(|hi| (lo, hi))),
            Domain::Array(of) => Err((
                of.span,
                format!("an array of parts or actuators is sized by a number or a range, not by `{}`", of.name),
            )),
        };
        let (lo, hi) = match range {
            Ok(r) => r,
            Err((span, why)) => {
                diags.push(
                    Diagnostic::error(Code::BadArraySize, why, span, "not a constant size")
                        .with_help(format!("give the size as an int literal or `int` constant: `{}[6]`", name.name)),
                );
                return None;
            }
        };
        let len = hi.saturating_sub(lo);
        if !(1..=MAX_ELEMENTS).contains(&len) {
            diags.push(
                Diagnostic::error(
                    Code::BadArraySize,
                    format!("array `{}` has {} elements", name.name, len.max(0)),
                    spec.span,
                    format!("an array has 1 to {MAX_ELEMENTS} elements"),
                )
                .with_note("arrays are expanded into one declaration per element"),
            );
            return None;
        }
        Some(Elements { binder, values: (lo..hi).collect() })
    }

    /// An int constant expression over literals and `int` constants.
    fn eval(&self, e: &Expr, depth: u32) -> Result<i64, (Span, String)> {
        let not_constant = || (e.span, "an array size or index here must be a constant int".to_string());
        if depth > 64 {
            return Err(not_constant());
        }
        match &e.kind {
            ExprKind::Int(v) => Ok(*v),
            ExprKind::Name(n) => match self.consts.get(&n.name) {
                Some(v) => self.eval(v, depth + 1),
                None => Err((
                    e.span,
                    format!("`{}` is not an `int` constant; an array size or index here must be one", n.name),
                )),
            },
            ExprKind::Unary(UnaryOp::Neg, x) => self.eval(x, depth + 1)?.checked_neg().ok_or_else(not_constant),
            ExprKind::Binary(op, l, r) => {
                let (l, r) = (self.eval(l, depth + 1)?, self.eval(r, depth + 1)?);
                match op {
                    BinaryOp::Add => l.checked_add(r),
                    BinaryOp::Sub => l.checked_sub(r),
                    BinaryOp::Mul => l.checked_mul(r),
                    BinaryOp::Div => l.checked_div(r),
                    BinaryOp::Rem => l.checked_rem(r),
                    _ => None,
                }
                .ok_or_else(not_constant)
            }
            _ => Err(not_constant()),
        }
    }

    /// `a[k]` with `a` an array of `arrays` and `k` constant → the element's name `a[k]`.
    fn name_elements(&self, e: &mut Expr, arrays: &BTreeMap<String, usize>, diags: &mut Diagnostics) {
        let ExprKind::Index(base, index) = &e.kind else { return };
        let ExprKind::Name(name) = &base.kind else { return };
        let Some(&len) = arrays.get(&name.name) else { return };
        match self.eval(index, 0) {
            Ok(k) if (0..len as i64).contains(&k) => {
                e.kind = ExprKind::Name(Ident { name: format!("{}[{k}]", name.name), span: e.span });
            }
            Ok(k) => {
                diags.push(
                    Diagnostic::error(
                        Code::ArrayIndex,
                        format!("index {k} is out of range for `{}` of {len}", name.name),
                        index.span,
                        format!("valid indices are 0 to {}", len - 1),
                    )
                    .with_help("count from 0"),
                );
                e.kind = ExprKind::Error;
            }
            Err((span, why)) => {
                diags.push(index_error(span, &why, &name.name));
                e.kind = ExprKind::Error;
            }
        }
    }
}

fn index_error(span: Span, why: &str, name: &str) -> Diagnostic {
    Diagnostic::error(Code::ArrayIndex, why.to_string(), span, "not a constant index").with_help(format!(
        "each element of `{name}` is a declaration of its own: name one by a constant, `{name}[2]`, or write all \
         with `{name}[k in 0..N] <- ...`"
    ))
}

/// `e` with the name `name` replaced by the int `v`, except where a `let` or a reduction's
/// binder of the same name hides it.
fn subst(e: &Expr, name: &str, v: i64) -> Expr {
    let mut out = e.clone();
    subst_mut(&mut out, name, v);
    out
}

fn subst_mut(e: &mut Expr, name: &str, v: i64) {
    match &mut e.kind {
        ExprKind::Name(n) if n.name == name => e.kind = ExprKind::Int(v),
        ExprKind::Block(b) => subst_block(b, name, v),
        ExprKind::If(branches, otherwise) => {
            for (c, b) in branches {
                subst_mut(c, name, v);
                subst_block(b, name, v);
            }
            subst_block(otherwise, name, v);
        }
        ExprKind::Reduce(r) => {
            if let Domain::Range(lo, hi) = &mut r.domain {
                subst_mut(lo, name, v);
                subst_mut(hi, name, v);
            }
            if r.binder.name != name {
                if let Some(f) = &mut r.filter {
                    subst_mut(f, name, v);
                }
                subst_mut(&mut r.body, name, v);
            }
        }
        _ => for_each_child_mut(e, &mut |c| subst_mut(c, name, v)),
    }
}

fn subst_block(b: &mut Block, name: &str, v: i64) {
    for l in &mut b.lets {
        subst_mut(&mut l.value, name, v);
        if l.name.name == name {
            return; // hidden from here on
        }
    }
    subst_mut(&mut b.value, name, v);
}

/// Calls `f` on each direct sub-expression of `e`.
fn for_each_child_mut(e: &mut Expr, f: &mut dyn FnMut(&mut Expr)) {
    match &mut e.kind {
        ExprKind::Unary(_, x) | ExprKind::Field(x, _) => f(x),
        ExprKind::Binary(_, l, r) | ExprKind::Index(l, r) => {
            f(l);
            f(r);
        }
        ExprKind::Call(_, xs) | ExprKind::Vector(xs) => xs.iter_mut().for_each(f),
        ExprKind::MethodCall(r, _, xs) => {
            f(r);
            xs.iter_mut().for_each(f);
        }
        ExprKind::Struct(_, fields) => fields.iter_mut().for_each(|(_, x)| f(x)),
        ExprKind::If(branches, otherwise) => {
            for (c, b) in branches {
                f(c);
                b.lets.iter_mut().for_each(|l| f(&mut l.value));
                f(&mut b.value);
            }
            otherwise.lets.iter_mut().for_each(|l| f(&mut l.value));
            f(&mut otherwise.value);
        }
        ExprKind::Block(b) => {
            b.lets.iter_mut().for_each(|l| f(&mut l.value));
            f(&mut b.value);
        }
        ExprKind::Reduce(r) => {
            if let Domain::Range(lo, hi) = &mut r.domain {
                f(lo);
                f(hi);
            }
            if let Some(x) = &mut r.filter {
                f(x);
            }
            f(&mut r.body);
        }
        ExprKind::Int(_)
        | ExprKind::Real(_)
        | ExprKind::Bool(_)
        | ExprKind::Name(_)
        | ExprKind::Variant(..)
        | ExprKind::Error => {}
    }
}

/// Calls `f` on every expression inside `e`, children first.
fn walk_mut(e: &mut Expr, f: &mut dyn FnMut(&mut Expr)) {
    for_each_child_mut(e, &mut |c| walk_mut(c, f));
    f(e);
}

/// Calls `f` on every expression of a declaration, children first.
fn for_each_expr_of_decl(decl: &mut Decl, f: &mut dyn FnMut(&mut Expr)) {
    let mut each = |e: &mut Expr| walk_mut(e, f);
    match decl {
        Decl::Input(i) => {
            if let Some(x) = &mut i.port.index {
                each(x);
            }
            if let Some(x) = &mut i.init {
                each(x);
            }
        }
        Decl::Mirror(m) => {
            if let Some(x) = &mut m.init {
                each(x);
            }
        }
        Decl::Sensor(s) => {
            each(&mut s.value);
            if let Some(x) = &mut s.init {
                each(x);
            }
        }
        Decl::Actuator(a) => {
            each(&mut a.default);
            if let Some(x) = &mut a.tau {
                each(x);
            }
        }
        Decl::Component(c) => c.args.iter_mut().for_each(|a| each(&mut a.value)),
        Decl::Behavior(b) => {
            for s in &mut b.body {
                match s {
                    BehaviorStmt::Activation(x, _) => each(x),
                    BehaviorStmt::Let(l) => each(&mut l.value),
                    BehaviorStmt::Target(t) => {
                        each(&mut t.value);
                        if let Some(x) = &mut t.tau {
                            each(x);
                        }
                    }
                }
            }
        }
        Decl::Inhibit(_) | Decl::Priority(_) => {}
    }
}
