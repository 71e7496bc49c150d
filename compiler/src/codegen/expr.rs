//! Typed expressions → Rust expressions over the fields of a layer struct (`self`).
//!
//! Guarantees: the Rust has the type of the `.nbh` expression (int = `i64`, real = `f64`,
//! vectors and poses from `nbh_runtime`), never panics (integer arithmetic through
//! `nbh_runtime::builtins`), allocates nothing, and reads state only through the fields named
//! in `codegen/layer.rs`.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::names::{ident, plain, prefixed};
use crate::check::consts::Value;
use crate::hir::*;
use crate::parse::ast::{BinaryOp, UnaryOp};

pub struct ExprGen<'a> {
    pub hir: &'a Hir,
    pub agent: &'a AgentDef,
    pub layer: &'a LayerDef,
    /// In constructors the parameters are function arguments, not fields.
    pub params_as_args: bool,
}

/// `1.5f64`, written so that every float has a decimal point or exponent. The checker rejects
/// non-finite constants (E0307); should one get here anyway, it is written as what it is.
pub fn real(v: f64) -> TokenStream {
    if v.is_nan() {
        return quote!(f64::NAN);
    }
    if v.is_infinite() {
        return if v > 0.0 { quote!(f64::INFINITY) } else { quote!(f64::NEG_INFINITY) };
    }
    let lit = Literal::f64_suffixed(v.abs());
    if v.is_sign_negative() && v != 0.0 { quote!((-#lit)) } else { quote!(#lit) }
}

pub fn int(v: i64) -> TokenStream {
    let lit = Literal::i64_suffixed(v.unsigned_abs() as i64);
    if v == i64::MIN {
        quote!(i64::MIN)
    } else if v < 0 {
        quote!((-#lit))
    } else {
        quote!(#lit)
    }
}

/// The Rust type of a `.nbh` type.
pub fn rust_type(hir: &Hir, ty: Ty) -> TokenStream {
    match ty {
        Ty::Bool => quote!(bool),
        Ty::Int => quote!(i64),
        Ty::Real => quote!(f64),
        Ty::Vec2 => quote!(::nbh_runtime::Vec2),
        Ty::Vec3 => quote!(::nbh_runtime::Vec3),
        Ty::Pose2 => quote!(::nbh_runtime::Pose2),
        Ty::Enum(id) => {
            let n = ident(&hir.enums[id.index()].name);
            quote!(#n)
        }
        Ty::Struct(id) => {
            let n = ident(&hir.structs[id.index()].name);
            quote!(#n)
        }
        Ty::Error => quote!(()),
    }
}

/// A constant value as a Rust expression of type `ty` (usable in `const` items).
pub fn value(hir: &Hir, v: &Value, ty: Ty) -> TokenStream {
    match (v, ty) {
        (Value::Bool(b), _) => quote!(#b),
        (Value::Int(i), Ty::Real) => real(*i as f64),
        (Value::Int(i), _) => int(*i),
        (Value::Real(r), _) => real(*r),
        (Value::Vec2([x, y]), _) => {
            let (x, y) = (real(*x), real(*y));
            quote!(::nbh_runtime::Vec2::new(#x, #y))
        }
        (Value::Vec3([x, y, z]), _) => {
            let (x, y, z) = (real(*x), real(*y), real(*z));
            quote!(::nbh_runtime::Vec3::new(#x, #y, #z))
        }
        (Value::Pose2([x, y, t]), _) => {
            let (x, y, t) = (real(*x), real(*y), real(*t));
            quote!(::nbh_runtime::Pose2::new(#x, #y, #t))
        }
        (Value::Enum(i), Ty::Enum(id)) => {
            let def = &hir.enums[id.index()];
            let (e, v) = (ident(&def.name), ident(&def.variants[*i as usize]));
            quote!(#e::#v)
        }
        (Value::Struct(fields), Ty::Struct(id)) => {
            let def = &hir.structs[id.index()];
            let name = ident(&def.name);
            let inits = def.fields.iter().zip(fields).map(|((f, fty), fv)| {
                let f = ident(f);
                let v = value(hir, fv, *fty);
                quote!(#f: #v)
            });
            quote!(#name { #(#inits),* })
        }
        _ => quote!(::core::default::Default::default()),
    }
}

impl ExprGen<'_> {
    fn sensor(&self, id: SensorId) -> &SensorDef {
        &self.layer.sensors[id.index()]
    }

    pub fn expr(&self, e: &TExpr) -> Result<TokenStream, String> {
        Ok(match &e.kind {
            TExprKind::Int(v) => int(*v),
            TExprKind::Real(v) => real(*v),
            TExprKind::Bool(b) => quote!(#b),
            TExprKind::Variant(en, i) => {
                let def = &self.hir.enums[en.index()];
                let (e, v) = (ident(&def.name), ident(&def.variants[*i as usize]));
                quote!(#e::#v)
            }
            TExprKind::Param(i) => {
                let p = prefixed("p", &self.agent.params[*i as usize].0);
                if self.params_as_args { quote!(#p) } else { quote!(self.#p) }
            }
            TExprKind::Const(c) => {
                let n = ident(&self.hir.consts[c.index()].name);
                quote!(#n)
            }
            TExprKind::Sensor(id) => {
                let f = prefixed("s", &self.sensor(*id).name);
                quote!(self.#f)
            }
            TExprKind::PrevSensor(id, k) => {
                let f = prefixed("prev_s", &self.sensor(*id).name);
                let k = Literal::usize_unsuffixed(*k as usize);
                quote!(self.#f.get(#k))
            }
            TExprKind::PrevActuator(id, k) => {
                let f = prefixed("prev_a", &self.layer.actuators[id.index()].name);
                let k = Literal::usize_unsuffixed(*k as usize);
                quote!(self.#f.get(#k))
            }
            TExprKind::Activation(b) => {
                let f = prefixed("alpha", &self.layer.behaviors[b.index()].name);
                quote!(self.#f)
            }
            TExprKind::ActiveTime(b) => {
                let f = prefixed("time", &self.layer.behaviors[b.index()].name);
                quote!(self.#f.seconds(Self::DT))
            }
            TExprKind::Stateful(id, args) => {
                let f = plain(&format!("st{}", id.0));
                match &self.layer.states[id.index()] {
                    StateSlot::Aggregate { .. } => {
                        let v = plain(&format!("agg{}", id.0));
                        quote!(self.#v)
                    }
                    StateSlot::Since => {
                        let c = self.expr(&args[0])?;
                        quote!(self.#f.update(#c, Self::DT))
                    }
                    StateSlot::Hysteresis => {
                        let (x, lo, hi) = (self.expr(&args[0])?, self.expr(&args[1])?, self.expr(&args[2])?);
                        quote!(self.#f.update(#x, #lo, #hi))
                    }
                }
            }
            TExprKind::Local(id) => {
                let l = plain(&format!("l{}", id.0));
                quote!(#l)
            }
            TExprKind::ToReal(inner) => match inner.kind {
                TExprKind::Int(v) => real(v as f64),
                _ => {
                    let i = self.expr(inner)?;
                    quote!((#i as f64))
                }
            },
            TExprKind::Unary(op, inner) => {
                let i = self.expr(inner)?;
                match (op, inner.ty) {
                    (UnaryOp::Neg, Ty::Int) => quote!(#i.wrapping_neg()),
                    (UnaryOp::Neg, _) => quote!((-#i)),
                    (UnaryOp::Not, _) => quote!((!#i)),
                }
            }
            TExprKind::Binary(op, l, r) => self.binary(*op, l, r)?,
            TExprKind::Builtin(b, args) => self.builtin(*b, args)?,
            TExprKind::Call(f, args) => {
                let path: syn::Path =
                    syn::parse_str(&self.hir.functions[f.index()].rust_path).map_err(|e| e.to_string())?;
                let args = args.iter().map(|a| self.expr(a)).collect::<Result<Vec<_>, _>>()?;
                quote!(#path(#(#args),*))
            }
            TExprKind::Method { component, method, args } => {
                let inst = &self.layer.components[*component as usize];
                let c = prefixed("c", &inst.name);
                let m = ident(&self.hir.components[inst.component.index()].methods[*method as usize].name);
                let args = args.iter().map(|a| self.expr(a)).collect::<Result<Vec<_>, _>>()?;
                quote!(self.#c.#m(#(#args),*))
            }
            TExprKind::Field(base, i) => {
                let b = self.expr(base)?;
                let field = match base.ty {
                    Ty::Struct(id) => ident(&self.hir.structs[id.index()].fields[*i as usize].0),
                    Ty::Pose2 => plain(["x", "y", "theta"][(*i as usize).min(2)]),
                    _ => plain(["x", "y", "z"][(*i as usize).min(2)]),
                };
                quote!(#b.#field)
            }
            TExprKind::Position(base) => {
                let b = self.expr(base)?;
                match base.ty {
                    Ty::Pose2 => quote!(#b.position()),
                    _ => quote!(#b.xy()),
                }
            }
            TExprKind::Vector(items) => {
                let items = items.iter().map(|i| self.expr(i)).collect::<Result<Vec<_>, _>>()?;
                if items.len() == 2 {
                    quote!(::nbh_runtime::Vec2::new(#(#items),*))
                } else {
                    quote!(::nbh_runtime::Vec3::new(#(#items),*))
                }
            }
            TExprKind::Struct(id, fields) => {
                let def = &self.hir.structs[id.index()];
                let name = ident(&def.name);
                let inits = def
                    .fields
                    .iter()
                    .zip(fields)
                    .map(|((f, _), v)| {
                        let f = ident(f);
                        let v = self.expr(v)?;
                        Ok(quote!(#f: #v))
                    })
                    .collect::<Result<Vec<_>, String>>()?;
                quote!(#name { #(#inits),* })
            }
            TExprKind::If(branches, otherwise) => {
                // A branch (or a later condition) that changes state is evaluated whatever the
                // conditions say: every condition and branch in source order, then the pick.
                let eager = TExpr::eager_if(branches, otherwise, &self.layer.states);
                let mut lets = Vec::new();
                let mut out = TokenStream::new();
                for (i, (c, v)) in branches.iter().enumerate() {
                    let (mut c, mut v) = (self.expr(c)?, self.expr(v)?);
                    if eager {
                        let (cn, vn) = (format_ident!("c{}", i), format_ident!("v{}", i));
                        lets.push(quote!(let #cn = #c; let #vn = #v;));
                        (c, v) = (quote!(#cn), quote!(#vn));
                    }
                    if i == 0 {
                        out.extend(quote!(if #c { #v }));
                    } else {
                        out.extend(quote!(else if #c { #v }));
                    }
                }
                let o = self.expr(otherwise)?;
                if eager {
                    quote!({ #(#lets)* let otherwise = #o; #out else { otherwise } })
                } else {
                    quote!((#out else { #o }))
                }
            }
            TExprKind::Block(lets, value) => {
                let lets = lets
                    .iter()
                    .map(|(id, v)| {
                        let l = plain(&format!("l{}", id.0));
                        let v = self.expr(v)?;
                        Ok(quote!(let #l = #v;))
                    })
                    .collect::<Result<Vec<_>, String>>()?;
                let v = self.expr(value)?;
                quote!({ #(#lets)* #v })
            }
            TExprKind::Error => return Err("an expression with an error reached code generation".into()),
        })
    }

    fn binary(&self, op: BinaryOp, l: &TExpr, r: &TExpr) -> Result<TokenStream, String> {
        let (a, b) = (self.expr(l)?, self.expr(r)?);
        let ints = l.ty == Ty::Int && r.ty == Ty::Int;
        Ok(match op {
            BinaryOp::Add if ints => quote!(#a.wrapping_add(#b)),
            BinaryOp::Sub if ints => quote!(#a.wrapping_sub(#b)),
            BinaryOp::Mul if ints => quote!(#a.wrapping_mul(#b)),
            BinaryOp::Div if ints => quote!(::nbh_runtime::builtins::int_div(#a, #b)),
            BinaryOp::Rem if ints => quote!(::nbh_runtime::builtins::int_rem(#a, #b)),
            BinaryOp::Add => quote!((#a + #b)),
            BinaryOp::Sub => quote!((#a - #b)),
            BinaryOp::Mul => quote!((#a * #b)),
            BinaryOp::Div => quote!((#a / #b)),
            BinaryOp::Rem => quote!((#a % #b)),
            BinaryOp::Eq => quote!((#a == #b)),
            BinaryOp::Ne => quote!((#a != #b)),
            BinaryOp::Lt => quote!((#a < #b)),
            BinaryOp::Le => quote!((#a <= #b)),
            BinaryOp::Gt => quote!((#a > #b)),
            BinaryOp::Ge => quote!((#a >= #b)),
            // A right operand that changes state is evaluated whatever the left one is (see
            // `TExpr::changes_state`): `&` and `|` on bools evaluate both, left first.
            BinaryOp::And if r.changes_state(&self.layer.states) => quote!((#a & #b)),
            BinaryOp::Or if r.changes_state(&self.layer.states) => quote!((#a | #b)),
            BinaryOp::And => quote!((#a && #b)),
            BinaryOp::Or => quote!((#a || #b)),
        })
    }

    fn builtin(&self, b: Builtin, args: &[TExpr]) -> Result<TokenStream, String> {
        let a = args.iter().map(|a| self.expr(a)).collect::<Result<Vec<_>, _>>()?;
        let ty0 = args.first().map_or(Ty::Error, |a| a.ty);
        let ints = args.iter().all(|a| a.ty == Ty::Int);
        let rt = quote!(::nbh_runtime::builtins);
        let f = |name: &str| -> TokenStream {
            let n = plain(name);
            quote!(#n)
        };
        // Every built-in is a call into `nbh_runtime::builtins` (that is, `nbh_builtins`), the
        // implementation the constant folder uses too.
        Ok(match (b, a.as_slice()) {
            (Builtin::Min, [x, y]) if ints => quote!(#rt::int_min(#x, #y)),
            (Builtin::Max, [x, y]) if ints => quote!(#rt::int_max(#x, #y)),
            (Builtin::Clamp, [x, lo, hi]) if ints => quote!(#rt::int_clamp(#x, #lo, #hi)),
            (Builtin::Abs, [x]) if ty0 == Ty::Int => quote!(#rt::int_abs(#x)),
            (Builtin::Sign, [x]) if ty0 == Ty::Int => quote!(#rt::int_sign(#x)),
            (
                Builtin::Min
                | Builtin::Max
                | Builtin::Clamp
                | Builtin::Abs
                | Builtin::Sign
                | Builtin::Sqrt
                | Builtin::Sin
                | Builtin::Cos
                | Builtin::Tan
                | Builtin::Asin
                | Builtin::Acos
                | Builtin::Atan
                | Builtin::Atan2
                | Builtin::Exp
                | Builtin::Ln
                | Builtin::Floor
                | Builtin::Round
                | Builtin::Hypot
                | Builtin::WrapAngle
                | Builtin::Ramp,
                _,
            ) => {
                let name = f(match b {
                    Builtin::Min => "min",
                    Builtin::Max => "max",
                    Builtin::Clamp => "clamp",
                    Builtin::Abs => "abs",
                    Builtin::Sign => "sign",
                    Builtin::Sqrt => "sqrt",
                    Builtin::Sin => "sin",
                    Builtin::Cos => "cos",
                    Builtin::Tan => "tan",
                    Builtin::Asin => "asin",
                    Builtin::Acos => "acos",
                    Builtin::Atan => "atan",
                    Builtin::Atan2 => "atan2",
                    Builtin::Exp => "exp",
                    Builtin::Ln => "ln",
                    Builtin::Floor => "floor",
                    Builtin::Round => "round",
                    Builtin::Hypot => "hypot",
                    Builtin::WrapAngle => "wrap_angle",
                    _ => "ramp",
                });
                quote!(#rt::#name(#(#a),*))
            }
            (Builtin::Norm, [v]) if ty0 == Ty::Vec2 => quote!(#rt::norm2(#v)),
            (Builtin::Norm, [v]) => quote!(#rt::norm3(#v)),
            (Builtin::Dot, [x, y]) if ty0 == Ty::Vec2 => quote!(#rt::dot2(#x, #y)),
            (Builtin::Dot, [x, y]) => quote!(#rt::dot3(#x, #y)),
            (Builtin::Lerp, [x, y, t]) => match ty0 {
                Ty::Vec2 => quote!(#rt::lerp2(#x, #y, #t)),
                Ty::Vec3 => quote!(#rt::lerp3(#x, #y, #t)),
                _ => quote!(#rt::lerp(#x, #y, #t)),
            },
            (Builtin::Rotate, [v, t]) => quote!(#rt::rotate(#v, #t)),
            (Builtin::Angle, [v]) => quote!(#rt::angle(#v)),
            (Builtin::Vec2, [x, y]) => quote!(::nbh_runtime::Vec2::new(#x, #y)),
            (Builtin::Vec3, [x, y, z]) => quote!(::nbh_runtime::Vec3::new(#x, #y, #z)),
            (Builtin::Pose2, [x, y, t]) => quote!(::nbh_runtime::Pose2::new(#x, #y, #t)),
            (Builtin::Pose2FromPosition, [p, t]) => quote!(#rt::pose2_from(#p, #t)),
            (Builtin::ToReal, [x]) => x.clone(),
            _ => return Err(format!("built-in {b:?} with {} arguments", a.len())),
        })
    }
}
