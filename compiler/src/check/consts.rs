//! Evaluation of constant expressions: `const` items, gains, defaults, agent arguments, port
//! indices, `prev` depths.
//!
//! Guarantees: evaluation never panics (integer overflow and division by zero give `None`,
//! which callers treat as "not known at compile time"); values of `const` items are computed
//! once, in order, so evaluating one never recurses into another.

use crate::check::Env;
use crate::hir::{Builtin, TExpr, TExprKind};
use crate::parse::ast::{BinaryOp, UnaryOp};

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Real(f64),
    Vec2([f64; 2]),
    Vec3([f64; 3]),
    Pose2([f64; 3]),
    Enum(u32),
    Struct(Vec<Value>),
}

impl Value {
    pub fn as_real(&self) -> Option<f64> {
        match self {
            Value::Real(v) => Some(*v),
            Value::Int(v) => Some(*v as f64),
            _ => None,
        }
    }
}

pub fn eval_int(e: &TExpr, env: &Env) -> Option<i64> {
    match eval(e, env, None)? {
        Value::Int(v) => Some(v),
        _ => None,
    }
}

pub fn eval_real(e: &TExpr, env: &Env) -> Option<f64> {
    eval(e, env, None)?.as_real()
}

/// Evaluates `e`; `params` gives the agent's parameter values when they are known.
pub fn eval(e: &TExpr, env: &Env, params: Option<&[Value]>) -> Option<Value> {
    eval_with(e, env.const_values, params)
}

/// [`eval`] with the values of the `const` items given directly (after checking, they are in
/// [`crate::hir::Hir::const_values`]).
pub fn eval_with(e: &TExpr, consts: &[Option<Value>], params: Option<&[Value]>) -> Option<Value> {
    use Value::*;
    Some(match &e.kind {
        TExprKind::Int(v) => Int(*v),
        TExprKind::Real(v) => Real(*v),
        TExprKind::Bool(v) => Bool(*v),
        TExprKind::Variant(_, i) => Enum(*i),
        TExprKind::Param(i) => params?.get(*i as usize)?.clone(),
        TExprKind::Const(c) => consts.get(c.index())?.clone()?,
        TExprKind::ToReal(inner) => Real(eval_with(inner, consts, params)?.as_real()?),
        TExprKind::Unary(op, inner) => match (op, eval_with(inner, consts, params)?) {
            (UnaryOp::Neg, Int(v)) => Int(v.checked_neg()?),
            (UnaryOp::Neg, Real(v)) => Real(-v),
            (UnaryOp::Neg, Vec2([x, y])) => Vec2([-x, -y]),
            (UnaryOp::Neg, Vec3([x, y, z])) => Vec3([-x, -y, -z]),
            (UnaryOp::Not, Bool(v)) => Bool(!v),
            _ => return None,
        },
        TExprKind::Binary(op, l, r) => binary(*op, eval_with(l, consts, params)?, eval_with(r, consts, params)?)?,
        TExprKind::Vector(items) => {
            let v: Vec<f64> = items.iter().map(|i| eval_with(i, consts, params)?.as_real()).collect::<Option<_>>()?;
            match v.as_slice() {
                [x, y] => Vec2([*x, *y]),
                [x, y, z] => Vec3([*x, *y, *z]),
                _ => return None,
            }
        }
        TExprKind::Struct(_, fields) => {
            Struct(fields.iter().map(|f| eval_with(f, consts, params)).collect::<Option<_>>()?)
        }
        TExprKind::Field(base, i) => match eval_with(base, consts, params)? {
            Vec2(v) => Real(*v.get(*i as usize)?),
            Vec3(v) | Pose2(v) => Real(*v.get(*i as usize)?),
            Struct(f) => f.get(*i as usize)?.clone(),
            _ => return None,
        },
        TExprKind::Position(base) => match eval_with(base, consts, params)? {
            Vec3([x, y, _]) | Pose2([x, y, _]) => Vec2([x, y]),
            _ => return None,
        },
        TExprKind::If(branches, otherwise) => {
            for (c, v) in branches {
                if eval_with(c, consts, params)? == Bool(true) {
                    return eval_with(v, consts, params);
                }
            }
            eval_with(otherwise, consts, params)?
        }
        TExprKind::Builtin(b, args) => {
            builtin(*b, &args.iter().map(|a| eval_with(a, consts, params)).collect::<Option<Vec<_>>>()?)?
        }
        _ => return None,
    })
}

/// `sign` of a real: −1, 0 or 1 (0 for ±0; NaN stays NaN), unlike `f64::signum`.
pub fn nbh_sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

