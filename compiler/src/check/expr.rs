//! Type checking of expressions: AST [`ast::Expr`] → typed, resolved [`TExpr`].
//!
//! Guarantees: the result's `ty` is the expression's type (or [`Ty::Error`] after a reported
//! error, which later checks accept silently); names are resolved to sensors, params, constants,
//! locals and behaviors of the current layer; stateful built-ins got their own state slot;
//! every non-`prev` sensor read is recorded in `reads`, which the sensor-order pass uses.

use crate::check::builtins::{self, Report};
use crate::check::layer::{Below, LayerCx, Place};
use crate::diagnostics::{Code, Diagnostic};
use crate::hir::*;
use crate::parse::ast::{self, BinaryOp, ExprKind, UnaryOp};
use crate::resolve::Global;
use crate::span::Span;
use crate::suggest;

/// Longest `prev(x, k)` history.
pub const MAX_PREV_DEPTH: i64 = 256;

impl Report for LayerCx<'_> {
    fn report(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
    fn type_name(&self, ty: Ty) -> String {
        self.env.hir.type_name(ty)
    }
}

pub(crate) fn to_real(e: TExpr) -> TExpr {
    if e.ty == Ty::Int {
        let span = e.span;
        TExpr { kind: TExprKind::ToReal(Box::new(e)), ty: Ty::Real, span }
    } else {
        e
    }
}

