//! Arrays of sensors and the reductions over them (docs/language.md §9.8 and §13.9).
//!
//! Guarantees: an array declaration (`sensor w[4] = ...`, `input mate[m in 0..4] = mates[m];`,
//! `sensor ok[m in mates] = ...`) becomes one ordinary sensor per element, named `w[0]`, `w[1]`,
//! ..., with consecutive ids, each checked with its binder bound to the element (`i` for `[N]`);
//! `w[k]` with a constant `k` in range is that element's sensor; a reduction
//! (`any(m in mates where P: B)`) is unrolled here into a block of `let`s over the elements in
//! index order, so lowering, codegen and the interpreter see only ordinary expressions and
//! compute the same operations in the same order. Sizes and ranges are constants of at most
//! [`MAX_ELEMENTS`] elements; nothing here allocates at run time or loops.

use std::collections::BTreeMap;

use crate::check::builtins::Report;
use crate::check::consts;
use crate::check::expr::to_real;
use crate::check::layer::{LayerCx, SensorDecl};
use crate::diagnostics::{Code, Diagnostic};
use crate::hir::*;
use crate::parse::ast::{self, BinaryOp, Domain, ExprKind, UnaryOp};
use crate::span::Span;
use crate::suggest;

/// Most elements of one array or one reduction's range.
pub const MAX_ELEMENTS: i64 = 256;

/// Most reduction bodies one layer may unroll, nested reductions and arrays of reductions
/// counted with their product: bounds the compiler's work and the generated code.
pub const MAX_UNROLLED: u64 = 16_384;

/// What a binder (`m` of `any(m in mates: ...)`, `i` of `sensor w[4]`) stands for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Binder {
    /// An index or a value of a range: an int constant.
    Int(i64),
    /// An element of an array of sensors.
    Sensor(SensorId),
    /// An element of an array of parts (`legs[1]`), for the aggregates of the body.
    Part(String),
}

/// A binder in scope; `scope_len` is the number of `let`s in scope when it was bound, so that a
/// `let` of the same name bound later shadows it.
#[derive(Clone, Debug)]
pub struct Binding {
    pub name: String,
    pub value: Binder,
    pub scope_len: usize,
}

/// The element an array declaration's element is declared for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ElementValue {
    /// `[N]` or `[k in lo..hi]`: the index or the range's value.
    Int(i64),
    /// `[m in mates]`: element `k` of the array `mates`.
    Of(String, u32),
}

