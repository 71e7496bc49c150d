//! Pairs → AST for expressions, with pest's Pratt parser for operator precedence.
//!
//! Precedence, loosest first: `||`, `&&`, `== !=`, `< <= > >=`, `+ -`, `* / %`, prefix `- !`,
//! postfix `.field` and `.method(...)`. All binary operators are left-associative.

use std::sync::OnceLock;

use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};

use super::ast::*;
use super::{Cx, Rule};
use crate::diagnostics::{Code, Diagnostic};

/// Deepest expression tree accepted; deeper input is an error, so that every recursive pass
/// after parsing has a small, known bound.
pub const MAX_EXPR_DEPTH: u32 = 200;

fn pratt() -> &'static PrattParser<Rule> {
    static PRATT: OnceLock<PrattParser<Rule>> = OnceLock::new();
    PRATT.get_or_init(|| {
        PrattParser::new()
            .op(Op::infix(Rule::or, Assoc::Left))
            .op(Op::infix(Rule::and, Assoc::Left))
            .op(Op::infix(Rule::eq, Assoc::Left) | Op::infix(Rule::ne, Assoc::Left))
            .op(Op::infix(Rule::lt, Assoc::Left)
                | Op::infix(Rule::le, Assoc::Left)
                | Op::infix(Rule::gt, Assoc::Left)
                | Op::infix(Rule::ge, Assoc::Left))
            .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
            .op(Op::infix(Rule::mul, Assoc::Left)
                | Op::infix(Rule::div, Assoc::Left)
                | Op::infix(Rule::rem, Assoc::Left))
            .op(Op::prefix(Rule::neg) | Op::prefix(Rule::not))
            .op(Op::postfix(Rule::field) | Op::postfix(Rule::method_call) | Op::postfix(Rule::index))
    })
}

/// An expression and the depth of its tree.
type Sized = (Expr, u32);

