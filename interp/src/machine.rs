//! Running compiled layers: the instruction loop over one frame, and the state of a layer
//! instance that is not words (timers, hystereses, aggregate accumulators, native components,
//! discrete arbiters, the fault counter).
//!
//! Guarantees: each instruction calls the very runtime function generated code calls
//! (`nbh_runtime::{arbitration, builtins, guard, timers, aggregate}`) on the same values, so the
//! words after a step are the bits of the generated struct's fields; no allocation, no panic on
//! a frame the compiler checked (every slot is inside it, every jump inside its code).

use nbh_runtime::aggregate::{All, Any, First, Last, Max, Mean, Min, Sum};
use nbh_runtime::arbitration::{Blend, Discrete, clamp_activation, inhibit, stronger};
use nbh_runtime::builtins as rt;
use nbh_runtime::guard::{FaultCounter, guard_finite};
use nbh_runtime::timers::{ActiveTimer, Hysteresis, SinceTimer};
use nbh_runtime::{Vec2, Vec3};

use crate::code::{Cmp, Op, Real3};
use crate::compile::{AccKind, LayerCode, Marshal, NativeTarget};
use crate::natives::Component;
use crate::reflect::{Reflect, Word};

/// An aggregate's accumulator: the runtime's, for the sample type.
pub enum Accumulator {
    MeanReal(Mean<f64>),
    MeanInt(Mean<i64>),
    MeanVec2(Mean<Vec2>),
    MeanVec3(Mean<Vec3>),
    SumReal(Sum<f64>),
    SumInt(Sum<i64>),
    SumVec2(Sum<Vec2>),
    SumVec3(Sum<Vec3>),
    MinReal(Min<f64>),
    MinInt(Min<i64>),
    MaxReal(Max<f64>),
    MaxInt(Max<i64>),
    Any(Any),
    All(All),
    /// `first`/`last` of any type: the runtime's over one word, and the same fold over words.
    FirstWord(First<Word>),
    LastWord(Last<Word>),
    Words {
        first: bool,
        held: Box<[Word]>,
        acc: Box<[Word]>,
        has: bool,
    },
}

impl Accumulator {
    /// A fresh accumulator whose result before the first sample is `init`.
    pub fn new(kind: AccKind, init: &[Word]) -> Accumulator {
        use Accumulator as A;
        match kind {
            AccKind::MeanReal => A::MeanReal(Mean::new(f64::take(init))),
            AccKind::MeanInt => A::MeanInt(Mean::new(f64::take(init))),
            AccKind::MeanVec2 => A::MeanVec2(Mean::new(Vec2::take(init))),
            AccKind::MeanVec3 => A::MeanVec3(Mean::new(Vec3::take(init))),
            AccKind::SumReal => A::SumReal(Sum::new(f64::take(init))),
            AccKind::SumInt => A::SumInt(Sum::new(i64::take(init))),
            AccKind::SumVec2 => A::SumVec2(Sum::new(Vec2::take(init))),
            AccKind::SumVec3 => A::SumVec3(Sum::new(Vec3::take(init))),
            AccKind::MinReal => A::MinReal(Min::new(f64::take(init))),
            AccKind::MinInt => A::MinInt(Min::new(i64::take(init))),
            AccKind::MaxReal => A::MaxReal(Max::new(f64::take(init))),
            AccKind::MaxInt => A::MaxInt(Max::new(i64::take(init))),
            AccKind::Any => A::Any(Any::new(bool::take(init))),
            AccKind::All => A::All(All::new(bool::take(init))),
            AccKind::First(1) => A::FirstWord(First::new(init[0])),
            AccKind::Last(1) => A::LastWord(Last::new(init[0])),
            AccKind::First(_) | AccKind::Last(_) => {
                A::Words { first: matches!(kind, AccKind::First(_)), held: init.into(), acc: init.into(), has: false }
            }
        }
    }