/// One element of an array declaration: its binder's name and what it is bound to.
#[derive(Clone, Debug)]
pub struct Element {
    pub binder: String,
    pub value: ElementValue,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Op {
    Any,
    All,
    Count,
    Sum,
    Min,
    Max,
    ArgMin,
    ArgMax,
}

const OPS: &[(&str, Op)] = &[
    ("any", Op::Any),
    ("all", Op::All),
    ("count", Op::Count),
    ("sum", Op::Sum),
    ("min", Op::Min),
    ("max", Op::Max),
    ("argmin", Op::ArgMin),
    ("argmax", Op::ArgMax),
];

fn array_spec(decl: &ast::Decl) -> Option<(&ast::Ident, &ast::ArraySpec)> {
    match decl {
        ast::Decl::Input(i) => i.array.as_deref().map(|a| (&i.name, a)),
        ast::Decl::Sensor(s) => s.array.as_deref().map(|a| (&s.name, a)),
        _ => None,
    }
}

impl<'a> LayerCx<'a> {
    /// The elements of every array declaration of `layer` that could be sized, by name. An array
    /// that could not (reported) is a broken name: its uses report nothing more.
    pub fn array_elements(&mut self, layer: &ast::Layer) -> BTreeMap<String, Vec<Element>> {
        let mut out: BTreeMap<String, Vec<Element>> = BTreeMap::new();
        let mut pending: Vec<(&ast::Ident, &ast::ArraySpec, &ast::Ident)> = Vec::new();
        for decl in &layer.decls {
            let Some((name, spec)) = array_spec(decl) else { continue };
            if out.contains_key(&name.name) {
                continue; // declared twice: reported with the duplicate
            }
            let binder = spec.binder.as_ref().map_or("i", |b| b.name.as_str()).to_string();
            let values = match &spec.domain {
                Domain::Count(n) => self.range_bound(n, "the size of an array").and_then(|n| {
                    if n < 1 {
                        self.diags.push(
                            Diagnostic::error(
                                Code::BadArraySize,
                                format!("array `{}` has {n} elements", name.name),
                                n_span(spec),
                                "an array has at least one element",
                            )
                            .with_help(format!("give the size, 1 to {MAX_ELEMENTS}: `{}[4]`", name.name)),
                        );
                        return None;
                    }
                    self.range_values(0, n, spec.span)
                }),
                Domain::Range(lo, hi) => {
                    let lo = self.range_bound(lo, "the start of a range");
                    let hi = self.range_bound(hi, "the end of a range");
                    match (lo, hi) {
                        (Some(lo), Some(hi)) => self.range_values(lo, hi, spec.span),
                        _ => None,
                    }
                }
                Domain::Array(of) => {
                    pending.push((name, spec, of));
                    continue;
                }
            };
            match values {
                Some(v) => {
                    let elements = v
                        .into_iter()
                        .map(|v| Element { binder: binder.clone(), value: ElementValue::Int(v) })
                        .collect();
                    out.insert(name.name.clone(), elements);
                }
                None => {
                    self.broken.insert(name.name.clone());
                }
            }
        }
        // `[m in other]`: sized by `other`, which may itself be declared so, in any order.
        loop {
            let before = pending.len();
            pending.retain(|(name, spec, of)| {
                let Some(len) = out.get(&of.name).map(Vec::len) else { return true };
                let binder = spec.binder.as_ref().map_or("i", |b| b.name.as_str()).to_string();
                let elements = (0..len as u32)
                    .map(|k| Element { binder: binder.clone(), value: ElementValue::Of(of.name.clone(), k) })
                    .collect();
                out.insert(name.name.clone(), elements);
                false
            });
            if pending.len() == before {
                break;
            }
        }
        for (name, _, of) in pending {
            self.broken.insert(name.name.clone());
            if self.is_broken(&of.name) {
                continue;
            }
            let names: Vec<&str> = layer.decls.iter().filter_map(array_spec).map(|(n, _)| n.name.as_str()).collect();
            let mut d = Diagnostic::error(
                Code::NotAnArray,
                format!("`{}` is not an array of sensors of this layer", of.name),
                of.span,
                "not an array",
            );
            d = match suggest::help(&of.name, names.iter().copied()) {
                Some(h) => d.with_help(h),
                None => {
                    d.with_help("declare it as an array first: `input mate[4] = mates[i];` or `sensor w[4] = ...;`")
                }
            };
            self.diags.push(d);
        }
        out
    }

    /// A constant int bound of a range or size, reported when it is not one.
    fn range_bound(&mut self, e: &ast::Expr, what: &'static str) -> Option<i64> {
        let t = self.typed_constant(e, Ty::Int, what);
        if t.ty == Ty::Error {
            return None;
        }
        let v = consts::eval_int(&t, self.env);
        if v.is_none() {
            self.diags.push(
                Diagnostic::error(
                    Code::BadArraySize,
                    format!("{what} must be a constant int known in the layer's definition"),
                    e.span,
                    "not a constant int",
                )
                .with_note("arrays are expanded when the layer is checked, once for every instance of its agent")
                .with_help("use int literals and `const` items (not agent parameters)"),
            );
        }
        v
    }

    fn range_values(&mut self, lo: i64, hi: i64, span: Span) -> Option<Vec<i64>> {
        let len = hi.saturating_sub(lo).max(0);
        if len > MAX_ELEMENTS {
            self.diags.push(
                Diagnostic::error(
                    Code::BadArraySize,
                    format!("{len} elements, more than the {MAX_ELEMENTS} an array or a reduction may have"),
                    span,
                    "too many elements",
                )
                .with_note("arrays and reductions are unrolled: their size is the size of the generated code")
                .with_help("split the work over parts or layers"),
            );
            return None;
        }
        Some((lo..hi).collect())
    }

    /// The innermost binder named `name`, unless a later `let` shadows it.
    pub fn binding(&self, name: &str) -> Option<Binder> {
        let b = self.binders.iter().rev().find(|b| b.name == name)?;
        let shadowed = self.scope.iter().rposition(|(n, _)| n == name).is_some_and(|j| j >= b.scope_len);
        (!shadowed).then(|| b.value.clone())
    }

