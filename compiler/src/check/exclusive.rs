//! Behaviors that cannot act at the same step because their activations exclude each other:
//! `activation = game == Game::Playing;` and `activation = if game == Game::Set { 1 } else { 0 };`
//! are never both above 0. The warnings about shared actuators (`writers.rs`) use this so that
//! they do not report writers that only look unrelated.
//!
//! A [`Guard`] is what must hold while an activation is above 0, as the allowed values of some
//! `bool` and enum sensors of the layer. It is derived from the typed activation: comparisons of a
//! sensor with an enum variant or a `bool` literal, `bool` sensors, `!`, `&&`, `||`, `if` with
//! constant branches, `min`, `max` and int-to-real widening; a derived `bool` sensor is replaced by
//! its definition (up to [`INLINE_DEPTH`] levels). Anything else allows every value, so two
//! guards exclude each other only when their activations really are never both above 0.
//!
//! Guarantees: linear in the size of the expressions (each inlining is bounded), no allocation
//! beyond one map per guard.

use std::collections::BTreeMap;

use crate::check::Env;
use crate::check::consts;
use crate::hir::*;
use crate::parse::ast::{BinaryOp, UnaryOp};

/// How many derived sensors deep a guard looks through.
pub const INLINE_DEPTH: u32 = 4;

/// The values each constrained sensor may have, as a bit set over its values (`bool`: bit 0 false,
/// bit 1 true; an enum: bit `i` its variant `i`, for enums of at most 64 variants). `None` means
/// impossible: the activation is never above 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Guard(Option<BTreeMap<SensorId, u64>>);

impl Guard {
    pub fn any() -> Self {
        Guard(Some(BTreeMap::new()))
    }

    fn never() -> Self {
        Guard(None)
    }

    fn only(sensor: SensorId, mask: u64) -> Self {
        if mask == 0 { Self::never() } else { Guard(Some(BTreeMap::from([(sensor, mask)]))) }
    }

    /// Both hold.
    fn and(self, other: Guard) -> Guard {
        let (Some(mut a), Some(b)) = (self.0, other.0) else { return Self::never() };
        for (s, m) in b {
            let both = a.get(&s).map_or(m, |x| x & m);
            if both == 0 {
                return Self::never();
            }
            a.insert(s, both);
        }
        Guard(Some(a))
    }

    /// One of the two holds: only sensors constrained by both stay constrained.
    fn or(self, other: Guard) -> Guard {
        match (self.0, other.0) {
            (None, g) | (g, None) => Guard(g),
            (Some(a), Some(b)) => Guard(Some(a.into_iter().filter_map(|(s, m)| Some((s, m | b.get(&s)?))).collect())),
        }
    }

    /// Whether the two can never hold at once.
    pub fn excludes(&self, other: &Guard) -> bool {
        self.clone().and(other.clone()).0.is_none()
    }
}

/// What the guards of one layer need: its sensors and the value count of their types.
pub struct Guards<'a> {
    pub env: &'a Env<'a>,
    pub sensors: &'a [SensorDef],
}

