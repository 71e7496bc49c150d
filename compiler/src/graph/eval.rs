//! Constant values for display: agent arguments, port indices and gains of one instance.
//!
//! Guarantees: never panics (overflow, division by zero and anything not constant give
//! `None`); [`show`] always returns text: the value when it is known, else the expression's
//! source text with whitespace collapsed, so a picture never hides what the program says.

use crate::hir::{ConstId, Hir, TExpr, TExprKind};
use crate::parse::ast::{BinaryOp, UnaryOp};
use crate::span::SourceMap;

/// A constant scalar; vectors and structs are shown as source text.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    Int(i64),
    Real(f64),
    Bool(bool),
    Variant(String, String),
}

impl Val {
    fn real(&self) -> Option<f64> {
        match self {
            Val::Int(v) => Some(*v as f64),
            Val::Real(v) => Some(*v),
            _ => None,
        }
    }
}

impl std::fmt::Display for Val {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Val::Int(v) => write!(f, "{v}"),
            // `{:?}` keeps the decimal point (1.0, not 1), as the source writes reals.
            Val::Real(v) => write!(f, "{v:?}"),
            Val::Bool(v) => write!(f, "{v}"),
            Val::Variant(e, v) => write!(f, "{e}::{v}"),
        }
    }
}

/// Constants refer only to earlier constants, so this bounds the recursion with room to spare.
const MAX_DEPTH: u32 = 64;

/// Evaluates `e` with the instance's parameter values (`None` where unknown).
pub fn eval(e: &TExpr, hir: &Hir, params: &[Option<Val>]) -> Option<Val> {
    eval_at(e, hir, params, 0)
}

fn eval_at(e: &TExpr, hir: &Hir, params: &[Option<Val>], depth: u32) -> Option<Val> {
    if depth > MAX_DEPTH {
        return None;
    }
    let sub = |x: &TExpr| eval_at(x, hir, params, depth + 1);
    Some(match &e.kind {
        TExprKind::Int(v) => Val::Int(*v),
        TExprKind::Real(v) => Val::Real(*v),
        TExprKind::Bool(v) => Val::Bool(*v),
        TExprKind::Variant(id, i) => {
            let def = hir.enums.get(id.index())?;
            Val::Variant(def.name.clone(), def.variants.get(*i as usize)?.clone())
        }
        TExprKind::Param(i) => params.get(*i as usize)?.clone()?,
        TExprKind::Const(ConstId(c)) => sub(&hir.consts.get(*c as usize)?.value)?,
        TExprKind::ToReal(inner) => Val::Real(sub(inner)?.real()?),
        TExprKind::Unary(op, inner) => match (op, sub(inner)?) {
            (UnaryOp::Neg, Val::Int(v)) => Val::Int(v.checked_neg()?),
            (UnaryOp::Neg, Val::Real(v)) => Val::Real(-v),
            (UnaryOp::Not, Val::Bool(v)) => Val::Bool(!v),
            _ => return None,
        },
        TExprKind::Binary(op, l, r) => binary(*op, sub(l)?, sub(r)?)?,
        _ => return None,
    })
}

fn binary(op: BinaryOp, l: Val, r: Val) -> Option<Val> {
    use BinaryOp::*;
    Some(match (op, l, r) {
        (Add, Val::Int(a), Val::Int(b)) => Val::Int(a.checked_add(b)?),
        (Sub, Val::Int(a), Val::Int(b)) => Val::Int(a.checked_sub(b)?),
        (Mul, Val::Int(a), Val::Int(b)) => Val::Int(a.checked_mul(b)?),
        (Div, Val::Int(a), Val::Int(b)) => Val::Int(a.checked_div(b)?),
        (Rem, Val::Int(a), Val::Int(b)) => Val::Int(a.checked_rem(b)?),
        (Add, a, b) => Val::Real(a.real()? + b.real()?),
        (Sub, a, b) => Val::Real(a.real()? - b.real()?),
        (Mul, a, b) => Val::Real(a.real()? * b.real()?),
        (Div, a, b) => Val::Real(a.real()? / b.real()?),
        (Eq, a, b) => Val::Bool(a == b),
        (Ne, a, b) => Val::Bool(a != b),
        (Lt, a, b) => Val::Bool(a.real()? < b.real()?),
        (Le, a, b) => Val::Bool(a.real()? <= b.real()?),
        (Gt, a, b) => Val::Bool(a.real()? > b.real()?),
        (Ge, a, b) => Val::Bool(a.real()? >= b.real()?),
        (And, Val::Bool(a), Val::Bool(b)) => Val::Bool(a && b),
        (Or, Val::Bool(a), Val::Bool(b)) => Val::Bool(a || b),
        _ => return None,
    })
}

/// The value of `e` if it is constant for this instance, else its source text.
pub fn show(e: &TExpr, hir: &Hir, sources: &SourceMap, params: &[Option<Val>]) -> String {
    match eval(e, hir, params) {
        Some(v) => v.to_string(),
        None => source_text(e, sources),
    }
}

/// The source text of `e` on one line.
pub fn source_text(e: &TExpr, sources: &SourceMap) -> String {
    let text = if (e.span.file.0 as usize) < sources.files().count() { sources.text(e.span) } else { "" };
    let joined = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if joined.is_empty() { "?".to_string() } else { joined }
}

/// Calls `f` on `e` and every expression inside it, parents first.
pub fn walk(e: &TExpr, f: &mut dyn FnMut(&TExpr)) {
    f(e);
    let each = |xs: &[TExpr], f: &mut dyn FnMut(&TExpr)| xs.iter().for_each(|x| walk(x, f));
    match &e.kind {
        TExprKind::Stateful(_, xs)
        | TExprKind::Builtin(_, xs)
        | TExprKind::Call(_, xs)
        | TExprKind::Vector(xs)
        | TExprKind::Struct(_, xs)
        | TExprKind::Method { args: xs, .. } => each(xs, f),
        TExprKind::ToReal(x) | TExprKind::Unary(_, x) | TExprKind::Field(x, _) | TExprKind::Position(x) => walk(x, f),
        TExprKind::Binary(_, l, r) => {
            walk(l, f);
            walk(r, f);
        }
        TExprKind::If(branches, otherwise) => {
            for (c, v) in branches {
                walk(c, f);
                walk(v, f);
            }
            walk(otherwise, f);
        }
        TExprKind::Block(lets, value) => {
            for (_, v) in lets {
                walk(v, f);
            }
            walk(value, f);
        }
        _ => {}
    }
}