fn binary(op: BinaryOp, l: Value, r: Value) -> Option<Value> {
    use BinaryOp::*;
    use Value::*;
    Some(match (op, l, r) {
        (Add, Int(a), Int(b)) => Int(a.checked_add(b)?),
        (Sub, Int(a), Int(b)) => Int(a.checked_sub(b)?),
        (Mul, Int(a), Int(b)) => Int(a.checked_mul(b)?),
        (Div, Int(a), Int(b)) => Int(a.checked_div(b)?),
        (Rem, Int(a), Int(b)) => Int(a.checked_rem(b)?),
        (Add, Real(a), Real(b)) => Real(a + b),
        (Sub, Real(a), Real(b)) => Real(a - b),
        (Mul, Real(a), Real(b)) => Real(a * b),
        (Div, Real(a), Real(b)) => Real(a / b),
        (Rem, Real(a), Real(b)) => Real(a % b),
        (Lt, a, b) => Bool(a.as_real()? < b.as_real()?),
        (Le, a, b) => Bool(a.as_real()? <= b.as_real()?),
        (Gt, a, b) => Bool(a.as_real()? > b.as_real()?),
        (Ge, a, b) => Bool(a.as_real()? >= b.as_real()?),
        (Eq, a, b) => Bool(a == b),
        (Ne, a, b) => Bool(a != b),
        (And, Bool(a), Bool(b)) => Bool(a && b),
        (Or, Bool(a), Bool(b)) => Bool(a || b),
        (Add, Vec2(a), Vec2(b)) => Vec2([a[0] + b[0], a[1] + b[1]]),
        (Sub, Vec2(a), Vec2(b)) => Vec2([a[0] - b[0], a[1] - b[1]]),
        (Add, Vec3(a), Vec3(b)) => Vec3([a[0] + b[0], a[1] + b[1], a[2] + b[2]]),
        (Sub, Vec3(a), Vec3(b)) => Vec3([a[0] - b[0], a[1] - b[1], a[2] - b[2]]),
        (Mul, Vec2(a), Real(s)) | (Mul, Real(s), Vec2(a)) => Vec2([a[0] * s, a[1] * s]),
        (Mul, Vec3(a), Real(s)) | (Mul, Real(s), Vec3(a)) => Vec3([a[0] * s, a[1] * s, a[2] * s]),
        (Div, Vec2(a), Real(s)) => Vec2([a[0] / s, a[1] / s]),
        (Div, Vec3(a), Real(s)) => Vec3([a[0] / s, a[1] / s, a[2] / s]),
        _ => return None,
    })
}

fn builtin(b: Builtin, args: &[Value]) -> Option<Value> {
    use Value::*;
    let r = |i: usize| args.get(i).and_then(Value::as_real);
    Some(match b {
        Builtin::Min => match (args.first()?, args.get(1)?) {
            (Int(a), Int(b)) => Int(*a.min(b)),
            _ => Real(r(0)?.min(r(1)?)),
        },
        Builtin::Max => match (args.first()?, args.get(1)?) {
            (Int(a), Int(b)) => Int(*a.max(b)),
            _ => Real(r(0)?.max(r(1)?)),
        },
        Builtin::Clamp => match (args.first()?, args.get(1)?, args.get(2)?) {
            (Int(x), Int(lo), Int(hi)) if lo <= hi => Int((*x).clamp(*lo, *hi)),
            _ => {
                let (x, lo, hi) = (r(0)?, r(1)?, r(2)?);
                if lo > hi || lo.is_nan() || hi.is_nan() {
                    return None;
                }
                Real(x.clamp(lo, hi))
            }
        },
        Builtin::Abs => match args.first()? {
            Int(v) => Int(v.checked_abs()?),
            v => Real(v.as_real()?.abs()),
        },
        Builtin::Sign => match args.first()? {
            Int(v) => Int(v.signum()),
            v => Real(nbh_sign(v.as_real()?)),
        },
        Builtin::Sqrt => Real(r(0)?.sqrt()),
        Builtin::Sin => Real(r(0)?.sin()),
        Builtin::Cos => Real(r(0)?.cos()),
        Builtin::Tan => Real(r(0)?.tan()),
        Builtin::Asin => Real(r(0)?.asin()),
        Builtin::Acos => Real(r(0)?.acos()),
        Builtin::Atan => Real(r(0)?.atan()),
        Builtin::Atan2 => Real(r(0)?.atan2(r(1)?)),
        Builtin::Exp => Real(r(0)?.exp()),
        Builtin::Ln => Real(r(0)?.ln()),
        Builtin::Floor => Real(r(0)?.floor()),
        Builtin::Round => Real(r(0)?.round()),
        Builtin::Hypot => Real(r(0)?.hypot(r(1)?)),
        Builtin::WrapAngle => {
            let tau = std::f64::consts::TAU;
            Real((r(0)? + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI)
        }
        Builtin::Ramp => {
            let (x, a, b) = (r(0)?, r(1)?, r(2)?);
            Real(if a == b { if x >= b { 1.0 } else { 0.0 } } else { ((x - a) / (b - a)).clamp(0.0, 1.0) })
        }
        Builtin::Lerp => {
            let t = r(2)?;
            match (args.first()?, args.get(1)?) {
                (Vec2(a), Vec2(b)) => Vec2([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]),
                (Vec3(a), Vec3(b)) => {
                    Vec3([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t])
                }
                _ => Real(r(0)? + (r(1)? - r(0)?) * t),
            }
        }
        Builtin::Vec2 => Vec2([r(0)?, r(1)?]),
        Builtin::Vec3 => Vec3([r(0)?, r(1)?, r(2)?]),
        Builtin::Pose2 => Pose2([r(0)?, r(1)?, r(2)?]),
        Builtin::Pose2FromPosition => match args.first()? {
            Vec2([x, y]) => Pose2([*x, *y, r(1)?]),
            _ => return None,
        },
        Builtin::ToReal => Real(r(0)?),
        Builtin::Norm => match args.first()? {
            Vec2([x, y]) => Real(x.hypot(*y)),
            Vec3([x, y, z]) => Real((x * x + y * y + z * z).sqrt()),
            _ => return None,
        },
        Builtin::Dot => match (args.first()?, args.get(1)?) {
            (Vec2(a), Vec2(b)) => Real(a[0] * b[0] + a[1] * b[1]),
            (Vec3(a), Vec3(b)) => Real(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]),
            _ => return None,
        },
        Builtin::Angle => match args.first()? {
            Vec2([x, y]) => Real(y.atan2(*x)),
            _ => return None,
        },
        Builtin::Rotate => match args.first()? {
            Vec2([x, y]) => {
                let (s, c) = r(1)?.sin_cos();
                Vec2([c * x - s * y, s * x + c * y])
            }
            _ => return None,
        },
    })
}
