//! Expressions → instructions: every `TExpr` of `hir.rs` the way `codegen/expr.rs` writes it,
//! and the native call sites (`extern fn`, component methods).
//!
//! Guarantees: sub-expressions are evaluated in the generated Rust's order (left to right, `&&`
//! and `||` short-circuit, `if` evaluates one branch, except around a call that changes state,
//! see `TExpr::changes_state`); a value the frame already holds (a sensor, a
//! field of one, a constant, a local) is read where it is, never copied; temporaries are
//! released as soon as their consumer is emitted.

use nbh_compiler::hir::*;
use nbh_compiler::parse::ast::{BinaryOp, UnaryOp};
use nbh_runtime::builtins as rt;

use super::{AccKind, Block, Compiler, Marshal, NativeSite, NativeTarget, Ring};
use crate::code::{Cmp, Op, Real3, Slot};
use crate::layout::codegen_real;
use crate::natives;
use crate::reflect::{Shape, Word, known_type};

/// Checks that a native is called with as many arguments as it takes.
pub(super) fn check_arity(what: &str, declared: usize, native: usize) -> Result<(), String> {
    if declared == native {
        Ok(())
    } else {
        Err(format!("{what} is declared with {declared} parameters, but the native takes {native}"))
    }
}

/// The accumulator of `op` over samples of `ty` (`width` words), as `codegen/layer.rs` picks it.
pub(super) fn acc_kind(op: AggregateOp, ty: Ty, width: u32) -> Option<AccKind> {
    use AccKind::*;
    Some(match (op, ty) {
        (AggregateOp::Mean, Ty::Real) => MeanReal,
        (AggregateOp::Mean, Ty::Int) => MeanInt,
        (AggregateOp::Mean, Ty::Vec2) => MeanVec2,
        (AggregateOp::Mean, Ty::Vec3) => MeanVec3,
        (AggregateOp::Sum, Ty::Real) => SumReal,
        (AggregateOp::Sum, Ty::Int) => SumInt,
        (AggregateOp::Sum, Ty::Vec2) => SumVec2,
        (AggregateOp::Sum, Ty::Vec3) => SumVec3,
        (AggregateOp::Min, Ty::Real) => MinReal,
        (AggregateOp::Min, Ty::Int) => MinInt,
        (AggregateOp::Max, Ty::Real) => MaxReal,
        (AggregateOp::Max, Ty::Int) => MaxInt,
        (AggregateOp::Any, Ty::Bool) => Any,
        (AggregateOp::All, Ty::Bool) => All,
        (AggregateOp::First, _) => First(width),
        (AggregateOp::Last, _) => Last(width),
        _ => return None,
    })
}

/// The canonical words of the default of a Rust type of shape `shape`.
fn shape_defaults(shape: &Shape) -> Vec<Word> {
    match shape {
        Shape::Enum { rust, .. } | Shape::Struct { rust, .. } => {
            known_type(rust).map_or_else(|| vec![0; shape.width()], |k| (k.default)())
        }
        _ => vec![0; shape.width()],
    }
}