    /// The value of a binder in an expression.
    pub fn binder_expr(&mut self, value: Binder, span: Span) -> TExpr {
        match value {
            Binder::Int(k) => TExpr { kind: TExprKind::Int(k), ty: Ty::Int, span },
            Binder::Sensor(sid) => self.sensor_read(sid, span),
            Binder::Part(part) => {
                self.diags.push(
                    Diagnostic::error(
                        Code::LowerSensorWithoutAggregate,
                        format!("`{part}` is a part of this agent, not a value"),
                        span,
                        "a child agent",
                    )
                    .with_help("read its sensors through an aggregate, e.g. `any(x in parts: last(x.sensor))`"),
                );
                TExpr::error(span)
            }
        }
    }

    /// A read of sensor `sid` where an expression names it.
    pub fn sensor_read(&mut self, sid: SensorId, span: Span) -> TExpr {
        if self.place.is_constant() {
            let name = self.sensors[sid.index()].name().to_string();
            return self.not_constant(&format!("sensor `{name}`"), span);
        }
        let ty = self.sensor_type(sid);
        self.note_read(sid, span);
        TExpr { kind: TExprKind::Sensor(sid), ty, span }
    }

    /// Runs `f` with the binder of sensor `sid`'s element in scope (nothing for a plain sensor).
    pub fn with_element<T>(&mut self, sid: SensorId, f: impl FnOnce(&mut Self) -> T) -> T {
        let Some((name, element)) = self.sensors[sid.index()].element.as_deref().cloned() else {
            let outer = self.current_element.take();
            let r = f(self);
            self.current_element = outer;
            return r;
        };
        let value = match element.value {
            ElementValue::Int(k) => Binder::Int(k),
            ElementValue::Of(of, k) => match self.arrays.get(&of) {
                Some(&(first, _)) => Binder::Sensor(SensorId(first.0 + k)),
                None => return f(self),
            },
        };
        self.binders.push(Binding { name: element.binder, value, scope_len: self.scope.len() });
        let outer = self.current_element.replace(name);
        let r = f(self);
        self.current_element = outer;
        self.binders.pop();
        r
    }

    /// ` in element `w[3]`` while an element of an array is checked, else nothing: for messages
    /// whose content depends on the element.
    pub fn in_element(&self) -> String {
        self.current_element.as_ref().map_or(String::new(), |e| format!(" in element `{e}`"))
    }

    /// The array `name` of this layer (first element, length), unless a `let` or binder hides it.
    fn array(&self, name: &str) -> Option<(SensorId, u32)> {
        if self.binding(name).is_some() || self.scope.iter().any(|(n, _)| n == name) {
            return None;
        }
        self.arrays.get(name).copied()
    }

    fn not_an_array(&mut self, name: &ast::Ident, what: &str) {
        if self.is_broken(&name.name) {
            return;
        }
        let n = &name.name;
        let mut d = Diagnostic::error(
            Code::NotAnArray,
            format!("`{n}` is not an array of sensors of this layer, so it cannot be {what}"),
            name.span,
            "not an array",
        );
        d = if self.sensor_names.contains_key(n) {
            d.with_help(format!("`{n}` is a single sensor; declare an array as `sensor {n}[4] = ...;`"))
        } else if let Some(crate::resolve::Global::Port(p)) = self.env.g.lookup(n) {
            let size = self.env.hir.ports.get(p.index()).and_then(|p| p.size).unwrap_or(1);
            d.with_help(format!("`{n}` is a hardware port: connect its elements first, `input {n}[{size}] = {n}[i];`"))
        } else {
            match suggest::help(n, self.arrays.keys().map(String::as_str)) {
                Some(h) => d.with_help(h),
                None => d.with_help("declare an array of sensors: `sensor w[4] = ...;` or `input mate[4] = mates[i];`"),
            }
        };
        self.diags.push(d);
    }

    /// `name` used as a value: an array is not one.
    pub fn array_as_value(&mut self, name: &ast::Ident) -> Option<TExpr> {
        let (_, len) = self.array(&name.name)?;
        self.diags.push(
            Diagnostic::error(
                Code::NotAnArray,
                format!("`{}` is an array of {len} sensors, not a value", name.name),
                name.span,
                "an array",
            )
            .with_help(format!(
                "read one element, `{}[0]`, or reduce over them, e.g. `any(x in {}: x)`",
                name.name, name.name
            )),
        );
        Some(TExpr::error(name.span))
    }