impl Cx<'_> {
    pub(super) fn expr(&self, pair: Pair<'_, Rule>) -> Expr {
        self.expr_depth(pair).0
    }

    fn expr_depth(&self, pair: Pair<'_, Rule>) -> Sized {
        let span = self.span_of(&pair);
        let result = pratt()
            .map_primary(|p| self.primary(p))
            .map_prefix(|op, (rhs, d)| {
                let op_span = self.span_of(&op);
                let kind = match op.as_rule() {
                    Rule::neg => UnaryOp::Neg,
                    _ => UnaryOp::Not,
                };
                let span = op_span.to(rhs.span);
                self.limit(Expr { kind: ExprKind::Unary(kind, Box::new(rhs)), span }, d + 1)
            })
            .map_postfix(|(lhs, d), op| {
                let op_span = self.span_of(&op);
                let span = lhs.span.to(op_span);
                let rule = op.as_rule();
                let mut it = op.into_inner();
                if rule == Rule::index {
                    let Some((index, id)) = it.next().map(|e| self.expr_depth(e)) else { return (lhs, d) };
                    return self
                        .limit(Expr { kind: ExprKind::Index(Box::new(lhs), Box::new(index)), span }, d.max(id) + 1);
                }
                let Some(name) = it.next().map(|n| self.ident(n)) else {
                    return (lhs, d);
                };
                match rule {
                    Rule::method_call => {
                        let (args, ad) = it.next().map(|a| self.args(a)).unwrap_or_default();
                        self.limit(Expr { kind: ExprKind::MethodCall(Box::new(lhs), name, args), span }, d.max(ad) + 1)
                    }
                    _ => self.limit(Expr { kind: ExprKind::Field(Box::new(lhs), name), span }, d + 1),
                }
            })
            .map_infix(|(lhs, ld), op, (rhs, rd)| {
                let kind = match op.as_rule() {
                    Rule::or => BinaryOp::Or,
                    Rule::and => BinaryOp::And,
                    Rule::eq => BinaryOp::Eq,
                    Rule::ne => BinaryOp::Ne,
                    Rule::lt => BinaryOp::Lt,
                    Rule::le => BinaryOp::Le,
                    Rule::gt => BinaryOp::Gt,
                    Rule::ge => BinaryOp::Ge,
                    Rule::add => BinaryOp::Add,
                    Rule::sub => BinaryOp::Sub,
                    Rule::mul => BinaryOp::Mul,
                    Rule::div => BinaryOp::Div,
                    _ => BinaryOp::Rem,
                };
                let span = lhs.span.to(rhs.span);
                self.limit(Expr { kind: ExprKind::Binary(kind, Box::new(lhs), Box::new(rhs)), span }, ld.max(rd) + 1)
            })
            .parse(pair.into_inner());
        // The Pratt parser's span is that of the pieces; keep the whole pair's span for the root.
        (Expr { kind: result.0.kind, span }, result.1)
    }

    /// Replaces a tree deeper than [`MAX_EXPR_DEPTH`] with an error node (reported once).
    fn limit(&self, expr: Expr, depth: u32) -> Sized {
        if depth == MAX_EXPR_DEPTH + 1 {
            self.report(
                Diagnostic::error(
                    Code::TooDeep,
                    format!("expression nested more than {MAX_EXPR_DEPTH} levels deep"),
                    expr.span,
                    "too deep",
                )
                .with_help("split it with `let` or into several sensors"),
            );
        }
        if depth > MAX_EXPR_DEPTH {
            return (Expr { kind: ExprKind::Error, span: expr.span }, MAX_EXPR_DEPTH + 2);
        }
        (expr, depth)
    }

    fn args(&self, p: Pair<'_, Rule>) -> (Vec<Expr>, u32) {
        let mut depth = 0;
        let args = p
            .into_inner()
            .map(|a| {
                let (e, d) = self.expr_depth(a);
                depth = depth.max(d);
                e
            })
            .collect();
        (args, depth)
    }

    fn primary(&self, p: Pair<'_, Rule>) -> Sized {
        let span = self.span_of(&p);
        let leaf = |kind| (Expr { kind, span }, 1);
        match p.as_rule() {
            Rule::int => leaf(self.int_literal(&p).map_or(ExprKind::Error, ExprKind::Int)),
            Rule::real => match p.as_str().replace('_', "").parse::<f64>() {
                Ok(v) if v.is_finite() => leaf(ExprKind::Real(v)),
                _ => {
                    self.report(
                        Diagnostic::error(
                            Code::BadLiteral,
                            "real literal out of range",
                            span,
                            "not a finite 64-bit float",
                        )
                        .with_help("reals range up to about 1.8e308"),
                    );
                    leaf(ExprKind::Error)
                }
            },
            Rule::boolean => leaf(ExprKind::Bool(p.as_str() == "true")),
            Rule::paren => match p.into_inner().next() {
                Some(inner) => {
                    let (e, d) = self.expr_depth(inner);
                    // Keep the parenthesised span so labels cover what the user wrote.
                    (Expr { kind: e.kind, span }, d)
                }
                None => leaf(ExprKind::Error),
            },
            Rule::vector => {
                let mut depth = 0;
                let items = p
                    .into_inner()
                    .map(|e| {
                        let (e, d) = self.expr_depth(e);
                        depth = depth.max(d);
                        e
                    })
                    .collect();
                self.limit(Expr { kind: ExprKind::Vector(items), span }, depth + 1)
            }
            Rule::named => {
                let mut it = p.into_inner();
                let Some(name) = it.next().map(|n| self.ident(n)) else { return leaf(ExprKind::Error) };
                let Some(tail) = it.next() else { return leaf(ExprKind::Name(name)) };
                match tail.as_rule() {
                    Rule::reduction => match self.reduction(name, tail) {
                        Some((r, d)) => self.limit(Expr { kind: ExprKind::Reduce(Box::new(r)), span }, d + 1),
                        None => leaf(ExprKind::Error),
                    },
                    Rule::call_args => {
                        let (args, d) = self.args(tail);
                        self.limit(Expr { kind: ExprKind::Call(name, args), span }, d + 1)
                    }
                    Rule::variant_tail => match tail.into_inner().next() {
                        Some(v) => leaf(ExprKind::Variant(name, self.ident(v))),
                        None => leaf(ExprKind::Error),
                    },
                    _ => {
                        let mut depth = 0;
                        let fields = tail
                            .into_inner()
                            .filter_map(|f| {
                                let mut fi = f.into_inner();
                                let field = self.ident(fi.next()?);
                                let (value, d) = self.expr_depth(fi.next()?);
                                depth = depth.max(d);
                                Some((field, value))
                            })
                            .collect();
                        self.limit(Expr { kind: ExprKind::Struct(name, fields), span }, depth + 1)
                    }
                }
            }
            Rule::if_expr => {
                let mut branches = Vec::new();
                let mut depth = 0;
                let mut it = p.into_inner().peekable();
                // First branch: expr, block.
                if let (Some(c), Some(b)) = (it.next(), it.next()) {
                    let (c, cd) = self.expr_depth(c);
                    let (b, bd) = self.block(b);
                    depth = depth.max(cd).max(bd);
                    branches.push((c, b));
                }
                let mut otherwise = None;
                for rest in it {
                    match rest.as_rule() {
                        Rule::else_if => {
                            let mut ei = rest.into_inner();
                            if let (Some(c), Some(b)) = (ei.next(), ei.next()) {
                                let (c, cd) = self.expr_depth(c);
                                let (b, bd) = self.block(b);
                                depth = depth.max(cd).max(bd);
                                branches.push((c, b));
                            }
                        }
                        _ => {
                            let (b, bd) = self.block(rest);
                            depth = depth.max(bd);
                            otherwise = Some(b);
                        }
                    }
                }
                match otherwise {
                    Some(o) if !branches.is_empty() => {
                        self.limit(Expr { kind: ExprKind::If(branches, Box::new(o)), span }, depth + 1)
                    }
                    _ => leaf(ExprKind::Error),
                }
            }
            Rule::block => {
                let (b, d) = self.block(p);
                self.limit(Expr { kind: ExprKind::Block(Box::new(b)), span }, d + 1)
            }
            _ => leaf(ExprKind::Error),
        }
    }

    /// `(m in mates where PRED: BODY)` after the reduction's name.
    fn reduction(&self, op: Ident, p: Pair<'_, Rule>) -> Option<(Reduce, u32)> {
        let mut it = p.into_inner();
        let binder = self.ident(it.next()?);
        let _in = it.next()?;
        let domain = self.domain(it.next()?)?;
        let mut filter = None;
        let mut depth = 0;
        let mut body = None;
        while let Some(c) = it.next() {
            match c.as_rule() {
                Rule::where_kw => {
                    let (f, d) = self.expr_depth(it.next()?);
                    depth = depth.max(d);
                    filter = Some(f);
                }
                _ => {
                    let (b, d) = self.expr_depth(c);
                    depth = depth.max(d);
                    body = Some(b);
                }
            }
        }
        Some((Reduce { op, binder, domain, filter, body: body? }, depth))
    }

    /// `mates` or `lo .. hi`.
    pub(super) fn domain(&self, p: Pair<'_, Rule>) -> Option<Domain> {
        let inner = p.into_inner().next()?;
        match inner.as_rule() {
            Rule::domain_range => {
                let mut it = inner.into_inner();
                let lo = self.expr(it.next()?);
                let hi = self.expr(it.next()?);
                Some(Domain::Range(lo, hi))
            }
            _ => Some(Domain::Array(self.ident(inner))),
        }
    }

    fn block(&self, p: Pair<'_, Rule>) -> (Block, u32) {
        let span = self.span_of(&p);
        let mut lets = Vec::new();
        let mut value = Expr { kind: ExprKind::Error, span };
        let mut depth = 0;
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::let_stmt => {
                    if let Some(l) = self.let_stmt(c) {
                        lets.push(l);
                    }
                }
                _ => {
                    let (e, d) = self.expr_depth(c);
                    depth = depth.max(d);
                    value = e;
                }
            }
        }
        // Lets in blocks are rare and shallow; count each as one level.
        (Block { lets, value, span }, depth + 1)
    }
}
