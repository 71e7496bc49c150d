//! Signatures of the built-in functions and their type rules.
//!
//! Pure built-ins (`min`, `clamp`, `norm`, `lerp`, ...) are checked here. The built-ins with
//! state or with special arguments (`prev`, `active`, `active_time`, `since`, `hysteresis` and
//! the aggregates) are checked in `check/expr.rs`, because they touch the layer.

use crate::diagnostics::{Code, Diagnostic};
use crate::hir::{Builtin, TExpr, TExprKind, Ty};
use crate::span::Span;

/// Built-ins with special arguments, checked by the expression checker itself.
pub const SPECIAL: &[&str] =
    &["prev", "active", "active_time", "since", "hysteresis", "mean", "sum", "first", "last", "any", "all"];

pub const PURE: &[(&str, Builtin)] = &[
    ("min", Builtin::Min),
    ("max", Builtin::Max),
    ("clamp", Builtin::Clamp),
    ("abs", Builtin::Abs),
    ("sign", Builtin::Sign),
    ("sqrt", Builtin::Sqrt),
    ("sin", Builtin::Sin),
    ("cos", Builtin::Cos),
    ("tan", Builtin::Tan),
    ("asin", Builtin::Asin),
    ("acos", Builtin::Acos),
    ("atan", Builtin::Atan),
    ("atan2", Builtin::Atan2),
    ("exp", Builtin::Exp),
    ("ln", Builtin::Ln),
    ("floor", Builtin::Floor),
    ("round", Builtin::Round),
    ("hypot", Builtin::Hypot),
    ("norm", Builtin::Norm),
    ("dot", Builtin::Dot),
    ("wrap_angle", Builtin::WrapAngle),
    ("lerp", Builtin::Lerp),
    ("ramp", Builtin::Ramp),
    ("rotate", Builtin::Rotate),
    ("angle", Builtin::Angle),
    ("vec2", Builtin::Vec2),
    ("vec3", Builtin::Vec3),
    ("pose2", Builtin::Pose2),
    ("real", Builtin::ToReal),
];

pub fn is_builtin_name(name: &str) -> bool {
    SPECIAL.contains(&name) || PURE.iter().any(|(n, _)| *n == name)
}

pub fn all_names() -> impl Iterator<Item = &'static str> {
    SPECIAL.iter().copied().chain(PURE.iter().map(|(n, _)| *n))
}

/// What the type checker needs from its caller to report problems.
pub trait Report {
    fn report(&mut self, d: Diagnostic);
    fn type_name(&self, ty: Ty) -> String;
}

fn to_real(e: TExpr) -> TExpr {
    if e.ty == Ty::Int {
        let span = e.span;
        TExpr { kind: TExprKind::ToReal(Box::new(e)), ty: Ty::Real, span }
    } else {
        e
    }
}