    /// `base[index]`: an element of an array of sensors, by a constant index.
    pub fn index(&mut self, base: &ast::Expr, index: &ast::Expr, span: Span) -> TExpr {
        let ExprKind::Name(name) = &base.kind else {
            self.expr(base);
            self.expr(index);
            self.diags.push(
                Diagnostic::error(
                    Code::NotAnArray,
                    "only an array of sensors can be indexed",
                    base.span,
                    "not an array",
                )
                .with_help("index an array of this layer by its name: `w[2]`"),
            );
            return TExpr::error(span);
        };
        let Some((first, len)) = self.array(&name.name) else {
            self.typed_constant(index, Ty::Int, "an array index");
            self.not_an_array(name, "indexed");
            return TExpr::error(span);
        };
        let t = self.typed_constant(index, Ty::Int, "an array index");
        if t.ty == Ty::Error {
            return TExpr::error(span);
        }
        let Some(k) = consts::eval_int(&t, self.env) else {
            self.diags.push(
                Diagnostic::error(
                    Code::ArrayIndex,
                    format!("the index of `{}` must be a constant int", name.name),
                    index.span,
                    "not a constant",
                )
                .with_note(
                    "every element of an array is a sensor of its own; the index chooses one when the layer is checked",
                )
                .with_help(format!(
                    "use a literal, a constant, or the binder of a reduction over a range: `sum(k in 0..{len}: {}[k])`",
                    name.name
                )),
            );
            return TExpr::error(span);
        };
        if !(0..len as i64).contains(&k) {
            let decl = self.sensors[first.index()].decl.name().span;
            self.diags.push(
                Diagnostic::error(
                    Code::ArrayIndex,
                    format!("index {k} is out of range for `{}` of {len}{}", name.name, self.in_element()),
                    index.span,
                    format!("valid indices are 0 to {}", len - 1),
                )
                .with_label(decl, "declared here"),
            );
            return TExpr::error(span);
        }
        self.sensor_read(SensorId(first.0 + k as u32), span)
    }