impl Compiler<'_> {
    /// The slot holding `e`'s value: an existing slot when `e` reads a value the frame holds (a
    /// sensor, a field of one, a constant, a local), else a temporary it is computed into.
    pub(super) fn value(&mut self, e: &TExpr) -> Result<Slot, String> {
        Ok(match &e.kind {
            TExprKind::Int(v) => self.constant(vec![*v as u64]),
            TExprKind::Real(v) => self.real(codegen_real(*v)),
            TExprKind::Bool(b) => self.constant(vec![u64::from(*b)]),
            TExprKind::Variant(_, i) => self.constant(vec![u64::from(*i)]),
            TExprKind::Param(i) => self.params.get(*i as usize).ok_or("a parameter index out of range")?.0,
            TExprKind::Const(c) => {
                let value = self
                    .hir
                    .const_values
                    .get(c.index())
                    .and_then(Option::as_ref)
                    .ok_or("a constant without a value reached the interpreter")?;
                let mut words = Vec::new();
                self.layout.encode(value, self.hir.consts[c.index()].ty, &mut words);
                self.constant(words)
            }
            TExprKind::Sensor(id) => self.sensors[id.index()],
            TExprKind::Activation(b) => self.alpha[b.index()],
            TExprKind::Local(id) => self.locals[id.index()],
            TExprKind::Stateful(id, _) if self.aggregate_values[id.index()].is_some() => {
                self.aggregate_values[id.index()].unwrap_or_default()
            }
            TExprKind::Field(base, i) => {
                let b = self.value(base)?;
                b + self.component_offset(base.ty, *i)
            }
            TExprKind::Position(base) => self.value(base)?,
            TExprKind::ToReal(inner) => match inner.kind {
                TExprKind::Int(v) => self.real(codegen_real(v as f64)),
                _ => self.computed(e)?,
            },
            _ => self.computed(e)?,
        })
    }

    fn computed(&mut self, e: &TExpr) -> Result<Slot, String> {
        let dst = self.temp(self.width(e.ty));
        self.into(e, dst)?;
        Ok(dst)
    }

    /// The offset of field or component `i` in a value of type `ty`.
    fn component_offset(&self, ty: Ty, i: u32) -> Slot {
        match ty {
            Ty::Struct(id) => self.layout.field_offset(id, i) as Slot,
            _ => i.min(2),
        }
    }

    /// Computes `e` into the `width(e.ty)` words at `dst`. Nothing `e` reads is at `dst`: a
    /// sensor's value never reads the sensor, a `let` never its own local.
    pub(super) fn into(&mut self, e: &TExpr, dst: Slot) -> Result<(), String> {
        let mark = self.temps;
        let w = self.width(e.ty);
        match &e.kind {
            TExprKind::Int(_)
            | TExprKind::Real(_)
            | TExprKind::Bool(_)
            | TExprKind::Variant(..)
            | TExprKind::Param(_)
            | TExprKind::Const(_)
            | TExprKind::Sensor(_)
            | TExprKind::Activation(_)
            | TExprKind::Local(_)
            | TExprKind::Field(..)
            | TExprKind::Position(_) => {
                let src = self.value(e)?;
                self.copy(dst, src, w);
            }
            TExprKind::Stateful(id, args) => match &self.layer.states[id.index()] {
                StateSlot::Aggregate { .. } => {
                    let src = self.value(e)?;
                    self.copy(dst, src, w);
                }
                StateSlot::Since => {
                    let cond = self.value(&args[0])?;
                    self.emit(Op::Since { dst, state: self.state_index[id.index()], cond });
                }
                StateSlot::Hysteresis => {
                    let (x, lo, hi) = (self.value(&args[0])?, self.value(&args[1])?, self.value(&args[2])?);
                    self.emit(Op::Hysteresis { dst, state: self.state_index[id.index()], x, lo, hi });
                }
            },
            TExprKind::PrevSensor(id, k) => {
                let ring = self.sensor_rings[id.index()].ok_or("`prev` of a sensor without history")?;
                self.prev(dst, ring, *k)?;
            }
            TExprKind::PrevActuator(id, k) => {
                let ring = self.actuator_rings[id.index()].ok_or("`prev` of an actuator without history")?;
                self.prev(dst, ring, *k)?;
            }
            TExprKind::ActiveTime(b) => self.emit(Op::ActiveTime { dst, timer: b.0 }),
            TExprKind::ToReal(inner) => match inner.kind {
                TExprKind::Int(_) => {
                    let src = self.value(e)?;
                    self.copy(dst, src, w);
                }
                _ => {
                    let a = self.value(inner)?;
                    self.emit(Op::IntToReal { dst, a });
                }
            },
            TExprKind::Unary(op, inner) => {
                let a = self.value(inner)?;
                self.emit(match (op, inner.ty) {
                    (UnaryOp::Neg, Ty::Int) => Op::NegI { dst, a },
                    (UnaryOp::Neg, Ty::Vec2 | Ty::Vec3) => Op::NegV { dst, a, n: w },
                    (UnaryOp::Neg, _) => Op::NegR { dst, a },
                    (UnaryOp::Not, _) => Op::Not { dst, a },
                });
            }
            TExprKind::Binary(op, l, r) => self.binary(*op, l, r, dst)?,
            TExprKind::Builtin(b, args) => self.builtin(*b, args, dst)?,
            TExprKind::Call(f, args) => self.call_function(*f, args, dst)?,
            TExprKind::Method { component, method, args } => self.call_method(*component, *method, args, dst)?,
            TExprKind::Vector(items) => {
                for (i, item) in items.iter().enumerate() {
                    self.into(item, dst + i as Slot)?;
                }
            }
            TExprKind::Struct(id, fields) => {
                for (i, f) in fields.iter().enumerate() {
                    let offset = self.layout.field_offset(*id, i as u32) as Slot;
                    self.into(f, dst + offset)?;
                }
            }
            TExprKind::If(branches, otherwise) if TExpr::eager_if(branches, otherwise, &self.layer.states) => {
                // A branch (or a later condition) changes state: every condition and branch in
                // source order, then the pick (codegen's eager `if`).
                let mut picks = Vec::new();
                for (c, v) in branches {
                    picks.push((self.value(c)?, self.value(v)?));
                }
                let otherwise = self.value(otherwise)?;
                let mut ends = Vec::new();
                for (cond, value) in picks {
                    let skip = self.here();
                    self.emit(Op::JumpIfFalse { cond, to: 0 });
                    self.copy(dst, value, w);
                    ends.push(self.here());
                    self.emit(Op::Jump { to: 0 });
                    self.patch(skip);
                }
                self.copy(dst, otherwise, w);
                for end in ends {
                    self.patch(end);
                }
            }
            TExprKind::If(branches, otherwise) => {
                let mut ends = Vec::new();
                for (c, v) in branches {
                    let cond = self.value(c)?;
                    let skip = self.here();
                    self.emit(Op::JumpIfFalse { cond, to: 0 });
                    self.temps = mark;
                    self.into(v, dst)?;
                    ends.push(self.here());
                    self.emit(Op::Jump { to: 0 });
                    self.patch(skip);
                }
                self.into(otherwise, dst)?;
                for end in ends {
                    self.patch(end);
                }
            }
            TExprKind::Block(lets, value) => {
                for (id, v) in lets {
                    let slot = self.locals[id.index()];
                    self.into(v, slot)?;
                }
                self.into(value, dst)?;
            }
            TExprKind::Error => return Err("an expression with an error reached the interpreter".into()),
        }
        self.temps = mark;
        Ok(())
    }

    fn prev(&mut self, dst: Slot, ring: Ring, k: u32) -> Result<(), String> {
        let k = u16::try_from(k).ok().filter(|k| (1..=ring.depth).contains(k)).ok_or("`prev` beyond its history")?;
        self.emit(Op::Prev { dst, ring: ring.slot, width: ring.width, depth: ring.depth, k });
        Ok(())
    }

    fn binary(&mut self, op: BinaryOp, l: &TExpr, r: &TExpr, dst: Slot) -> Result<(), String> {
        match op {
            BinaryOp::And | BinaryOp::Or => {
                // `l && r` evaluates `r` only when `l` holds (`||` when it does not), unless `r`
                // changes state: then it is evaluated first and picked the same way (codegen's
                // `&` and `|`, see `TExpr::changes_state`).
                self.into(l, dst)?;
                let eager = if r.changes_state(&self.layer.states) { Some(self.value(r)?) } else { None };
                let skip = self.here();
                self.emit(if op == BinaryOp::And {
                    Op::JumpIfFalse { cond: dst, to: 0 }
                } else {
                    Op::JumpIfTrue { cond: dst, to: 0 }
                });
                match eager {
                    Some(value) => self.copy(dst, value, 1),
                    None => self.into(r, dst)?,
                }
                self.patch(skip);
                return Ok(());
            }
            _ => {}
        }
        let (a, b) = (self.value(l)?, self.value(r)?);
        let ints = l.ty == Ty::Int && r.ty == Ty::Int;
        let n = |t: Ty| match t {
            Ty::Vec2 => 2,
            Ty::Vec3 => 3,
            _ => 0,
        };
        let (nl, nr) = (n(l.ty), n(r.ty));
        let cmp = |c| if l.ty == Ty::Real { Op::CmpR { dst, a, b, cmp: c } } else { Op::CmpI { dst, a, b, cmp: c } };
        let op = match op {
            BinaryOp::Add if ints => Op::AddI { dst, a, b },
            BinaryOp::Sub if ints => Op::SubI { dst, a, b },
            BinaryOp::Mul if ints => Op::MulI { dst, a, b },
            BinaryOp::Div if ints => Op::DivI { dst, a, b },
            BinaryOp::Rem if ints => Op::RemI { dst, a, b },
            BinaryOp::Add if nl > 0 => Op::AddV { dst, a, b, n: nl },
            BinaryOp::Sub if nl > 0 => Op::SubV { dst, a, b, n: nl },
            BinaryOp::Mul if nl > 0 => Op::MulVR { dst, v: a, s: b, n: nl },
            BinaryOp::Mul if nr > 0 => Op::MulRV { dst, s: a, v: b, n: nr },
            BinaryOp::Div if nl > 0 => Op::DivVR { dst, v: a, s: b, n: nl },
            BinaryOp::Add => Op::AddR { dst, a, b },
            BinaryOp::Sub => Op::SubR { dst, a, b },
            BinaryOp::Mul => Op::MulR { dst, a, b },
            BinaryOp::Div => Op::DivR { dst, a, b },
            BinaryOp::Rem => Op::RemR { dst, a, b },
            BinaryOp::Eq => cmp(Cmp::Eq),
            BinaryOp::Ne => cmp(Cmp::Ne),
            BinaryOp::Lt => cmp(Cmp::Lt),
            BinaryOp::Le => cmp(Cmp::Le),
            BinaryOp::Gt => cmp(Cmp::Gt),
            BinaryOp::Ge => cmp(Cmp::Ge),
            BinaryOp::And | BinaryOp::Or => return Err("`&&` and `||` are compiled above".into()),
        };
        self.emit(op);
        Ok(())
    }

    fn builtin(&mut self, b: Builtin, args: &[TExpr], dst: Slot) -> Result<(), String> {
        let ty0 = args.first().map_or(Ty::Error, |a| a.ty);
        let ints = args.iter().all(|a| a.ty == Ty::Int);
        match b {
            // Constructors: each argument straight into its component.
            Builtin::Vec2 | Builtin::Vec3 | Builtin::Pose2 | Builtin::Pose2FromPosition => {
                let mut at = 0;
                for a in args {
                    self.into(a, dst + at)?;
                    at += self.width(a.ty);
                }
                return Ok(());
            }
            Builtin::ToReal => {
                let a = args.first().ok_or("`real` without an argument")?;
                return self.into(a, dst);
            }
            _ => {}
        }
        let s: Vec<Slot> = args.iter().map(|a| self.value(a)).collect::<Result<_, _>>()?;
        let bad = || format!("built-in {b:?} with {} arguments", args.len());
        let real1 = |f: fn(f64) -> f64| s.first().map(|&a| Op::Real1 { dst, a, f });
        let real2 = |f: fn(f64, f64) -> f64| match s.as_slice() {
            [a, b] => Some(Op::Real2 { dst, a: *a, b: *b, f }),
            _ => None,
        };
        let three = |f: Real3| match s.as_slice() {
            [a, b, c] => Some(Op::Real3 { dst, a: *a, b: *b, c: *c, f }),
            _ => None,
        };
        let op = match (b, s.as_slice()) {
            (Builtin::Min, [a, b]) if ints => Some(Op::Int2 { dst, a: *a, b: *b, f: rt::int_min }),
            (Builtin::Max, [a, b]) if ints => Some(Op::Int2 { dst, a: *a, b: *b, f: rt::int_max }),
            (Builtin::Clamp, [a, b, c]) if ints => Some(Op::IntClamp { dst, a: *a, b: *b, c: *c }),
            (Builtin::Abs, [a]) if ty0 == Ty::Int => Some(Op::Int1 { dst, a: *a, f: rt::int_abs }),
            (Builtin::Sign, [a]) if ty0 == Ty::Int => Some(Op::Int1 { dst, a: *a, f: rt::int_sign }),
            (Builtin::Min, _) => real2(rt::min),
            (Builtin::Max, _) => real2(rt::max),
            (Builtin::Clamp, _) => three(Real3::Clamp),
            (Builtin::Abs, _) => real1(rt::abs),
            (Builtin::Sign, _) => real1(rt::sign),
            (Builtin::Sqrt, _) => real1(rt::sqrt),
            (Builtin::Sin, _) => real1(rt::sin),
            (Builtin::Cos, _) => real1(rt::cos),
            (Builtin::Tan, _) => real1(rt::tan),
            (Builtin::Asin, _) => real1(rt::asin),
            (Builtin::Acos, _) => real1(rt::acos),
            (Builtin::Atan, _) => real1(rt::atan),
            (Builtin::Atan2, _) => real2(rt::atan2),
            (Builtin::Exp, _) => real1(rt::exp),
            (Builtin::Ln, _) => real1(rt::ln),
            (Builtin::Floor, _) => real1(rt::floor),
            (Builtin::Round, _) => real1(rt::round),
            (Builtin::Hypot, _) => real2(rt::hypot),
            (Builtin::WrapAngle, _) => real1(rt::wrap_angle),
            (Builtin::Ramp, _) => three(Real3::Ramp),
            (Builtin::Norm, [a]) if ty0 == Ty::Vec2 => Some(Op::Norm2 { dst, a: *a }),
            (Builtin::Norm, [a]) => Some(Op::Norm3 { dst, a: *a }),
            (Builtin::Dot, [a, b]) if ty0 == Ty::Vec2 => Some(Op::Dot2 { dst, a: *a, b: *b }),
            (Builtin::Dot, [a, b]) => Some(Op::Dot3 { dst, a: *a, b: *b }),
            (Builtin::Lerp, [a, b, t]) => Some(match ty0 {
                Ty::Vec2 => Op::Lerp2 { dst, a: *a, b: *b, t: *t },
                Ty::Vec3 => Op::Lerp3 { dst, a: *a, b: *b, t: *t },
                _ => Op::Real3 { dst, a: *a, b: *b, c: *t, f: Real3::Lerp },
            }),
            (Builtin::Rotate, [v, angle]) => Some(Op::Rotate { dst, v: *v, angle: *angle }),
            (Builtin::Angle, [v]) => Some(Op::Angle { dst, v: *v }),
            _ => None,
        };
        self.emit(op.ok_or_else(bad)?);
        Ok(())
    }

    /// How the value of `.nbh` type `ty` at `slot` maps onto a Rust value of shape `shape` at
    /// canonical offset `canon`.
    pub(super) fn marshal(&self, ty: Ty, shape: &Shape, slot: Slot, canon: u32, what: &str) -> Result<Marshal, String> {
        let map = self.layout.project(ty, shape).map_err(|e| format!("{what}: {e}"))?;
        Ok(Marshal { slot, canon, canon_width: shape.width() as u32, map, defaults: shape_defaults(shape) })
    }

    fn site(
        &mut self,
        target: NativeTarget,
        what: &str,
        declared: (&[Ty], Ty),
        shapes: (Vec<Shape>, Shape),
        args: &[TExpr],
        dst: Slot,
    ) -> Result<(), String> {
        let (params, ret) = declared;
        check_arity(what, params.len(), shapes.0.len())?;
        // Arguments are evaluated left to right, as Rust evaluates call arguments.
        let slots: Vec<Slot> = args.iter().map(|a| self.value(a)).collect::<Result<_, _>>()?;
        let mut marshalled = Vec::new();
        let mut canon = 0;
        for (i, (slot, shape)) in slots.iter().zip(&shapes.0).enumerate() {
            let m = self.marshal(params[i], shape, *slot, canon, &format!("argument {} of {what}", i + 1))?;
            canon += m.canon_width;
            marshalled.push(m);
        }
        let ret = self.marshal(ret, &shapes.1, dst, 0, &format!("the result of {what}"))?;
        let site = self.sites.len() as u32;
        self.sites.push(NativeSite { target, args: marshalled, canon_args: canon as usize, ret });
        self.emit(Op::Native { site });
        Ok(())
    }

    fn call_function(&mut self, f: FnId, args: &[TExpr], dst: Slot) -> Result<(), String> {
        let def = &self.hir.functions[f.index()];
        let native = natives::function(&def.rust_path).ok_or_else(|| {
            let known: Vec<&str> = natives::FUNCTIONS.iter().map(|n| n.path).collect();
            format!(
                "`extern fn {}` = \"{}\": the interpreter has no such native function (it knows {})",
                def.name,
                def.rust_path,
                known.join(", ")
            )
        })?;
        let params: Vec<Ty> = def.params.iter().map(|(_, t)| *t).collect();
        let what = format!("`extern fn {}`", def.name);
        self.site(
            NativeTarget::Function(native),
            &what,
            (&params, def.ret),
            ((native.params)(), (native.ret)()),
            args,
            dst,
        )
    }

    fn call_method(&mut self, component: u32, method: u32, args: &[TExpr], dst: Slot) -> Result<(), String> {
        if self.block == Block::Init {
            return Err("a component method in an initial value".into());
        }
        let inst = &self.layer.components[component as usize];
        let def = &self.hir.components[inst.component.index()];
        let m = &def.methods[method as usize];
        let native = natives::component(&def.rust_path)
            .ok_or_else(|| format!("`extern component {}`: no native `{}`", def.name, def.rust_path))?;
        let index = native
            .methods
            .iter()
            .position(|n| n.name == m.name)
            .ok_or_else(|| format!("the native component `{}` has no method `{}`", def.rust_path, m.name))?;
        let nm = &native.methods[index];
        let params: Vec<Ty> = m.params.iter().map(|(_, t)| *t).collect();
        let what = format!("`{}.{}` (`extern component {}`)", inst.name, m.name, def.name);
        let target = NativeTarget::Method { component, method: index as u32 };
        self.site(target, &what, (&params, m.ret), ((nm.params)(), (nm.ret)()), args, dst)
    }
}