/// Checks a call of pure built-in `b` with checked arguments.
pub fn check_pure(b: Builtin, name: &str, args: Vec<TExpr>, span: Span, r: &mut impl Report) -> TExpr {
    use Builtin::*;
    let arity = |n: usize, sig: &str, r: &mut dyn FnMut(Diagnostic)| -> bool {
        if args.len() == n {
            return true;
        }
        r(Diagnostic::error(
            Code::WrongArity,
            format!("`{name}` takes {n} argument{}, {} given", if n == 1 { "" } else { "s" }, args.len()),
            span,
            format!("expected `{name}({sig})`"),
        ));
        false
    };
    let mut push = |d: Diagnostic| r.report(d);
    let ok = match b {
        Min | Max | Atan2 | Hypot | Dot | Rotate => arity(2, two_sig(b), &mut push),
        Clamp | Lerp | Ramp | Vec3 => arity(3, three_sig(b), &mut push),
        Vec2 => arity(2, "x: real, y: real", &mut push),
        Pose2 => {
            if args.len() == 2 || args.len() == 3 {
                true
            } else {
                push(Diagnostic::error(
                    Code::WrongArity,
                    format!("`pose2` takes 2 or 3 arguments, {} given", args.len()),
                    span,
                    "expected `pose2(x, y, theta)` or `pose2(position, theta)`",
                ));
                false
            }
        }
        _ => arity(1, "x", &mut push),
    };
    if !ok || args.iter().any(|a| a.ty == Ty::Error) {
        return TExpr::error(span);
    }
    let tys: Vec<Ty> = args.iter().map(|a| a.ty).collect();
    let real_args = |args: Vec<TExpr>| args.into_iter().map(to_real).collect::<Vec<_>>();
    let mismatch = |i: usize, want: &str, r: &mut dyn Report| {
        let got = r.type_name(tys[i]);
        r.report(Diagnostic::error(
            Code::TypeMismatch,
            format!("argument {} of `{name}` must be {want}, found `{got}`", i + 1),
            args[i].span,
            format!("this is `{got}`"),
        ));
        TExpr::error(span)
    };
    let make = |b: Builtin, args: Vec<TExpr>, ty: Ty| TExpr { kind: TExprKind::Builtin(b, args), ty, span };
    match b {
        Min | Max | Clamp => {
            if let Some(i) = tys.iter().position(|t| !t.is_numeric()) {
                return mismatch(i, "a number", r);
            }
            if tys.iter().all(|t| *t == Ty::Int) { make(b, args, Ty::Int) } else { make(b, real_args(args), Ty::Real) }
        }
        Abs | Sign => match tys[0] {
            Ty::Int => make(b, args, Ty::Int),
            Ty::Real => make(b, args, Ty::Real),
            _ => mismatch(0, "a number", r),
        },
        Sqrt | Sin | Cos | Tan | Asin | Acos | Atan | Exp | Ln | Floor | Round | WrapAngle | ToReal => {
            if !tys[0].is_numeric() {
                return mismatch(0, "a number", r);
            }
            make(b, real_args(args), Ty::Real)
        }
        Atan2 | Hypot | Ramp | Vec2 | Vec3 => {
            if let Some(i) = tys.iter().position(|t| !t.is_numeric()) {
                return mismatch(i, "a number", r);
            }
            let ty = match b {
                Vec2 => Ty::Vec2,
                Vec3 => Ty::Vec3,
                _ => Ty::Real,
            };
            make(b, real_args(args), ty)
        }
        Norm => match tys[0] {
            Ty::Vec2 | Ty::Vec3 => make(b, args, Ty::Real),
            _ => mismatch(0, "a vector (`vec2` or `vec3`)", r),
        },
        Angle => match tys[0] {
            Ty::Vec2 => make(b, args, Ty::Real),
            _ => mismatch(0, "a `vec2`", r),
        },
        Dot => match (tys[0], tys[1]) {
            (Ty::Vec2, Ty::Vec2) | (Ty::Vec3, Ty::Vec3) => make(b, args, Ty::Real),
            (Ty::Vec2 | Ty::Vec3, _) => mismatch(1, &format!("a `{}` like the first", r.type_name(tys[0])), r),
            _ => mismatch(0, "a vector (`vec2` or `vec3`)", r),
        },
        Rotate => {
            if tys[0] != Ty::Vec2 {
                return mismatch(0, "a `vec2`", r);
            }
            if !tys[1].is_numeric() {
                return mismatch(1, "an angle (`real`)", r);
            }
            make(b, real_args(args), Ty::Vec2)
        }
        Lerp => {
            let (a, bt) = (tys[0], tys[1]);
            let numeric_pair = a.is_numeric() && bt.is_numeric();
            if !numeric_pair && !a.is_blendable() {
                r.report(
                    Diagnostic::error(
                        Code::NotBlendable,
                        format!("`lerp` cannot blend `{}`", r.type_name(a)),
                        args[0].span,
                        format!("`{}` cannot be interpolated", r.type_name(a)),
                    )
                    .with_help(
                        "only real, vec2 and vec3 values can be blended; choose between discrete values with `if`",
                    ),
                );
                return TExpr::error(span);
            }
            if !numeric_pair && a != bt {
                return mismatch(1, &format!("a `{}` like the first", r.type_name(a)), r);
            }
            if !tys[2].is_numeric() {
                return mismatch(2, "a `real` fraction", r);
            }
            let ty = if numeric_pair { Ty::Real } else { a };
            make(b, real_args(args), ty)
        }
        Pose2 => {
            if args.len() == 2 {
                if tys[0] != Ty::Vec2 {
                    return mismatch(0, "a position (`vec2`)", r);
                }
                if !tys[1].is_numeric() {
                    return mismatch(1, "an angle (`real`)", r);
                }
                make(Pose2FromPosition, real_args(args), Ty::Pose2)
            } else {
                if let Some(i) = tys.iter().position(|t| !t.is_numeric()) {
                    return mismatch(i, "a number", r);
                }
                make(Pose2, real_args(args), Ty::Pose2)
            }
        }
        Pose2FromPosition => make(b, args, Ty::Pose2),
    }
}

fn two_sig(b: Builtin) -> &'static str {
    match b {
        Builtin::Atan2 => "y: real, x: real",
        Builtin::Hypot => "x: real, y: real",
        Builtin::Dot => "a: vec, b: vec",
        Builtin::Rotate => "v: vec2, angle: real",
        _ => "a, b",
    }
}

fn three_sig(b: Builtin) -> &'static str {
    match b {
        Builtin::Clamp => "x, lo, hi",
        Builtin::Lerp => "a, b, t: real",
        Builtin::Ramp => "x: real, from: real, to: real",
        Builtin::Vec3 => "x: real, y: real, z: real",
        _ => "a, b, c",
    }
}