    /// `op(binder in domain where filter: body)`, unrolled over the elements in index order.
    pub fn reduce(&mut self, r: &ast::Reduce, span: Span) -> TExpr {
        let Some(&(_, op)) = OPS.iter().find(|(n, _)| *n == r.op.name) else {
            let mut d = Diagnostic::error(
                Code::BadReduction,
                format!("`{}` is not a reduction", r.op.name),
                r.op.span,
                "not a reduction",
            );
            d = match suggest::help(&r.op.name, OPS.iter().map(|(n, _)| *n)) {
                Some(h) => d.with_help(h),
                None => d.with_help("the reductions are any, all, count, sum, min, max, argmin and argmax"),
            };
            self.diags.push(d);
            return TExpr::error(span);
        };
        // Each element: the binder's value and the element's index (for argmin/argmax).
        let elements: Vec<(Binder, i64)> = match &r.domain {
            Domain::Array(name) => match self.array(&name.name) {
                Some((first, len)) => (0..len).map(|k| (Binder::Sensor(SensorId(first.0 + k)), k as i64)).collect(),
                None => {
                    // An array of parts: `legs[0]`, `legs[1]`, ... below this layer.
                    let parts: Vec<(Binder, i64)> = (0..)
                        .map(|k| format!("{}[{k}]", name.name))
                        .take_while(|p| self.below.part_names().any(|n| n == p))
                        .enumerate()
                        .map(|(k, p)| (Binder::Part(p), k as i64))
                        .collect();
                    if parts.is_empty() {
                        self.not_an_array(name, "reduced over");
                        return TExpr::error(span);
                    }
                    parts
                }
            },
            Domain::Range(lo, hi) => match self.range_elements(Some(lo), hi) {
                Some(v) => v,
                None => return TExpr::error(span),
            },
            Domain::Count(n) => match self.range_elements(None, n) {
                Some(v) => v,
                None => return TExpr::error(span),
            },
        };
        if self.unrolled >= MAX_UNROLLED {
            return TExpr::error(span); // reported where the budget ran out
        }
        self.unrolled += elements.len().max(1) as u64;
        if self.unrolled >= MAX_UNROLLED {
            self.diags.push(
                Diagnostic::error(
                    Code::BadArraySize,
                    format!("this layer's reductions unroll to more than {MAX_UNROLLED} bodies"),
                    span,
                    "unrolled once more per element of every enclosing reduction and array",
                )
                .with_note("reductions are unrolled: nested ones multiply their sizes")
                .with_help("compute the inner reduction once as an array of sensors and reduce over that"),
            );
            return TExpr::error(span);
        }
        // An empty range still types its body once, with the binder at the range's start.
        let probe = match (&r.domain, elements.is_empty()) {
            (Domain::Range(lo, _), true) => {
                let t = self.typed_constant(lo, Ty::Int, "the start of a range");
                Some(consts::eval_int(&t, self.env).unwrap_or(0))
            }
            _ => None,
        };
        let mut items: Vec<(Option<TExpr>, TExpr, i64)> = Vec::with_capacity(elements.len());
        let checks: Vec<(Binder, i64)> = match probe {
            Some(v) => vec![(Binder::Int(v), v)],
            None => elements.clone(),
        };
        for (value, k) in checks {
            self.binders.push(Binding { name: r.binder.name.clone(), value, scope_len: self.scope.len() });
            let filter = r.filter.as_ref().map(|f| self.condition(f, "the `where` of a reduction"));
            let body = self.expr(&r.body);
            self.binders.pop();
            items.push((filter, body, k));
        }
        // The body's type, the same for every element (ints widen when some are reals).
        let mut ty = Ty::Error;
        for (f, b, _) in &items {
            if b.ty == Ty::Error || f.as_ref().is_some_and(|f| f.ty == Ty::Error) {
                return TExpr::error(span);
            }
            ty = match (ty, b.ty) {
                (Ty::Error, t) => t,
                (a, b) if a == b => a,
                (Ty::Int, Ty::Real) | (Ty::Real, Ty::Int) => Ty::Real,
                (a, b) => {
                    let (a, b) = (self.type_name(a), self.type_name(b));
                    self.diags.push(Diagnostic::error(
                        Code::TypeMismatch,
                        format!("the body of `{}` has type `{a}` for one element and `{b}` for another", r.op.name),
                        r.body.span,
                        "types differ between elements",
                    ));
                    return TExpr::error(span);
                }
            };
        }
        let wants = match op {
            Op::Any | Op::All | Op::Count => matches!(ty, Ty::Bool),
            Op::Sum => matches!(ty, Ty::Int | Ty::Real | Ty::Vec2 | Ty::Vec3),
            Op::Min | Op::Max | Op::ArgMin | Op::ArgMax => matches!(ty, Ty::Int | Ty::Real),
        };
        if !wants {
            let tn = self.type_name(ty);
            let accepted = match op {
                Op::Any | Op::All | Op::Count => "a `bool` condition",
                Op::Sum => "numbers and vectors",
                _ => "numbers (`int` or `real`)",
            };
            self.diags.push(
                Diagnostic::error(
                    Code::BadReduction,
                    format!("cannot take `{}` of `{tn}`", r.op.name),
                    r.body.span,
                    format!("this is `{tn}`"),
                )
                .with_help(format!("the body of `{}` is {accepted}", r.op.name)),
            );
            return TExpr::error(span);
        }
        if probe.is_some() {
            items.clear();
        }
        if ty == Ty::Real {
            for item in &mut items {
                item.1 = to_real(std::mem::replace(&mut item.1, TExpr::error(span)));
            }
        }
        let mut b = Unroll { cx: self, lets: Vec::new(), span, name: r.op.name.clone() };
        let value = b.build(op, ty, items);
        if b.lets.is_empty() {
            return value;
        }
        let ty = value.ty;
        TExpr { kind: TExprKind::Block(b.lets, Box::new(value)), ty, span }
    }

    /// The elements of `lo .. hi` (`0 .. hi` without `lo`): each value, twice.
    fn range_elements(&mut self, lo: Option<&ast::Expr>, hi: &ast::Expr) -> Option<Vec<(Binder, i64)>> {
        let from = match lo {
            Some(lo) => self.range_bound(lo, "the start of a range"),
            None => Some(0),
        };
        let to = self.range_bound(hi, "the end of a range");
        let span = lo.map_or(hi.span, |lo| lo.span.to(hi.span));
        let values = self.range_values(from?, to?, span)?;
        Some(values.into_iter().map(|v| (Binder::Int(v), v)).collect())
    }