    /// Adds one sample of the layer below.
    #[inline]
    pub fn push(&mut self, v: &[Word]) {
        use Accumulator as A;
        match self {
            A::MeanReal(a) => a.push(f64::take(v)),
            A::MeanInt(a) => a.push(i64::take(v)),
            A::MeanVec2(a) => a.push(Vec2::take(v)),
            A::MeanVec3(a) => a.push(Vec3::take(v)),
            A::SumReal(a) => a.push(f64::take(v)),
            A::SumInt(a) => a.push(i64::take(v)),
            A::SumVec2(a) => a.push(Vec2::take(v)),
            A::SumVec3(a) => a.push(Vec3::take(v)),
            A::MinReal(a) => a.push(f64::take(v)),
            A::MinInt(a) => a.push(i64::take(v)),
            A::MaxReal(a) => a.push(f64::take(v)),
            A::MaxInt(a) => a.push(i64::take(v)),
            A::Any(a) => a.push(bool::take(v)),
            A::All(a) => a.push(bool::take(v)),
            A::FirstWord(a) => a.push(v[0]),
            A::LastWord(a) => a.push(v[0]),
            A::Words { first, acc, has, .. } => {
                // `First` keeps the oldest sample since the last take, `Last` the newest.
                if !*has || !*first {
                    acc.copy_from_slice(&v[..acc.len()]);
                }
                *has = true;
            }
        }
    }

    /// The result over the samples since the last take (or the last result); resets.
    #[inline]
    pub fn take(&mut self, out: &mut [Word]) {
        use Accumulator as A;
        match self {
            A::MeanReal(a) => a.take().put(out),
            A::MeanInt(a) => a.take().put(out),
            A::MeanVec2(a) => a.take().put(out),
            A::MeanVec3(a) => a.take().put(out),
            A::SumReal(a) => a.take().put(out),
            A::SumInt(a) => a.take().put(out),
            A::SumVec2(a) => a.take().put(out),
            A::SumVec3(a) => a.take().put(out),
            A::MinReal(a) => a.take().put(out),
            A::MinInt(a) => a.take().put(out),
            A::MaxReal(a) => a.take().put(out),
            A::MaxInt(a) => a.take().put(out),
            A::Any(a) => a.take().put(out),
            A::All(a) => a.take().put(out),
            A::FirstWord(a) => out[0] = a.take(),
            A::LastWord(a) => out[0] = a.take(),
            A::Words { held, acc, has, .. } => {
                if *has {
                    held.copy_from_slice(acc);
                    *has = false;
                }
                out[..held.len()].copy_from_slice(held);
            }
        }
    }
}

/// Everything one layer step works on.
pub struct Ctx<'a> {
    pub words: &'a mut [Word],
    pub timers: &'a mut [ActiveTimer],
    pub since: &'a mut [SinceTimer],
    pub hysteresis: &'a mut [Hysteresis],
    pub aggregates: &'a mut [Accumulator],
    pub components: &'a mut [Box<dyn Component>],
    pub faults: &'a mut FaultCounter,
    /// Arbiters of the discrete actuators: the offered value's slot.
    pub arbiters: &'a mut [Discrete<u32>],
    /// Inhibitor values of one `Inhibit`.
    pub list: &'a mut [f64],
    /// Canonical arguments and results of native calls.
    pub canon_args: &'a mut [Word],
    pub canon_ret: &'a mut [Word],
}

/// Copies a value's words into canonical words (the Rust default where `.nbh` declares less).
#[inline]
pub(crate) fn marshal_in(m: &Marshal, words: &[Word], canon: &mut [Word]) {
    let base = m.canon as usize;
    let out = &mut canon[base..base + m.canon_width as usize];
    if m.map.len() != m.defaults.len() {
        out.copy_from_slice(&m.defaults);
    }
    for &(h, c) in &m.map {
        out[c as usize] = words[m.slot as usize + h as usize];
    }
}

/// Copies the declared words of a canonical result into the frame.
#[inline]
fn marshal_out(m: &Marshal, canon: &[Word], words: &mut [Word]) {
    for &(h, c) in &m.map {
        words[m.slot as usize + h as usize] = canon[c as usize];
    }
}

/// Copies `n` words of `w` from `from` to `to`: a few words by hand (a `memmove` call costs more
/// than the copy), ranges that overlap or longer ones with `copy_within`.
#[inline]
pub(crate) fn move_words(w: &mut [Word], from: usize, to: usize, n: usize) {
    if from == to {
        return;
    }
    if n <= 8 && (to + n <= from || from + n <= to) {
        for k in 0..n {
            w[to + k] = w[from + k];
        }
    } else {
        w.copy_within(from..from + n, to);
    }
}