impl Guards<'_> {
    /// An upper bound of the desired activation `activation` (before clamping to [0, 1]): the
    /// largest constant an `if`, `min` or `max` of constants can give, else +∞.
    pub fn most(&self, activation: &TExpr) -> f64 {
        if let Some(v) = consts::eval_real(activation, self.env) {
            return v;
        }
        match &activation.kind {
            TExprKind::ToReal(inner) => self.most(inner),
            TExprKind::If(branches, otherwise) => {
                branches.iter().map(|(_, v)| self.most(v)).fold(self.most(otherwise), f64::max)
            }
            TExprKind::Builtin(Builtin::Min, args) if args.len() == 2 => self.most(&args[0]).min(self.most(&args[1])),
            TExprKind::Builtin(Builtin::Max, args) if args.len() == 2 => self.most(&args[0]).max(self.most(&args[1])),
            TExprKind::Builtin(Builtin::Ramp, _) => 1.0,
            _ => f64::INFINITY,
        }
    }

    /// What holds while `activation` is above 0.
    pub fn positive(&self, activation: &TExpr) -> Guard {
        self.above_zero(activation, INLINE_DEPTH)
    }

    fn above_zero(&self, e: &TExpr, depth: u32) -> Guard {
        if let Some(v) = consts::eval_real(e, self.env) {
            return if v > 0.0 { Guard::any() } else { Guard::never() };
        }
        match &e.kind {
            TExprKind::ToReal(inner) => self.above_zero(inner, depth),
            TExprKind::If(branches, otherwise) => {
                // Some branch is taken with a value above 0.
                let mut result = self.above_zero(otherwise, depth);
                for (c, v) in branches {
                    result = result.or(self.holds(c, depth).and(self.above_zero(v, depth)));
                }
                result
            }
            TExprKind::Builtin(Builtin::Min, args) if args.len() == 2 => {
                self.above_zero(&args[0], depth).and(self.above_zero(&args[1], depth))
            }
            TExprKind::Builtin(Builtin::Max, args) if args.len() == 2 => {
                self.above_zero(&args[0], depth).or(self.above_zero(&args[1], depth))
            }
            _ => Guard::any(),
        }
    }

    /// What holds while the `bool` expression `e` is true.
    fn holds(&self, e: &TExpr, depth: u32) -> Guard {
        match &e.kind {
            TExprKind::Bool(true) => Guard::any(),
            TExprKind::Bool(false) => Guard::never(),
            TExprKind::Sensor(s) => self.sensor_is(*s, true, depth),
            TExprKind::Unary(UnaryOp::Not, inner) => match &inner.kind {
                TExprKind::Sensor(s) => self.sensor_is(*s, false, depth),
                TExprKind::Bool(b) => {
                    if *b {
                        Guard::never()
                    } else {
                        Guard::any()
                    }
                }
                _ => Guard::any(),
            },
            TExprKind::Binary(BinaryOp::And, a, b) => self.holds(a, depth).and(self.holds(b, depth)),
            TExprKind::Binary(BinaryOp::Or, a, b) => self.holds(a, depth).or(self.holds(b, depth)),
            TExprKind::Binary(op @ (BinaryOp::Eq | BinaryOp::Ne), a, b) => {
                let (sensor, value) = match (&a.kind, &b.kind) {
                    (TExprKind::Sensor(s), v) | (v, TExprKind::Sensor(s)) => (*s, v),
                    _ => return Guard::any(),
                };
                let Some((bit, all)) = self.value_bit(sensor, value) else { return Guard::any() };
                let mask = if *op == BinaryOp::Eq { bit } else { all & !bit };
                Guard::only(sensor, mask)
            }
            _ => Guard::any(),
        }
    }

    /// `sensor == value` for a `bool` sensor, looking through its definition.
    fn sensor_is(&self, s: SensorId, value: bool, depth: u32) -> Guard {
        let Some(def) = self.sensors.get(s.index()) else { return Guard::any() };
        if def.ty != Ty::Bool {
            return Guard::any();
        }
        let here = Guard::only(s, if value { 0b10 } else { 0b01 });
        match &def.kind {
            // Only a true sensor says what its definition implies (`!x` is not pushed inside).
            SensorKind::Derived { value: definition } if value && depth > 0 => {
                here.and(self.holds(definition, depth - 1))
            }
            _ => here,
        }
    }

    /// The bit of a literal `value` among the values of `sensor`'s type, and all its bits.
    fn value_bit(&self, sensor: SensorId, value: &TExprKind) -> Option<(u64, u64)> {
        let ty = self.sensors.get(sensor.index())?.ty;
        match (ty, value) {
            (Ty::Bool, TExprKind::Bool(b)) => Some((if *b { 0b10 } else { 0b01 }, 0b11)),
            (Ty::Enum(id), TExprKind::Variant(e, v)) if Ty::Enum(*e) == ty => {
                let n = self.env.hir.enums.get(id.index())?.variants.len();
                (n <= 64 && (*v as usize) < n).then(|| (1u64 << v, if n == 64 { u64::MAX } else { (1u64 << n) - 1 }))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(i: u32) -> SensorId {
        SensorId(i)
    }

    #[test]
    fn and_intersects_or_keeps_what_both_constrain() {
        let a = Guard::only(s(0), 0b011).and(Guard::only(s(1), 0b10));
        let b = Guard::only(s(0), 0b110);
        assert_eq!(a.clone().and(b.clone()), Guard(Some(BTreeMap::from([(s(0), 0b010), (s(1), 0b10)]))));
        assert_eq!(a.clone().or(b.clone()), Guard(Some(BTreeMap::from([(s(0), 0b111)]))));
        assert!(Guard::only(s(0), 0b001).excludes(&Guard::only(s(0), 0b110)));
        assert!(!Guard::only(s(0), 0b001).excludes(&Guard::only(s(1), 0b001)));
        assert!(!Guard::any().excludes(&Guard::any()));
        assert!(Guard::never().excludes(&Guard::any()));
        assert_eq!(Guard::never().or(b.clone()), b);
    }
}