    /// A `bool` condition, reported (E0304) when it is not one.
    fn condition(&mut self, e: &ast::Expr, what: &str) -> TExpr {
        let c = self.expr(e);
        if c.ty != Ty::Bool && c.ty != Ty::Error {
            let got = self.type_name(c.ty);
            self.diags.push(
                Diagnostic::error(
                    Code::ConditionNotBool,
                    format!("{what} must be `bool`, found `{got}`"),
                    c.span,
                    "not a `bool`",
                )
                .with_help("compare the value, e.g. `x > 0.5`"),
            );
            return TExpr::error(c.span);
        }
        c
    }
}

fn n_span(spec: &ast::ArraySpec) -> Span {
    match &spec.domain {
        Domain::Count(n) => n.span,
        _ => spec.span,
    }
}

/// Builds a reduction's block of `let`s: one accumulator update per element, in index order.
struct Unroll<'c, 'a> {
    cx: &'c mut LayerCx<'a>,
    lets: Vec<(LocalId, TExpr)>,
    span: Span,
    name: String,
}

impl Unroll<'_, '_> {
    fn t(&self, kind: TExprKind, ty: Ty) -> TExpr {
        TExpr { kind, ty, span: self.span }
    }

    /// `let <fresh> = value;`, and the local's value.
    fn bind(&mut self, what: &str, value: TExpr) -> TExpr {
        let id = LocalId(self.cx.locals.len() as u32);
        let ty = value.ty;
        self.cx.locals.push((format!("{}#{what}", self.name), ty));
        self.lets.push((id, value));
        self.t(TExprKind::Local(id), ty)
    }

    fn bin(&self, op: BinaryOp, l: TExpr, r: TExpr, ty: Ty) -> TExpr {
        self.t(TExprKind::Binary(op, Box::new(l), Box::new(r)), ty)
    }

    fn pick(&self, c: TExpr, a: TExpr, b: TExpr) -> TExpr {
        let ty = a.ty;
        self.t(TExprKind::If(vec![(c, a)], Box::new(b)), ty)
    }

    fn zero(&self, ty: Ty) -> TExpr {
        match ty {
            Ty::Int => self.t(TExprKind::Int(0), Ty::Int),
            Ty::Vec2 | Ty::Vec3 => {
                let n = if ty == Ty::Vec2 { 2 } else { 3 };
                let items = (0..n).map(|_| self.t(TExprKind::Real(0.0), Ty::Real)).collect();
                self.t(TExprKind::Vector(items), ty)
            }
            _ => self.t(TExprKind::Real(0.0), Ty::Real),
        }
    }

