//! The instruction set: a small register machine over the words of one layer instance's frame.
//!
//! Every operand is a [`Slot`], the index of a word in the frame (a value of several words starts
//! there); the compiler (`compile.rs`) resolves every name to a slot once, so running an
//! instruction never looks anything up. Each instruction is one operation of the generated code
//! with the same `f64` arithmetic in the same order, so the machine (`machine.rs`) computes the
//! same bits.
//!
//! Guarantees: [`Op::slots_mut`] visits every slot operand of an instruction with the number of
//! words it touches there, so the compiler can relocate temporaries and check that every access
//! is inside the frame before anything runs.

/// The index of a word in a frame.
pub type Slot = u32;

/// A comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

/// Built-ins of three reals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Real3 {
    Clamp,
    Ramp,
    Lerp,
}

/// One instruction. `dst` is written, every other slot read; `n` counts words or components.
#[derive(Clone, Copy, Debug)]
pub enum Op {
    Copy {
        dst: Slot,
        src: Slot,
        n: u32,
    },
    /// One word.
    Copy1 {
        dst: Slot,
        src: Slot,
    },

    AddR {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    SubR {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    MulR {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    DivR {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    RemR {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    NegR {
        dst: Slot,
        a: Slot,
    },
    AddI {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    SubI {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    MulI {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    DivI {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    RemI {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    NegI {
        dst: Slot,
        a: Slot,
    },
    /// `i as f64`.
    IntToReal {
        dst: Slot,
        a: Slot,
    },
    Not {
        dst: Slot,
        a: Slot,
    },
    /// Componentwise over `n` components.
    AddV {
        dst: Slot,
        a: Slot,
        b: Slot,
        n: u32,
    },
    SubV {
        dst: Slot,
        a: Slot,
        b: Slot,
        n: u32,
    },
    NegV {
        dst: Slot,
        a: Slot,
        n: u32,
    },
    /// `v * s`: each component times the scalar.
    MulVR {
        dst: Slot,
        v: Slot,
        s: Slot,
        n: u32,
    },
    /// `s * v`: the scalar times each component.
    MulRV {
        dst: Slot,
        s: Slot,
        v: Slot,
        n: u32,
    },
    /// `v / s`.
    DivVR {
        dst: Slot,
        v: Slot,
        s: Slot,
        n: u32,
    },
    /// Reals compared as `f64`.
    CmpR {
        dst: Slot,
        a: Slot,
        b: Slot,
        cmp: Cmp,
    },
    /// Ints, bools and enum indices compared as `i64`.
    CmpI {
        dst: Slot,
        a: Slot,
        b: Slot,
        cmp: Cmp,
    },

    Jump {
        to: u32,
    },
    JumpIfFalse {
        cond: Slot,
        to: u32,
    },
    JumpIfTrue {
        cond: Slot,
        to: u32,
    },
    /// Jumps unless the real at `a` is `> 0.0` (a behavior's targets).
    JumpUnlessPositive {
        a: Slot,
        to: u32,
    },

    Real1 {
        dst: Slot,
        a: Slot,
        f: fn(f64) -> f64,
    },
    Real2 {
        dst: Slot,
        a: Slot,
        b: Slot,
        f: fn(f64, f64) -> f64,
    },
    Real3 {
        dst: Slot,
        a: Slot,
        b: Slot,
        c: Slot,
        f: Real3,
    },
    Int1 {
        dst: Slot,
        a: Slot,
        f: fn(i64) -> i64,
    },
    Int2 {
        dst: Slot,
        a: Slot,
        b: Slot,
        f: fn(i64, i64) -> i64,
    },
    IntClamp {
        dst: Slot,
        a: Slot,
        b: Slot,
        c: Slot,
    },
    Norm2 {
        dst: Slot,
        a: Slot,
    },
    Norm3 {
        dst: Slot,
        a: Slot,
    },
    Dot2 {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Dot3 {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Lerp2 {
        dst: Slot,
        a: Slot,
        b: Slot,
        t: Slot,
    },
    Lerp3 {
        dst: Slot,
        a: Slot,
        b: Slot,
        t: Slot,
    },
    Rotate {
        dst: Slot,
        v: Slot,
        angle: Slot,
    },
    Angle {
        dst: Slot,
        v: Slot,
    },

    /// `prev(x, k)` from a ring of `depth` values of `width` words (then the index of the slot the
    /// next push overwrites).
    Prev {
        dst: Slot,
        ring: Slot,
        width: u16,
        depth: u16,
        k: u16,
    },
    Push {
        ring: Slot,
        src: Slot,
        width: u16,
        depth: u16,
    },
    /// `active_time(B)`: the seconds of the layer's timer `timer`.
    ActiveTime {
        dst: Slot,
        timer: u32,
    },
    TimerUpdate {
        timer: u32,
        alpha: Slot,
    },
    Since {
        dst: Slot,
        state: u32,
        cond: Slot,
    },
    Hysteresis {
        dst: Slot,
        state: u32,
        x: Slot,
        lo: Slot,
        hi: Slot,
    },
    /// An aggregate's result over the samples since the last step.
    AggregateTake {
        dst: Slot,
        state: u32,
    },
    /// A native call: site `site` of the layer's code.
    Native {
        site: u32,
    },

    ClampActivation {
        dst: Slot,
        a: Slot,
    },
    Stronger {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    /// `inhibit(d, [the n reals at the slots lists[list..list + n]])`.
    Inhibit {
        dst: Slot,
        d: Slot,
        list: u32,
        n: u32,
    },
    /// `next = next + blend_term(prev, tau, alpha, value)` of a real, `vec2` or `vec3`.
    BlendR {
        next: Slot,
        prev: Slot,
        tau: Slot,
        alpha: Slot,
        value: Slot,
    },
    BlendV2 {
        next: Slot,
        prev: Slot,
        tau: Slot,
        alpha: Slot,
        value: Slot,
    },
    BlendV3 {
        next: Slot,
        prev: Slot,
        tau: Slot,
        alpha: Slot,
        value: Slot,
    },
    /// `dst = guard_finite(dst, next, faults)`.
    GuardR {
        dst: Slot,
        next: Slot,
    },
    GuardV2 {
        dst: Slot,
        next: Slot,
    },
    GuardV3 {
        dst: Slot,
        next: Slot,
    },
    /// A discrete actuator's arbiter starts empty.
    ArbiterReset {
        arbiter: u32,
    },
    /// Offers the `n` words at `value` with activation `alpha`.
    Offer {
        arbiter: u32,
        alpha: Slot,
        value: Slot,
        n: u32,
    },
    /// `dst` = the winner's `n` words if its α ≥ 0.5, else those at `default`.
    ResolveDefault {
        arbiter: u32,
        dst: Slot,
        default: Slot,
        n: u32,
    },
    /// `dst` = the winner's `n` words if its α ≥ 0.5, else unchanged.
    ResolveHold {
        arbiter: u32,
        dst: Slot,
        n: u32,
    },
}

impl Op {
    /// Calls `f(slot, words)` for every slot operand and the words the instruction touches there.
    pub fn slots_mut(&mut self, mut f: impl FnMut(&mut Slot, u32)) {
        use Op::*;
        match self {
            Copy { dst, src, n } => {
                f(dst, *n);
                f(src, *n);
            }
            Copy1 { dst, src } => {
                f(dst, 1);
                f(src, 1);
            }
            AddR { dst, a, b }
            | SubR { dst, a, b }
            | MulR { dst, a, b }
            | DivR { dst, a, b }
            | RemR { dst, a, b }
            | AddI { dst, a, b }
            | SubI { dst, a, b }
            | MulI { dst, a, b }
            | DivI { dst, a, b }
            | RemI { dst, a, b }
            | CmpR { dst, a, b, .. }
            | CmpI { dst, a, b, .. }
            | Real2 { dst, a, b, .. }
            | Int2 { dst, a, b, .. }
            | Stronger { dst, a, b } => {
                f(dst, 1);
                f(a, 1);
                f(b, 1);
            }
            NegR { dst, a } | NegI { dst, a } | IntToReal { dst, a } | Not { dst, a } | Real1 { dst, a, .. } => {
                f(dst, 1);
                f(a, 1);
            }
            Int1 { dst, a, .. } | ClampActivation { dst, a } => {
                f(dst, 1);
                f(a, 1);
            }
            AddV { dst, a, b, n } | SubV { dst, a, b, n } => {
                f(dst, *n);
                f(a, *n);
                f(b, *n);
            }
            NegV { dst, a, n } => {
                f(dst, *n);
                f(a, *n);
            }
            MulVR { dst, v, s, n } | MulRV { dst, s, v, n } | DivVR { dst, v, s, n } => {
                f(dst, *n);
                f(v, *n);
                f(s, 1);
            }
            Jump { .. } => {}
            JumpIfFalse { cond, .. } | JumpIfTrue { cond, .. } => f(cond, 1),
            JumpUnlessPositive { a, .. } => f(a, 1),
            Real3 { dst, a, b, c, .. } | IntClamp { dst, a, b, c } => {
                f(dst, 1);
                f(a, 1);
                f(b, 1);
                f(c, 1);
            }
            Norm2 { dst, a } => {
                f(dst, 1);
                f(a, 2);
            }
            Norm3 { dst, a } => {
                f(dst, 1);
                f(a, 3);
            }
            Dot2 { dst, a, b } => {
                f(dst, 1);
                f(a, 2);
                f(b, 2);
            }
            Dot3 { dst, a, b } => {
                f(dst, 1);
                f(a, 3);
                f(b, 3);
            }
            Lerp2 { dst, a, b, t } => {
                f(dst, 2);
                f(a, 2);
                f(b, 2);
                f(t, 1);
            }
            Lerp3 { dst, a, b, t } => {
                f(dst, 3);
                f(a, 3);
                f(b, 3);
                f(t, 1);
            }
            Rotate { dst, v, angle } => {
                f(dst, 2);
                f(v, 2);
                f(angle, 1);
            }
            Angle { dst, v } => {
                f(dst, 1);
                f(v, 2);
            }
            Prev { dst, ring, width, depth, .. } => {
                f(dst, u32::from(*width));
                f(ring, u32::from(*width) * u32::from(*depth) + 1);
            }
            Push { ring, src, width, depth } => {
                f(ring, u32::from(*width) * u32::from(*depth) + 1);
                f(src, u32::from(*width));
            }
            ActiveTime { dst, .. } | AggregateTake { dst, .. } => f(dst, 1),
            TimerUpdate { alpha, .. } => f(alpha, 1),
            Since { dst, cond, .. } => {
                f(dst, 1);
                f(cond, 1);
            }
            Hysteresis { dst, x, lo, hi, .. } => {
                f(dst, 1);
                f(x, 1);
                f(lo, 1);
                f(hi, 1);
            }
            Native { .. } => {}
            Inhibit { dst, d, .. } => {
                f(dst, 1);
                f(d, 1);
            }
            BlendR { next, prev, tau, alpha, value } => {
                f(next, 1);
                f(prev, 1);
                f(tau, 1);
                f(alpha, 1);
                f(value, 1);
            }
            BlendV2 { next, prev, tau, alpha, value } => {
                f(next, 2);
                f(prev, 2);
                f(tau, 1);
                f(alpha, 1);
                f(value, 2);
            }
            BlendV3 { next, prev, tau, alpha, value } => {
                f(next, 3);
                f(prev, 3);
                f(tau, 1);
                f(alpha, 1);
                f(value, 3);
            }
            GuardR { dst, next } => {
                f(dst, 1);
                f(next, 1);
            }
            GuardV2 { dst, next } => {
                f(dst, 2);
                f(next, 2);
            }
            GuardV3 { dst, next } => {
                f(dst, 3);
                f(next, 3);
            }
            ArbiterReset { .. } => {}
            Offer { alpha, value, n, .. } => {
                f(alpha, 1);
                f(value, *n);
            }
            ResolveDefault { dst, default, n, .. } => {
                f(dst, *n);
                f(default, *n);
            }
            ResolveHold { dst, n, .. } => f(dst, *n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_instruction_stays_small() {
        // The machine's loop reads one instruction per step: keep it within three words.
        assert!(std::mem::size_of::<Op>() <= 24, "{}", std::mem::size_of::<Op>());
    }
}