/// Runs `ops` (one block of `code`) on the frame of `ctx`.
pub fn run(code: &LayerCode, ops: &[Op], dt: f64, ctx: &mut Ctx<'_>) {
    let w = &mut *ctx.words;
    macro_rules! r {
        ($s:expr) => {
            f64::from_bits(w[$s as usize])
        };
    }
    macro_rules! i {
        ($s:expr) => {
            w[$s as usize] as i64
        };
    }
    macro_rules! set_r {
        ($s:expr, $v:expr) => {{
            let v: f64 = $v;
            w[$s as usize] = v.to_bits();
        }};
    }
    macro_rules! set_i {
        ($s:expr, $v:expr) => {{
            let v: i64 = $v;
            w[$s as usize] = v as u64;
        }};
    }
    macro_rules! set_b {
        ($s:expr, $v:expr) => {{
            let v: bool = $v;
            w[$s as usize] = u64::from(v);
        }};
    }
    macro_rules! v2 {
        ($s:expr) => {
            Vec2::new(r!($s), r!($s + 1))
        };
    }
    macro_rules! v3 {
        ($s:expr) => {
            Vec3::new(r!($s), r!($s + 1), r!($s + 2))
        };
    }
    macro_rules! set_v2 {
        ($s:expr, $v:expr) => {{
            let v: Vec2 = $v;
            set_r!($s, v.x);
            set_r!($s + 1, v.y);
        }};
    }
    macro_rules! set_v3 {
        ($s:expr, $v:expr) => {{
            let v: Vec3 = $v;
            set_r!($s, v.x);
            set_r!($s + 1, v.y);
            set_r!($s + 2, v.z);
        }};
    }
    let mut pc = 0;
    while let Some(op) = ops.get(pc) {
        pc += 1;
        match *op {
            Op::Copy { dst, src, n } => move_words(w, src as usize, dst as usize, n as usize),
            Op::Copy1 { dst, src } => w[dst as usize] = w[src as usize],
            Op::AddR { dst, a, b } => set_r!(dst, r!(a) + r!(b)),
            Op::SubR { dst, a, b } => set_r!(dst, r!(a) - r!(b)),
            Op::MulR { dst, a, b } => set_r!(dst, r!(a) * r!(b)),
            Op::DivR { dst, a, b } => set_r!(dst, r!(a) / r!(b)),
            Op::RemR { dst, a, b } => set_r!(dst, r!(a) % r!(b)),
            Op::NegR { dst, a } => set_r!(dst, -r!(a)),
            Op::AddI { dst, a, b } => set_i!(dst, i!(a).wrapping_add(i!(b))),
            Op::SubI { dst, a, b } => set_i!(dst, i!(a).wrapping_sub(i!(b))),
            Op::MulI { dst, a, b } => set_i!(dst, i!(a).wrapping_mul(i!(b))),
            Op::DivI { dst, a, b } => set_i!(dst, rt::int_div(i!(a), i!(b))),
            Op::RemI { dst, a, b } => set_i!(dst, rt::int_rem(i!(a), i!(b))),
            Op::NegI { dst, a } => set_i!(dst, i!(a).wrapping_neg()),
            Op::IntToReal { dst, a } => set_r!(dst, i!(a) as f64),
            Op::Not { dst, a } => set_b!(dst, w[a as usize] == 0),
            Op::AddV { dst, a, b, n } => {
                for k in 0..n {
                    set_r!(dst + k, r!(a + k) + r!(b + k));
                }
            }
            Op::SubV { dst, a, b, n } => {
                for k in 0..n {
                    set_r!(dst + k, r!(a + k) - r!(b + k));
                }
            }
            Op::NegV { dst, a, n } => {
                for k in 0..n {
                    set_r!(dst + k, -r!(a + k));
                }
            }
            Op::MulVR { dst, v, s, n } => {
                let s = r!(s);
                for k in 0..n {
                    set_r!(dst + k, r!(v + k) * s);
                }
            }
            Op::MulRV { dst, s, v, n } => {
                let s = r!(s);
                for k in 0..n {
                    set_r!(dst + k, s * r!(v + k));
                }
            }
            Op::DivVR { dst, v, s, n } => {
                let s = r!(s);
                for k in 0..n {
                    set_r!(dst + k, r!(v + k) / s);
                }
            }
            Op::CmpR { dst, a, b, cmp } => {
                let (x, y) = (r!(a), r!(b));
                set_b!(
                    dst,
                    match cmp {
                        Cmp::Eq => x == y,
                        Cmp::Ne => x != y,
                        Cmp::Lt => x < y,
                        Cmp::Le => x <= y,
                        Cmp::Gt => x > y,
                        Cmp::Ge => x >= y,
                    }
                );
            }
            Op::CmpI { dst, a, b, cmp } => {
                let (x, y) = (i!(a), i!(b));
                set_b!(
                    dst,
                    match cmp {
                        Cmp::Eq => x == y,
                        Cmp::Ne => x != y,
                        Cmp::Lt => x < y,
                        Cmp::Le => x <= y,
                        Cmp::Gt => x > y,
                        Cmp::Ge => x >= y,
                    }
                );
            }
            Op::Jump { to } => pc = to as usize,
            Op::JumpIfFalse { cond, to } => {
                if w[cond as usize] == 0 {
                    pc = to as usize;
                }
            }
            Op::JumpIfTrue { cond, to } => {
                if w[cond as usize] != 0 {
                    pc = to as usize;
                }
            }
            Op::JumpUnlessPositive { a, to } => {
                let positive = r!(a) > 0.0;
                if !positive {
                    pc = to as usize;
                }
            }
            Op::Real1 { dst, a, f } => set_r!(dst, f(r!(a))),
            Op::Real2 { dst, a, b, f } => set_r!(dst, f(r!(a), r!(b))),
            Op::Real3 { dst, a, b, c, f } => set_r!(
                dst,
                match f {
                    Real3::Clamp => rt::clamp(r!(a), r!(b), r!(c)),
                    Real3::Ramp => rt::ramp(r!(a), r!(b), r!(c)),
                    Real3::Lerp => rt::lerp(r!(a), r!(b), r!(c)),
                }
            ),
            Op::Int1 { dst, a, f } => set_i!(dst, f(i!(a))),
            Op::Int2 { dst, a, b, f } => set_i!(dst, f(i!(a), i!(b))),
            Op::IntClamp { dst, a, b, c } => set_i!(dst, rt::int_clamp(i!(a), i!(b), i!(c))),
            Op::Norm2 { dst, a } => set_r!(dst, nbh_runtime::builtins::norm2(v2!(a))),
            Op::Norm3 { dst, a } => set_r!(dst, nbh_runtime::builtins::norm3(v3!(a))),
            Op::Dot2 { dst, a, b } => set_r!(dst, nbh_runtime::builtins::dot2(v2!(a), v2!(b))),
            Op::Dot3 { dst, a, b } => set_r!(dst, nbh_runtime::builtins::dot3(v3!(a), v3!(b))),
            Op::Lerp2 { dst, a, b, t } => set_v2!(dst, nbh_runtime::builtins::lerp2(v2!(a), v2!(b), r!(t))),
            Op::Lerp3 { dst, a, b, t } => set_v3!(dst, nbh_runtime::builtins::lerp3(v3!(a), v3!(b), r!(t))),
            Op::Rotate { dst, v, angle } => set_v2!(dst, nbh_runtime::builtins::rotate(v2!(v), r!(angle))),
            Op::Angle { dst, v } => set_r!(dst, nbh_runtime::builtins::angle(v2!(v))),
            Op::Prev { dst, ring, width, depth, k } => {
                let (width, depth) = (usize::from(width), usize::from(depth));
                let next = w[ring as usize + width * depth] as usize;
                // `PrevRing::get`: the slot `k` pushes back.
                let at = ring as usize + ((next + depth - usize::from(k)) % depth) * width;
                move_words(w, at, dst as usize, width);
            }
            Op::Push { ring, src, width, depth } => {
                let (width, depth) = (usize::from(width), usize::from(depth));
                let head = ring as usize + width * depth;
                let next = w[head] as usize % depth;
                let at = ring as usize + next * width;
                move_words(w, src as usize, at, width);
                w[head] = ((next + 1) % depth) as u64;
            }
            Op::ActiveTime { dst, timer } => set_r!(dst, ctx.timers[timer as usize].seconds(dt)),
            Op::TimerUpdate { timer, alpha } => {
                ctx.timers[timer as usize].update(r!(alpha), dt);
            }
            Op::Since { dst, state, cond } => {
                let c = w[cond as usize] != 0;
                set_r!(dst, ctx.since[state as usize].update(c, dt));
            }
            Op::Hysteresis { dst, state, x, lo, hi } => {
                let (x, lo, hi) = (r!(x), r!(lo), r!(hi));
                set_b!(dst, ctx.hysteresis[state as usize].update(x, lo, hi));
            }
            Op::AggregateTake { dst, state } => {
                ctx.aggregates[state as usize].take(&mut w[dst as usize..]);
            }
            Op::Native { site } => {
                let site = &code.sites[site as usize];
                for m in &site.args {
                    marshal_in(m, w, ctx.canon_args);
                }
                let args = &ctx.canon_args[..site.canon_args];
                let ret = &mut ctx.canon_ret[..site.ret.canon_width as usize];
                match site.target {
                    NativeTarget::Method { component, method } => {
                        ctx.components[component as usize].call(method as usize, args, ret)
                    }
                    NativeTarget::Function(f) => (f.call)(args, ret),
                }
                marshal_out(&site.ret, ret, w);
            }
            Op::ClampActivation { dst, a } => set_r!(dst, clamp_activation(r!(a))),
            Op::Stronger { dst, a, b } => set_r!(dst, stronger(r!(a), r!(b))),
            Op::Inhibit { dst, d, list, n } => {
                let (list, n) = (list as usize, n as usize);
                for (out, &s) in ctx.list[..n].iter_mut().zip(&code.lists[list..list + n]) {
                    *out = r!(s);
                }
                set_r!(dst, inhibit(r!(d), &ctx.list[..n]));
            }
            Op::BlendR { next, prev, tau, alpha, value } => {
                let term = f64::blend_term(r!(prev), r!(tau), r!(alpha), r!(value));
                set_r!(next, r!(next) + term);
            }
            Op::BlendV2 { next, prev, tau, alpha, value } => {
                let term = Vec2::blend_term(v2!(prev), r!(tau), r!(alpha), v2!(value));
                set_v2!(next, v2!(next) + term);
            }
            Op::BlendV3 { next, prev, tau, alpha, value } => {
                let term = Vec3::blend_term(v3!(prev), r!(tau), r!(alpha), v3!(value));
                set_v3!(next, v3!(next) + term);
            }
            Op::GuardR { dst, next } => set_r!(dst, guard_finite(r!(dst), r!(next), ctx.faults)),
            Op::GuardV2 { dst, next } => set_v2!(dst, guard_finite(v2!(dst), v2!(next), ctx.faults)),
            Op::GuardV3 { dst, next } => set_v3!(dst, guard_finite(v3!(dst), v3!(next), ctx.faults)),
            Op::ArbiterReset { arbiter } => ctx.arbiters[arbiter as usize] = Discrete::new(),
            Op::Offer { arbiter, alpha, value, .. } => ctx.arbiters[arbiter as usize].offer(r!(alpha), value),
            Op::ResolveDefault { arbiter, dst, default, n } => {
                let from = ctx.arbiters[arbiter as usize].resolve_default(default);
                move_words(w, from as usize, dst as usize, n as usize);
            }
            Op::ResolveHold { arbiter, dst, n } => {
                let from = ctx.arbiters[arbiter as usize].resolve_hold(dst);
                move_words(w, from as usize, dst as usize, n as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `first`/`last` over several words fold like the runtime's accumulators over the value.
    #[test]
    fn word_accumulators_fold_like_the_runtimes() {
        let init = Vec2::new(-1.0, -2.0);
        let mut init_words = [0; 2];
        init.put(&mut init_words);
        for first in [true, false] {
            let kind = if first { AccKind::First(2) } else { AccKind::Last(2) };
            let mut words = Accumulator::new(kind, &init_words);
            let (mut f, mut l) = (First::new(init), Last::new(init));
            // Takes after 0, 1, 3, 0 and 2 samples.
            let mut k = 0.0;
            for samples in [0, 1, 3, 0, 2] {
                for _ in 0..samples {
                    k += 1.0;
                    let v = Vec2::new(k, -k);
                    let mut w = [0; 2];
                    v.put(&mut w);
                    words.push(&w);
                    f.push(v);
                    l.push(v);
                }
                let mut out = [0; 2];
                words.take(&mut out);
                let want = if first { f.take() } else { l.take() };
                assert_eq!(Vec2::take(&out), want, "first {first} after {samples} samples");
            }
        }
    }
}