impl LayerCx<'_> {
    /// Checks `e` and converts it to `want` (ints widen to reals), reporting a mismatch.
    pub fn expect(&mut self, e: &ast::Expr, want: Ty, what: &str) -> TExpr {
        let t = self.expr(e);
        self.coerce(t, want, what)
    }

    pub fn coerce(&mut self, t: TExpr, want: Ty, what: &str) -> TExpr {
        if t.ty == want || t.ty == Ty::Error || want == Ty::Error {
            return t;
        }
        if t.ty == Ty::Int && want == Ty::Real {
            return to_real(t);
        }
        let (got, expected) = (self.type_name(t.ty), self.type_name(want));
        let mut d = Diagnostic::error(
            Code::TypeMismatch,
            format!("mismatched types: {what} must be `{expected}`, found `{got}`"),
            t.span,
            format!("expected `{expected}`, found `{got}`"),
        );
        if t.ty == Ty::Real && want == Ty::Int {
            d = d.with_help("reals do not convert to int implicitly; use an int expression");
        } else if want == Ty::Bool && t.ty.is_numeric() {
            d = d.with_help("compare the number, e.g. `x > 0.5`");
        } else if matches!(want, Ty::Vec2 | Ty::Vec3) && t.ty.is_numeric() {
            d = d.with_help("vectors are written `[x, y]` or `[x, y, z]`");
        }
        self.diags.push(d);
        TExpr::error(t.span)
    }

    pub fn expr(&mut self, e: &ast::Expr) -> TExpr {
        let span = e.span;
        let typed = |kind, ty| TExpr { kind, ty, span };
        match &e.kind {
            ExprKind::Int(v) => typed(TExprKind::Int(*v), Ty::Int),
            ExprKind::Real(v) => typed(TExprKind::Real(*v), Ty::Real),
            ExprKind::Bool(v) => typed(TExprKind::Bool(*v), Ty::Bool),
            ExprKind::Error => TExpr::error(span),
            ExprKind::Name(id) => self.name(id),
            ExprKind::Variant(enum_name, variant) => self.variant(enum_name, variant, span),
            ExprKind::Unary(op, inner) => {
                let t = self.expr(inner);
                match (op, t.ty) {
                    (_, Ty::Error) => TExpr::error(span),
                    (UnaryOp::Neg, Ty::Int | Ty::Real | Ty::Vec2 | Ty::Vec3) => {
                        let ty = t.ty;
                        typed(TExprKind::Unary(*op, Box::new(t)), ty)
                    }
                    (UnaryOp::Not, Ty::Bool) => typed(TExprKind::Unary(*op, Box::new(t)), Ty::Bool),
                    (op, ty) => {
                        let sym = if *op == UnaryOp::Neg { "-" } else { "!" };
                        let name = self.type_name(ty);
                        self.diags.push(Diagnostic::error(
                            Code::BadOperand,
                            format!("cannot apply `{sym}` to `{name}`"),
                            span,
                            format!("`{sym}` is not defined for `{name}`"),
                        ));
                        TExpr::error(span)
                    }
                }
            }
            ExprKind::Binary(op, l, r) => {
                let l = self.expr(l);
                let r = self.expr(r);
                self.binary(*op, l, r, span)
            }
            ExprKind::Call(name, args) => self.call(name, args, span),
            ExprKind::MethodCall(recv, method, args) => self.method_call(recv, method, args, span),
            ExprKind::Field(base, field) => self.field(base, field, span),
            ExprKind::Index(base, index) => self.index(base, index, span),
            ExprKind::Reduce(r) => self.reduce(r, span),
            ExprKind::Vector(items) => {
                let ty = match items.len() {
                    2 => Ty::Vec2,
                    3 => Ty::Vec3,
                    n => {
                        self.diags.push(
                            Diagnostic::error(
                                Code::TypeMismatch,
                                format!("vectors have 2 or 3 components, this one has {n}"),
                                span,
                                "not a vec2 or vec3",
                            )
                            .with_help("use a struct for other sizes"),
                        );
                        Ty::Error
                    }
                };
                let items: Vec<TExpr> = items.iter().map(|i| self.expect(i, Ty::Real, "a vector component")).collect();
                if ty == Ty::Error {
                    return TExpr::error(span);
                }
                typed(TExprKind::Vector(items), ty)
            }
            ExprKind::Struct(name, fields) => self.struct_literal(name, fields, span),
            ExprKind::If(branches, otherwise) => {
                let mut checked = Vec::new();
                let mut ty = None;
                for (cond, block) in branches {
                    let c = self.expr(cond);
                    if c.ty != Ty::Bool && c.ty != Ty::Error {
                        let got = self.type_name(c.ty);
                        self.diags.push(
                            Diagnostic::error(
                                Code::ConditionNotBool,
                                format!("condition of `if` must be `bool`, found `{got}`"),
                                c.span,
                                "not a `bool`",
                            )
                            .with_help("compare the value, e.g. `x > 0.5`"),
                        );
                    }
                    let v = self.block(block);
                    ty = Some(self.unify_branch(ty, &v));
                    checked.push((c, v));
                }
                let o = self.block(otherwise);
                let ty = self.unify_branch(ty, &o);
                // Widen int branches when the others are real.
                let (checked, o) = if ty == Ty::Real {
                    (checked.into_iter().map(|(c, v)| (c, to_real(v))).collect(), to_real(o))
                } else {
                    (checked, o)
                };
                if ty == Ty::Error {
                    return TExpr::error(span);
                }
                typed(TExprKind::If(checked, Box::new(o)), ty)
            }
            ExprKind::Block(b) => self.block(b),
        }
    }

    fn unify_branch(&mut self, so_far: Option<Ty>, branch: &TExpr) -> Ty {
        let Some(prev) = so_far else { return branch.ty };
        match (prev, branch.ty) {
            (a, b) if a == b => a,
            (Ty::Error, _) | (_, Ty::Error) => Ty::Error,
            (Ty::Int, Ty::Real) | (Ty::Real, Ty::Int) => Ty::Real,
            (a, b) => {
                let (a, b) = (self.type_name(a), self.type_name(b));
                self.diags.push(
                    Diagnostic::error(
                        Code::TypeMismatch,
                        format!("`if` branches have different types: `{a}` and `{b}`"),
                        branch.span,
                        format!("this branch is `{b}`"),
                    )
                    .with_help("every branch of an `if` must give the same type"),
                );
                Ty::Error
            }
        }
    }

    pub fn block(&mut self, b: &ast::Block) -> TExpr {
        let depth = self.scope.len();
        let mut lets = Vec::new();
        for l in &b.lets {
            lets.push(self.let_binding(l));
        }
        let value = self.expr(&b.value);
        self.scope.truncate(depth);
        if lets.is_empty() {
            return value;
        }
        let ty = value.ty;
        TExpr { kind: TExprKind::Block(lets, Box::new(value)), ty, span: b.span }
    }

    /// Checks a `let` and brings its name into scope.
    pub fn let_binding(&mut self, l: &ast::Let) -> (LocalId, TExpr) {
        let mut value = self.expr(&l.value);
        self.reject_non_finite_constants(&value);
        if let Some(t) = &l.ty {
            let want = self.env.g.ty(t, self.diags);
            value = self.coerce(value, want, "the value of this `let`");
        }
        let id = LocalId(self.locals.len() as u32);
        self.locals.push((l.name.name.clone(), value.ty));
        self.scope.push((l.name.name.clone(), id));
        (id, value)
    }

    pub(crate) fn not_constant(&mut self, what: &str, span: Span) -> TExpr {
        let place = self.place.describe();
        self.diags.push(
            Diagnostic::error(
                Code::NotConstant,
                format!("{place} must be a constant, but it reads {what}"),
                span,
                "not a constant",
            )
            .with_help("use literals, `const` items and agent parameters here"),
        );
        TExpr::error(span)
    }

    fn name(&mut self, id: &ast::Ident) -> TExpr {
        let span = id.span;
        let name = id.name.as_str();
        if let Some(b) = self.binding(name) {
            return self.binder_expr(b, span);
        }
        if let Some((_, local)) = self.scope.iter().rev().find(|(n, _)| n == name) {
            let local = *local;
            let ty = self.locals[local.index()].1;
            return TExpr { kind: TExprKind::Local(local), ty, span };
        }
        if let Some(&sid) = self.sensor_names.get(name) {
            if self.place.is_constant() {
                return self.not_constant(&format!("sensor `{name}`"), span);
            }
            let ty = self.sensor_type(sid);
            self.note_read(sid, span);
            return TExpr { kind: TExprKind::Sensor(sid), ty, span };
        }
        if let Some(i) = self.params.iter().position(|(n, _)| n == name) {
            if !self.params_allowed {
                return self.not_constant(&format!("parameter `{name}`"), span);
            }
            return TExpr { kind: TExprKind::Param(i as u32), ty: self.params[i].1, span };
        }
        if let Some(Global::Const(c)) = self.env.g.lookup(name) {
            let Some(def) = self.env.hir.consts.get(c.index()) else {
                self.diags.push(
                    Diagnostic::error(
                        Code::UnknownName,
                        format!("constant `{name}` is used before its definition"),
                        span,
                        "defined later",
                    )
                    .with_help("a constant can only use constants defined before it; move this definition below"),
                );
                return TExpr::error(span);
            };
            return TExpr { kind: TExprKind::Const(c), ty: def.ty, span };
        }
        if name == "active_time" {
            return self.active_time(None, span);
        }
        if let Some(e) = self.array_as_value(id) {
            return e;
        }
        // Known things that cannot be read like this: say why.
        if self.actuator_names.contains_key(name) {
            self.diags.push(
                Diagnostic::error(
                    Code::UnknownName,
                    format!("actuator `{name}` cannot be read directly"),
                    span,
                    "an actuator",
                )
                .with_help(format!(
                    "its value of the previous step is `prev({name})`; the layers below see it through a `mirror`"
                )),
            );
            return TExpr::error(span);
        }
        if self.behavior_names.contains_key(name) {
            self.diags.push(
                Diagnostic::error(Code::UnknownName, format!("behavior `{name}` is not a value"), span, "a behavior")
                    .with_help(format!("its activation of the previous step is `active({name})`")),
            );
            return TExpr::error(span);
        }
        if let Some(part) = self.below.part_names().find(|p| *p == name) {
            self.diags.push(
                Diagnostic::error(
                    Code::LowerSensorWithoutAggregate,
                    format!("`{part}` is a part of this agent, not a value"),
                    span,
                    "a child agent",
                )
                .with_help(format!("read its sensors through an aggregate, e.g. `last({part}.sensor)`")),
            );
            return TExpr::error(span);
        }
        if self.is_broken(name) {
            return TExpr::error(span);
        }
        let candidates: Vec<String> = self
            .scope
            .iter()
            .map(|(n, _)| n.clone())
            .chain(self.sensor_names.keys().cloned())
            .chain(self.params.iter().map(|(n, _)| n.clone()))
            .chain(self.env.g.names_of(|g| matches!(g, Global::Const(_))).map(str::to_string))
            .collect();
        let mut d =
            Diagnostic::error(Code::UnknownName, format!("cannot find `{name}` in this scope"), span, "not found");
        if let Some(help) = suggest::help(name, candidates.iter().map(String::as_str)) {
            d = d.with_help(help);
        } else if let Some(g) = self.env.g.lookup(name) {
            d = d.with_help(format!("`{name}` is {}, not a value", crate::resolve::describe(g)));
        }
        self.diags.push(d);
        TExpr::error(span)
    }

    fn variant(&mut self, enum_name: &ast::Ident, variant: &ast::Ident, span: Span) -> TExpr {
        match self.env.g.lookup(&enum_name.name) {
            Some(Global::Enum(id)) => {
                let def = &self.env.hir.enums[id.index()];
                match def.variants.iter().position(|v| *v == variant.name) {
                    Some(i) => TExpr { kind: TExprKind::Variant(id, i as u32), ty: Ty::Enum(id), span },
                    None => {
                        let mut d = Diagnostic::error(
                            Code::UnknownVariant,
                            format!("no variant `{}` in enum `{}`", variant.name, def.name),
                            variant.span,
                            "unknown variant",
                        )
                        .with_label(def.span, format!("`{}` is defined here", def.name));
                        d = match suggest::help(&variant.name, def.variants.iter().map(String::as_str)) {
                            Some(h) => d.with_help(h),
                            None => d.with_help(format!("the variants are {}", def.variants.join(", "))),
                        };
                        self.diags.push(d);
                        TExpr::error(span)
                    }
                }
            }
            _ if self.env.g.is_broken(&enum_name.name) => TExpr::error(span),
            _ => {
                let mut d = Diagnostic::error(
                    Code::UnknownType,
                    format!("unknown enum `{}`", enum_name.name),
                    enum_name.span,
                    "not an enum",
                );
                if let Some(h) = suggest::help(&enum_name.name, self.env.g.names_of(|g| matches!(g, Global::Enum(_)))) {
                    d = d.with_help(h);
                }
                self.diags.push(d);
                TExpr::error(span)
            }
        }
    }

    fn binary(&mut self, op: BinaryOp, l: TExpr, r: TExpr, span: Span) -> TExpr {
        use BinaryOp::*;
        if l.ty == Ty::Error || r.ty == Ty::Error {
            return TExpr::error(span);
        }
        let make = |l: TExpr, r: TExpr, ty| TExpr { kind: TExprKind::Binary(op, Box::new(l), Box::new(r)), ty, span };
        let numeric = l.ty.is_numeric() && r.ty.is_numeric();
        let both_int = l.ty == Ty::Int && r.ty == Ty::Int;
        let is_vec = |t: Ty| matches!(t, Ty::Vec2 | Ty::Vec3);
        match op {
            Or | And if l.ty == Ty::Bool && r.ty == Ty::Bool => return make(l, r, Ty::Bool),
            Eq | Ne if numeric => {
                return if both_int { make(l, r, Ty::Bool) } else { make(to_real(l), to_real(r), Ty::Bool) };
            }
            Eq | Ne if l.ty == r.ty && matches!(l.ty, Ty::Bool | Ty::Enum(_)) => {
                return make(l, r, Ty::Bool);
            }
            Lt | Le | Gt | Ge if numeric => {
                return if both_int { make(l, r, Ty::Bool) } else { make(to_real(l), to_real(r), Ty::Bool) };
            }
            Add | Sub | Mul | Div | Rem if numeric => {
                return if both_int { make(l, r, Ty::Int) } else { make(to_real(l), to_real(r), Ty::Real) };
            }
            Add | Sub if l.ty == r.ty && is_vec(l.ty) => {
                let ty = l.ty;
                return make(l, r, ty);
            }
            Mul if is_vec(l.ty) && r.ty.is_numeric() => {
                let ty = l.ty;
                return make(l, to_real(r), ty);
            }
            Mul if l.ty.is_numeric() && is_vec(r.ty) => {
                let ty = r.ty;
                return make(to_real(l), r, ty);
            }
            Div if is_vec(l.ty) && r.ty.is_numeric() => {
                let ty = l.ty;
                return make(l, to_real(r), ty);
            }
            _ => {}
        }
        let (lt, rt) = (self.type_name(l.ty), self.type_name(r.ty));
        let sym = op.symbol();
        let mut d = Diagnostic::error(
            Code::BadOperand,
            format!("cannot apply `{sym}` to `{lt}` and `{rt}`"),
            span,
            format!("`{lt} {sym} {rt}` is not defined"),
        );
        d = match op {
            Or | And => d.with_help("`&&` and `||` combine two `bool`s"),
            Eq | Ne => d.with_help("`==` compares two values of the same type (numbers, bools or enum values)"),
            Mul if is_vec(l.ty) && is_vec(r.ty) => d.with_help("use `dot(a, b)` for the dot product"),
            _ => d.with_help("arithmetic works on numbers, and on vectors with `+`, `-`, and `*`/`/` by a number"),
        };
        self.diags.push(d);
        TExpr::error(span)
    }

    fn field(&mut self, base: &ast::Expr, field: &ast::Ident, span: Span) -> TExpr {
        // `trunk.pitch` outside an aggregate: a lower sensor read directly.
        if let ExprKind::Name(b) = &base.kind {
            let is_local = self.scope.iter().any(|(n, _)| *n == b.name)
                || self.sensor_names.contains_key(&b.name)
                || self.binding(&b.name).is_some();
            if !is_local && self.below.part_names().chain(self.below.layer_name()).any(|p| p == b.name) {
                self.diags.push(
                    Diagnostic::error(
                        Code::LowerSensorWithoutAggregate,
                        format!("sensor `{}.{}` of the layer below is read without an aggregate", b.name, field.name),
                        span,
                        "read directly",
                    )
                    .with_note("the layer below may run several steps per step of this layer; an aggregate says how to combine them")
                    .with_help(format!("use e.g. `last({}.{})`, `mean(...)` or `any(...)`", b.name, field.name)),
                );
                return TExpr::error(span);
            }
        }
        let b = self.expr(base);
        let name = field.name.as_str();
        let component = |i: u32, ty| TExpr { kind: TExprKind::Field(Box::new(b.clone()), i), ty, span };
        match (b.ty, name) {
            (Ty::Error, _) => TExpr::error(span),
            (Ty::Vec2 | Ty::Vec3 | Ty::Pose2, "x") => component(0, Ty::Real),
            (Ty::Vec2 | Ty::Vec3 | Ty::Pose2, "y") => component(1, Ty::Real),
            (Ty::Vec3, "z") | (Ty::Pose2, "theta") => component(2, Ty::Real),
            (Ty::Pose2, "pos") | (Ty::Vec3, "xy") => {
                TExpr { kind: TExprKind::Position(Box::new(b)), ty: Ty::Vec2, span }
            }
            (Ty::Struct(id), _) => {
                let def = &self.env.hir.structs[id.index()];
                match def.fields.iter().position(|(n, _)| n == name) {
                    Some(i) => {
                        let ty = def.fields[i].1;
                        component(i as u32, ty)
                    }
                    None => {
                        let mut d = Diagnostic::error(
                            Code::UnknownField,
                            format!("struct `{}` has no field `{name}`", def.name),
                            field.span,
                            "unknown field",
                        )
                        .with_label(def.span, format!("`{}` is defined here", def.name));
                        d = match suggest::help(name, def.fields.iter().map(|(n, _)| n.as_str())) {
                            Some(h) => d.with_help(h),
                            None => d.with_help(format!(
                                "its fields are {}",
                                def.fields.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
                            )),
                        };
                        self.diags.push(d);
                        TExpr::error(span)
                    }
                }
            }
            (ty, _) => {
                let tn = self.type_name(ty);
                let fields = match ty {
                    Ty::Vec2 => "`x` and `y`",
                    Ty::Vec3 => "`x`, `y`, `z` and `xy`",
                    Ty::Pose2 => "`x`, `y`, `theta` and `pos`",
                    _ => "none",
                };
                self.diags.push(
                    Diagnostic::error(
                        Code::UnknownField,
                        format!("`{tn}` has no field `{name}`"),
                        field.span,
                        "unknown field",
                    )
                    .with_help(format!("the fields of `{tn}` are {fields}")),
                );
                TExpr::error(span)
            }
        }
    }

    fn struct_literal(&mut self, name: &ast::Ident, fields: &[(ast::Ident, ast::Expr)], span: Span) -> TExpr {
        let Some(Global::Struct(id)) = self.env.g.lookup(&name.name) else {
            for (_, e) in fields {
                self.expr(e);
            }
            if self.env.g.is_broken(&name.name) {
                return TExpr::error(span);
            }
            let mut d = Diagnostic::error(
                Code::UnknownType,
                format!("unknown struct `{}`", name.name),
                name.span,
                "not a struct",
            );
            if let Some(h) = suggest::help(&name.name, self.env.g.names_of(|g| matches!(g, Global::Struct(_)))) {
                d = d.with_help(h);
            }
            self.diags.push(d);
            return TExpr::error(span);
        };
        let def_fields = self.env.hir.structs[id.index()].fields.clone();
        let def_name = self.env.hir.structs[id.index()].name.clone();
        let mut values: Vec<Option<TExpr>> = vec![None; def_fields.len()];
        for (f, e) in fields {
            match def_fields.iter().position(|(n, _)| *n == f.name) {
                Some(i) if values[i].is_some() => {
                    self.diags.push(Diagnostic::error(
                        Code::DuplicateName,
                        format!("field `{}` given twice", f.name),
                        f.span,
                        "again here",
                    ));
                }
                Some(i) => {
                    let v = self.expect(e, def_fields[i].1, &format!("field `{}`", f.name));
                    values[i] = Some(v);
                }
                None => {
                    let mut d = Diagnostic::error(
                        Code::UnknownField,
                        format!("struct `{def_name}` has no field `{}`", f.name),
                        f.span,
                        "unknown field",
                    );
                    if let Some(h) = suggest::help(&f.name, def_fields.iter().map(|(n, _)| n.as_str())) {
                        d = d.with_help(h);
                    }
                    self.diags.push(d);
                }
            }
        }
        let missing: Vec<&str> =
            def_fields.iter().zip(&values).filter(|(_, v)| v.is_none()).map(|((n, _), _)| n.as_str()).collect();
        if !missing.is_empty() {
            self.diags.push(
                Diagnostic::error(
                    Code::BadArguments,
                    format!(
                        "missing field{} {} in `{def_name}`",
                        if missing.len() == 1 { "" } else { "s" },
                        missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", ")
                    ),
                    span,
                    "incomplete struct",
                )
                .with_help("give every field a value"),
            );
            return TExpr::error(span);
        }
        let values = values.into_iter().map(|v| v.unwrap_or_else(|| TExpr::error(span))).collect();
        TExpr { kind: TExprKind::Struct(id, values), ty: Ty::Struct(id), span }
    }

    fn method_call(&mut self, recv: &ast::Expr, method: &ast::Ident, args: &[ast::Expr], span: Span) -> TExpr {
        let ExprKind::Name(r) = &recv.kind else {
            let checked: Vec<TExpr> = args.iter().map(|a| self.expr(a)).collect();
            let _ = checked;
            self.diags.push(
                Diagnostic::error(
                    Code::UnknownFunction,
                    format!("`{}` is called on something that is not a component", method.name),
                    recv.span,
                    "not a component instance",
                )
                .with_help("methods exist only on `component` instances of the layer: `gait.step(...)`"),
            );
            return TExpr::error(span);
        };
        let Some(&(index, comp)) = self.component_names.get(&r.name) else {
            for a in args {
                self.expr(a);
            }
            if self.is_broken(&r.name) {
                return TExpr::error(span);
            }
            // A value has no methods: E0206, like a call on any expression that is no component.
            let value = if self.scope.iter().any(|(n, _)| *n == r.name) {
                Some("a `let`")
            } else if self.sensor_names.contains_key(&r.name) {
                Some("a sensor")
            } else if self.actuator_names.contains_key(&r.name) {
                Some("an actuator")
            } else if self.params.iter().any(|(n, _)| *n == r.name) {
                Some("a parameter")
            } else if matches!(self.env.g.lookup(&r.name), Some(Global::Const(_))) {
                Some("a constant")
            } else {
                None
            };
            let d = match value {
                Some(what) => Diagnostic::error(
                    Code::UnknownFunction,
                    format!("`{}` is {what}, which has no method `{}`", r.name, method.name),
                    r.span,
                    "not a component instance",
                )
                .with_help(
                    "methods exist only on `component` instances of the layer; built-in functions take the \
                     value as an argument: `norm(v)`, not `v.norm()`",
                ),
                None => {
                    let d = Diagnostic::error(
                        Code::UnknownName,
                        format!("no component `{}` in this layer", r.name),
                        r.span,
                        "not a component instance",
                    );
                    match suggest::help(&r.name, self.component_names.keys().map(String::as_str)) {
                        Some(h) => d.with_help(h),
                        None => d.with_help("declare it in the layer: `component NAME: ComponentType;`"),
                    }
                }
            };
            self.diags.push(d);
            return TExpr::error(span);
        };
        if self.place.is_constant() {
            return self.not_constant(&format!("component `{}`", r.name), span);
        }
        let def = &self.env.hir.components[comp.index()];
        let Some(mi) = def.methods.iter().position(|m| m.name == method.name) else {
            let mut d = Diagnostic::error(
                Code::UnknownFunction,
                format!("component `{}` has no method `{}`", def.name, method.name),
                method.span,
                "unknown method",
            )
            .with_label(def.span, format!("`{}` is declared here", def.name));
            if let Some(h) = suggest::help(&method.name, def.methods.iter().map(|m| m.name.as_str())) {
                d = d.with_help(h);
            }
            self.diags.push(d);
            return TExpr::error(span);
        };
        let m = def.methods[mi].clone();
        let args = self.call_args(&m.name, &m.params, args, span);
        let Some(args) = args else {
            return TExpr::error(span);
        };
        TExpr { kind: TExprKind::Method { component: index, method: mi as u32, args }, ty: m.ret, span }
    }

    /// Checks positional arguments against a signature.
    fn call_args(&mut self, name: &str, params: &[(String, Ty)], args: &[ast::Expr], span: Span) -> Option<Vec<TExpr>> {
        if params.len() != args.len() {
            let sig = params.iter().map(|(n, t)| format!("{n}: {}", self.type_name(*t))).collect::<Vec<_>>().join(", ");
            self.diags.push(Diagnostic::error(
                Code::WrongArity,
                format!(
                    "`{name}` takes {} argument{}, {} given",
                    params.len(),
                    if params.len() == 1 { "" } else { "s" },
                    args.len()
                ),
                span,
                format!("expected `{name}({sig})`"),
            ));
            for a in args {
                self.expr(a);
            }
            return None;
        }
        Some(params.iter().zip(args).map(|((pn, pt), a)| self.expect(a, *pt, &format!("argument `{pn}`"))).collect())
    }

    fn call(&mut self, name: &ast::Ident, args: &[ast::Expr], span: Span) -> TExpr {
        let n = name.name.as_str();
        match n {
            "prev" => return self.prev(args, span),
            "active" => return self.active(args, span),
            "active_time" => {
                return match args {
                    [] => self.active_time(None, span),
                    [ast::Expr { kind: ExprKind::Name(b), .. }] => self.active_time(Some(b), span),
                    _ => {
                        self.diags.push(Diagnostic::error(
                            Code::WrongArity,
                            "`active_time` takes no argument or one behavior name",
                            span,
                            "expected `active_time` or `active_time(Behavior)`",
                        ));
                        TExpr::error(span)
                    }
                };
            }
            "since" | "hysteresis" => return self.timer(n, args, span),
            "mean" | "sum" | "first" | "last" | "any" | "all" => {
                return self.aggregate(n, args, span);
            }
            "min" | "max" if args.len() == 1 => return self.aggregate(n, args, span),
            _ => {}
        }
        if let Some((_, b)) = builtins::PURE.iter().find(|(bn, _)| *bn == n) {
            let checked: Vec<TExpr> = args.iter().map(|a| self.expr(a)).collect();
            return builtins::check_pure(*b, n, checked, span, self);
        }
        match self.env.g.lookup(n) {
            Some(Global::Fn(id)) => {
                if self.place.is_constant() {
                    for a in args {
                        self.expr(a);
                    }
                    return self.not_constant(&format!("a call of the native function `{n}`"), span);
                }
                let def = self.env.hir.functions[id.index()].clone();
                match self.call_args(n, &def.params, args, span) {
                    Some(args) => TExpr { kind: TExprKind::Call(id, args), ty: def.ret, span },
                    None => TExpr::error(span),
                }
            }
            other => {
                for a in args {
                    self.expr(a);
                }
                if self.env.g.is_broken(n) {
                    return TExpr::error(span);
                }
                let mut d = Diagnostic::error(
                    Code::UnknownFunction,
                    format!("cannot find function `{n}`"),
                    name.span,
                    "not a function",
                );
                let candidates: Vec<String> = builtins::all_names()
                    .map(str::to_string)
                    .chain(self.env.g.names_of(|g| matches!(g, Global::Fn(_))).map(str::to_string))
                    .collect();
                d = match (suggest::help(n, candidates.iter().map(String::as_str)), other) {
                    (Some(h), _) => d.with_help(h),
                    (None, Some(Global::Component(_))) => d.with_help(format!("`{n}` is a component: declare an instance in the layer (`component c: {n};`) and call its methods")),
                    (None, Some(g)) => d.with_help(format!("`{n}` is {}", crate::resolve::describe(g))),
                    (None, None) => d.with_help("declare native functions with `extern fn NAME(...) -> T = \"rust::path\";`"),
                };
                self.diags.push(d);
                TExpr::error(span)
            }
        }
    }

    fn prev(&mut self, args: &[ast::Expr], span: Span) -> TExpr {
        let (target, k) = match args {
            [t] => (t, 1),
            [t, k] => {
                let kt = self.with_constant_place(|cx| cx.expr(k));
                match crate::check::consts::eval_int(&kt, self.env) {
                    Some(v) if (1..=MAX_PREV_DEPTH).contains(&v) => (t, v as u32),
                    Some(v) => {
                        self.diags.push(
                            Diagnostic::error(
                                Code::BadPrev,
                                format!("`prev` looks {v} steps back; it must be between 1 and {MAX_PREV_DEPTH}"),
                                k.span,
                                "out of range",
                            )
                            .with_help("`prev(x)` is the previous step, `prev(x, 2)` the one before"),
                        );
                        return TExpr::error(span);
                    }
                    None => {
                        if kt.ty != Ty::Error {
                            self.diags.push(
                                Diagnostic::error(
                                    Code::NotConstant,
                                    "the step count of `prev` must be a constant int",
                                    k.span,
                                    "not a constant int",
                                )
                                .with_help("write a number: `prev(x, 3)`"),
                            );
                        }
                        return TExpr::error(span);
                    }
                }
            }
            _ => {
                self.diags.push(Diagnostic::error(
                    Code::WrongArity,
                    format!("`prev` takes 1 or 2 arguments, {} given", args.len()),
                    span,
                    "expected `prev(x)` or `prev(x, k)`",
                ));
                return TExpr::error(span);
            }
        };
        if self.place.is_constant() {
            return self.not_constant("`prev`", span);
        }
        // `prev(w[2])`, and `prev(m)` of a binder that stands for an element.
        let element = match &target.kind {
            ExprKind::Index(..) => Some(self.expr(target)),
            ExprKind::Name(n) => match self.binding(&n.name) {
                Some(crate::check::arrays::Binder::Sensor(sid)) => {
                    Some(TExpr { kind: TExprKind::Sensor(sid), ty: self.sensor_type(sid), span: target.span })
                }
                _ => None,
            },
            _ => None,
        };
        if let Some(e) = element {
            let TExprKind::Sensor(sid) = e.kind else { return TExpr::error(span) };
            let ty = self.sensor_type(sid);
            let slot = &mut self.sensors[sid.index()];
            slot.read = true;
            slot.prev_depth = slot.prev_depth.max(k);
            slot.prev_uses.push(span);
            return TExpr { kind: TExprKind::PrevSensor(sid, k), ty, span };
        }
        let ExprKind::Name(name) = &target.kind else {
            self.diags.push(
                Diagnostic::error(
                    Code::BadPrev,
                    "`prev` takes the name of a sensor or an actuator of this layer",
                    target.span,
                    "not a name",
                )
                .with_help("keep the history of an expression by making it a sensor first"),
            );
            return TExpr::error(span);
        };
        if let Some(&sid) = self.sensor_names.get(&name.name) {
            let ty = self.sensor_type(sid);
            self.sensors[sid.index()].read = true;
            let slot = &mut self.sensors[sid.index()];
            slot.prev_depth = slot.prev_depth.max(k);
            slot.prev_uses.push(span);
            return TExpr { kind: TExprKind::PrevSensor(sid, k), ty, span };
        }
        if let Some(&(aid, ty)) = self.actuator_names.get(&name.name) {
            let depth = &mut self.actuator_prev_depth[aid.index()];
            *depth = (*depth).max(k);
            return TExpr { kind: TExprKind::PrevActuator(aid, k), ty, span };
        }
        if self.is_broken(&name.name) {
            return TExpr::error(span);
        }
        let candidates: Vec<&str> =
            self.sensor_names.keys().chain(self.actuator_names.keys()).map(String::as_str).collect();
        let mut d = Diagnostic::error(
            Code::BadPrev,
            format!("`prev` of `{}`, which is not a sensor or actuator of this layer", name.name),
            name.span,
            "no history kept for this",
        );
        d = match suggest::help(&name.name, candidates) {
            Some(h) => d.with_help(h),
            None => d.with_help(
                "`prev` works on sensors and actuators of the same layer; for other values make a sensor first",
            ),
        };
        self.diags.push(d);
        TExpr::error(span)
    }

    fn behavior_arg(&mut self, b: &ast::Ident) -> Option<BehaviorId> {
        match self.behavior_names.get(&b.name) {
            Some(&id) => Some(id),
            None if self.broken.contains(&b.name) => None,
            None => {
                let mut d = Diagnostic::error(
                    Code::UnknownBehavior,
                    format!("no behavior `{}` in this layer", b.name),
                    b.span,
                    "unknown behavior",
                );
                if let Some(h) = suggest::help(&b.name, self.behavior_names.keys().map(String::as_str)) {
                    d = d.with_help(h);
                }
                self.diags.push(d);
                None
            }
        }
    }

    fn active(&mut self, args: &[ast::Expr], span: Span) -> TExpr {
        let [ast::Expr { kind: ExprKind::Name(b), .. }] = args else {
            self.diags.push(Diagnostic::error(
                Code::WrongArity,
                "`active` takes the name of one behavior of this layer",
                span,
                "expected `active(Behavior)`",
            ));
            return TExpr::error(span);
        };
        if self.place.is_constant() {
            return self.not_constant("`active`", span);
        }
        match self.behavior_arg(b) {
            Some(id) => TExpr { kind: TExprKind::Activation(id), ty: Ty::Real, span },
            None => TExpr::error(span),
        }
    }

    fn active_time(&mut self, behavior: Option<&ast::Ident>, span: Span) -> TExpr {
        if self.place.is_constant() {
            return self.not_constant("`active_time`", span);
        }
        let id = match behavior {
            Some(b) => self.behavior_arg(b),
            None => match self.place {
                Place::Behavior(id) => Some(id),
                _ => {
                    self.diags.push(
                        Diagnostic::error(
                            Code::MisplacedBuiltin,
                            "`active_time` without a behavior name outside a behavior",
                            span,
                            "which behavior?",
                        )
                        .with_help("name it: `active_time(Behavior)`"),
                    );
                    None
                }
            },
        };
        match id {
            Some(id) => TExpr { kind: TExprKind::ActiveTime(id), ty: Ty::Real, span },
            None => TExpr::error(span),
        }
    }

    fn timer(&mut self, name: &str, args: &[ast::Expr], span: Span) -> TExpr {
        if self.place.is_constant() {
            return self.not_constant(&format!("`{name}`"), span);
        }
        let (slot, want, ret, sig) = match name {
            "since" => (StateSlot::Since, 1, Ty::Real, "since(condition)"),
            _ => (StateSlot::Hysteresis, 3, Ty::Bool, "hysteresis(x, low, high)"),
        };
        if args.len() != want {
            self.diags.push(Diagnostic::error(
                Code::WrongArity,
                format!("`{name}` takes {want} argument{}, {} given", if want == 1 { "" } else { "s" }, args.len()),
                span,
                format!("expected `{sig}`"),
            ));
            return TExpr::error(span);
        }
        let checked: Vec<TExpr> = if name == "since" {
            let c = self.expr(&args[0]);
            if c.ty != Ty::Bool && c.ty != Ty::Error {
                let got = self.type_name(c.ty);
                self.diags.push(Diagnostic::error(
                    Code::ConditionNotBool,
                    format!("condition of `since` must be `bool`, found `{got}`"),
                    c.span,
                    "not a `bool`",
                ));
            }
            vec![c]
        } else {
            args.iter().map(|a| self.expect(a, Ty::Real, "an argument of `hysteresis`")).collect()
        };
        let id = StateId(self.states.len() as u32);
        self.states.push(slot);
        TExpr { kind: TExprKind::Stateful(id, checked), ty: ret, span }
    }

    fn aggregate(&mut self, name: &str, args: &[ast::Expr], span: Span) -> TExpr {
        let op = match name {
            "mean" => AggregateOp::Mean,
            "min" => AggregateOp::Min,
            "max" => AggregateOp::Max,
            "sum" => AggregateOp::Sum,
            "first" => AggregateOp::First,
            "last" => AggregateOp::Last,
            "any" => AggregateOp::Any,
            _ => AggregateOp::All,
        };
        let [arg] = args else {
            self.diags.push(Diagnostic::error(
                Code::WrongArity,
                format!("the aggregate `{name}` takes one sensor of the layer below, {} given", args.len()),
                span,
                format!("expected `{name}(part.sensor)`"),
            ));
            return TExpr::error(span);
        };
        if !matches!(self.place, Place::Sensor(_)) {
            self.diags.push(
                Diagnostic::error(
                    Code::MisplacedBuiltin,
                    format!("aggregate `{name}` outside a sensor definition"),
                    span,
                    "aggregates define sensors",
                )
                .with_help(format!("define a sensor, `sensor s = {name}(...);`, and use it here")),
            );
            return TExpr::error(span);
        }
        let ExprKind::Field(base, sensor) = &arg.kind else {
            return self.bad_aggregate_arg(name, arg.span);
        };
        if matches!(base.kind, ExprKind::Error) {
            return TExpr::error(span); // an element index that failed: reported
        }
        let ExprKind::Name(source) = &base.kind else {
            return self.bad_aggregate_arg(name, arg.span);
        };
        // `any(l in legs: any(l.fallen))`: the binder stands for one part of an array.
        let element;
        let source = match self.binding(&source.name) {
            Some(crate::check::arrays::Binder::Part(p)) => {
                element = ast::Ident { name: p, span: source.span };
                &element
            }
            _ => source,
        };
        let Some((lower, sensor_def)) = self.lower_sensor(source, sensor) else {
            return TExpr::error(span);
        };
        if sensor_def.phase == Phase::Acted {
            let mut d = Diagnostic::error(
                Code::AggregateOfMirror,
                format!("`{}.{}` depends on a mirror and cannot be aggregated", source.name, sensor.name),
                arg.span,
                "aggregated here",
            )
            .with_label(sensor_def.span, format!("`{}` is defined here, in the layer below", sensor.name))
            .with_note("sensors are aggregated in the bottom-up sense pass, but mirrors are only known in the top-down act pass of the same tick");
            d = d.with_help("aggregate the sensors it is computed from instead, or compute it in this layer");
            self.diags.push(d);
            return TExpr::error(span);
        }
        let input_ty = sensor_def.ty;
        let ty = match (op, input_ty) {
            (_, Ty::Error) => Ty::Error,
            (AggregateOp::Mean, Ty::Int | Ty::Real) => Ty::Real,
            (AggregateOp::Mean | AggregateOp::Sum, Ty::Vec2 | Ty::Vec3) => input_ty,
            (AggregateOp::Sum | AggregateOp::Min | AggregateOp::Max, Ty::Int | Ty::Real) => input_ty,
            (AggregateOp::First | AggregateOp::Last, t) => t,
            (AggregateOp::Any | AggregateOp::All, Ty::Bool) => Ty::Bool,
            (op, t) => {
                let tn = self.type_name(t);
                let accepted = match op {
                    AggregateOp::Mean | AggregateOp::Sum => "numbers and vectors",
                    AggregateOp::Min | AggregateOp::Max => "numbers",
                    _ => "`bool`s",
                };
                self.diags.push(
                    Diagnostic::error(
                        Code::BadAggregate,
                        format!("cannot take `{name}` of `{tn}`"),
                        arg.span,
                        format!("this is `{tn}`"),
                    )
                    .with_help(format!("`{name}` works on {accepted}; `first` and `last` work on every type")),
                );
                Ty::Error
            }
        };
        if ty == Ty::Error {
            return TExpr::error(span);
        }
        let id = StateId(self.states.len() as u32);
        self.states.push(StateSlot::Aggregate { op, source: lower, input_ty, ty });
        TExpr { kind: TExprKind::Stateful(id, Vec::new()), ty, span }
    }

    fn bad_aggregate_arg(&mut self, name: &str, span: Span) -> TExpr {
        self.diags.push(
            Diagnostic::error(Code::BadAggregate, format!("`{name}` aggregates one sensor of the layer below"), span, "not a sensor of the layer below")
                .with_help(format!("write `{name}(part.sensor)` for a child agent's sensor, or `{name}(layer.sensor)` for the layer below in this agent")),
        );
        TExpr::error(span)
    }

    /// Resolves `source.sensor` in the layer below.
    fn lower_sensor(&mut self, source: &ast::Ident, sensor: &ast::Ident) -> Option<(LowerSource, SensorDef)> {
        type Source<'b> = (Box<dyn Fn(SensorId) -> LowerSource>, &'b LayerDef, &'b [ast::Broken]);
        let (lower, layer, broken): Source<'_> = match &self.below {
            Below::Unknown => return None,
            Below::Nothing => {
                self.diags.push(
                    Diagnostic::error(Code::EmptyLayerBelow, "aggregate in a layer with nothing below", source.span, "there is no layer below")
                        .with_help("this is the lowest layer of an agent without parts; connect physical sensors with `input` instead"),
                );
                return None;
            }
            Below::Layer { index, name, layer, broken } if *name == source.name => {
                let index = *index;
                (Box::new(move |s| LowerSource::Layer { layer: index, sensor: s }), *layer, *broken)
            }
            Below::Parts(parts) => match parts.iter().find(|p| p.name == source.name) {
                Some(p) => {
                    let part = p.part;
                    match p.top {
                        Some(top) => (Box::new(move |s| LowerSource::Part { part, sensor: s }), top, p.broken),
                        // The child has no layers (or failed to check): already reported.
                        None => return None,
                    }
                }
                None => return self.unknown_lower(source),
            },
            Below::Layer { .. } => return self.unknown_lower(source),
        };
        match layer.sensors.iter().position(|s| s.name == sensor.name) {
            Some(i) => Some((lower(SensorId(i as u32)), layer.sensors[i].clone())),
            // Its declaration failed to parse (reported).
            None if ast::declares(broken, &[], &sensor.name) => None,
            None => {
                let mut d = Diagnostic::error(
                    Code::UnknownLowerSensor,
                    format!("`{}` has no sensor `{}` in its layer `{}`", source.name, sensor.name, layer.name),
                    sensor.span,
                    "unknown sensor",
                );
                if layer.actuators.iter().any(|a| a.name == sensor.name) {
                    d = d.with_help(format!("`{}` is an actuator there; only sensors can be aggregated", sensor.name));
                } else if let Some(h) = suggest::help(&sensor.name, layer.sensors.iter().map(|s| s.name.as_str())) {
                    d = d.with_help(h);
                }
                self.diags.push(d);
                None
            }
        }
    }

    fn unknown_lower<T>(&mut self, source: &ast::Ident) -> Option<T> {
        if self.broken_below.contains(&source.name) {
            return None;
        }
        let candidates: Vec<String> =
            self.below.part_names().chain(self.below.layer_name()).map(str::to_string).collect();
        let mut d = Diagnostic::error(
            Code::UnknownLowerSensor,
            format!("`{}` is not a part or the layer below", source.name),
            source.span,
            "not found below",
        );
        d = match suggest::help(&source.name, candidates.iter().map(String::as_str)) {
            Some(h) => d.with_help(h),
            None if candidates.is_empty() => d.with_help("there is nothing below this layer"),
            None => d.with_help(format!("below this layer: {}", candidates.join(", "))),
        };
        self.diags.push(d);
        None
    }
}