    fn build(&mut self, op: Op, ty: Ty, items: Vec<(Option<TExpr>, TExpr, i64)>) -> TExpr {
        match op {
            Op::Any | Op::All => {
                let (join, empty) = if op == Op::Any { (BinaryOp::Or, false) } else { (BinaryOp::And, true) };
                let mut acc: Option<TExpr> = None;
                for (filter, body, _) in items {
                    // `any`: the filter and the body hold; `all`: the body holds where the filter does.
                    let cond = match (filter, op) {
                        (Some(f), Op::Any) => self.bin(BinaryOp::And, f, body, Ty::Bool),
                        (Some(f), _) => {
                            let not_f = self.t(TExprKind::Unary(UnaryOp::Not, Box::new(f)), Ty::Bool);
                            self.bin(BinaryOp::Or, not_f, body, Ty::Bool)
                        }
                        (None, _) => body,
                    };
                    let next = match acc.take() {
                        Some(a) => self.bin(join, a, cond, Ty::Bool),
                        None => cond,
                    };
                    acc = Some(self.bind("acc", next));
                }
                acc.unwrap_or_else(|| self.t(TExprKind::Bool(empty), Ty::Bool))
            }
            Op::Count => {
                let mut acc = self.t(TExprKind::Int(0), Ty::Int);
                for (filter, body, _) in items {
                    let cond = match filter {
                        Some(f) => self.bin(BinaryOp::And, f, body, Ty::Bool),
                        None => body,
                    };
                    let one = self.t(TExprKind::Int(1), Ty::Int);
                    let plus = self.bin(BinaryOp::Add, acc.clone(), one, Ty::Int);
                    let next = self.pick(cond, plus, acc);
                    acc = self.bind("count", next);
                }
                acc
            }
            Op::Sum => {
                // `e0 + e1 + ...` as one writes it by hand; with a filter, from 0.
                let mut acc: Option<TExpr> = None;
                for (filter, body, _) in items {
                    let next = match (filter, acc.take()) {
                        (None, None) => body,
                        (None, Some(a)) => self.bin(BinaryOp::Add, a, body, ty),
                        (Some(f), a) => {
                            let a = a.unwrap_or_else(|| self.zero(ty));
                            let plus = self.bin(BinaryOp::Add, a.clone(), body, ty);
                            self.pick(f, plus, a)
                        }
                    };
                    acc = Some(self.bind("sum", next));
                }
                acc.unwrap_or_else(|| self.zero(ty))
            }
            Op::Min | Op::Max => {
                let f = if op == Op::Min { Builtin::Min } else { Builtin::Max };
                let mut acc: Option<TExpr> = None;
                let filtered = items.iter().any(|(p, _, _)| p.is_some());
                let mut seen = self.t(TExprKind::Bool(false), Ty::Bool);
                for (filter, body, _) in items {
                    let next = match (filter, acc.take()) {
                        (None, None) => body,
                        (None, Some(a)) => self.t(TExprKind::Builtin(f, vec![a, body.clone()]), ty),
                        (Some(p), a) => {
                            // With a filter: the first element that passes starts the minimum.
                            let a = a.unwrap_or_else(|| self.zero(ty));
                            let p = self.bind("pass", p);
                            let both = self.t(TExprKind::Builtin(f, vec![a.clone(), body.clone()]), ty);
                            let first_or_both = self.pick(seen.clone(), both, body);
                            let next = self.pick(p.clone(), first_or_both, a);
                            let s = self.bin(BinaryOp::Or, seen.clone(), p, Ty::Bool);
                            seen = self.bind("seen", s);
                            next
                        }
                    };
                    acc = Some(self.bind(if filtered { "best" } else { "acc" }, next));
                }
                acc.unwrap_or_else(|| self.zero(ty))
            }
            Op::ArgMin | Op::ArgMax => {
                let better = if op == Op::ArgMin { BinaryOp::Lt } else { BinaryOp::Gt };
                let mut best = self.t(TExprKind::Int(-1), Ty::Int);
                let mut key = self.zero(ty);
                for (filter, body, k) in items {
                    let filter = filter.map(|p| self.bind("pass", p));
                    // The key is computed for the elements that pass the filter only.
                    let kv = match filter.clone() {
                        Some(p) => self.pick(p, body, key.clone()),
                        None => body,
                    };
                    let kv = self.bind("key", kv);
                    let none_yet = self.bin(BinaryOp::Lt, best.clone(), self.t(TExprKind::Int(0), Ty::Int), Ty::Bool);
                    let beats = self.bin(better, kv.clone(), key.clone(), Ty::Bool);
                    let mut take = self.bin(BinaryOp::Or, none_yet, beats, Ty::Bool);
                    if ty == Ty::Real {
                        // A NaN key is never chosen.
                        let not_nan = self.bin(BinaryOp::Eq, kv.clone(), kv.clone(), Ty::Bool);
                        take = self.bin(BinaryOp::And, not_nan, take, Ty::Bool);
                    }
                    if let Some(p) = filter {
                        take = self.bin(BinaryOp::And, p, take, Ty::Bool);
                    }
                    let take = self.bind("take", take);
                    let idx = self.t(TExprKind::Int(k), Ty::Int);
                    let nb = self.pick(take.clone(), idx, best);
                    best = self.bind("index", nb);
                    let nk = self.pick(take, kv, key);
                    key = self.bind("best", nk);
                }
                best
            }
        }
    }
}

/// The declaration of an array element, for [`LayerCx::add_sensor`].
pub fn element_name(base: &str, k: usize) -> String {
    format!("{base}[{k}]")
}

/// Whether `decl` declares an array.
pub fn is_array(decl: SensorDecl<'_>) -> bool {
    match decl {
        SensorDecl::Input(i) => i.array.is_some(),
        SensorDecl::Derived(s) => s.array.is_some(),
        SensorDecl::Mirror(_) => false,
    }
}
