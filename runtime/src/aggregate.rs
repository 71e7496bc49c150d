//! Aggregated sensors (semantics §3.2): accumulators fed at every step of the lower layer and read
//! at the upper layer's step.
//!
//! Guarantees: `push(v)` at each lower step, `take()` at the upper step returns the aggregate over
//! the samples pushed since the previous `take` and resets; with **no sample** since the previous
//! `take` it returns the previous result (the value given to `new` before the first result). In a
//! well-formed program this never happens (a due upper layer always follows a due lower layer in
//! the sense phase), so holding is the safe choice for a sample-and-hold sensor. No allocation.
//!
//! NaN: `Min`/`Max` ignore NaN samples (a NaN result only if every sample was NaN); `Mean`/`Sum`
//! propagate NaN like arithmetic does.

use crate::value::{Vec2, Vec3};

/// Values that can be summed and averaged (`real`, `vec2`, `vec3`, `int`).
pub trait Summable: Copy {
    /// The mean's type (`real` for `int`, else the value type).
    type Mean: Copy;
    /// `self + other` (integers saturate instead of overflowing).
    fn plus(self, other: Self) -> Self;
    /// The mean of `count ≥ 1` samples whose sum is `self`.
    fn mean(self, count: u64) -> Self::Mean;
}

impl Summable for f64 {
    type Mean = f64;
    fn plus(self, other: Self) -> Self {
        self + other
    }
    fn mean(self, count: u64) -> f64 {
        self / count as f64
    }
}

impl Summable for i64 {
    type Mean = f64;
    fn plus(self, other: Self) -> Self {
        self.saturating_add(other)
    }
    fn mean(self, count: u64) -> f64 {
        self as f64 / count as f64
    }
}

impl Summable for Vec2 {
    type Mean = Vec2;
    fn plus(self, other: Self) -> Self {
        self + other
    }
    fn mean(self, count: u64) -> Vec2 {
        self / count as f64
    }
}

impl Summable for Vec3 {
    type Mean = Vec3;
    fn plus(self, other: Self) -> Self {
        self + other
    }
    fn mean(self, count: u64) -> Vec3 {
        self / count as f64
    }
}

/// Values with an order for `min`/`max` (`real`, `int`).
pub trait Ordered: Copy {
    /// The smaller of the two (for f64: NaN loses).
    fn lesser(self, other: Self) -> Self;
    /// The greater of the two (for f64: NaN loses).
    fn greater(self, other: Self) -> Self;
}

impl Ordered for f64 {
    fn lesser(self, other: Self) -> Self {
        self.min(other)
    }
    fn greater(self, other: Self) -> Self {
        self.max(other)
    }
}

impl Ordered for i64 {
    fn lesser(self, other: Self) -> Self {
        self.min(other)
    }
    fn greater(self, other: Self) -> Self {
        self.max(other)
    }
}

/// The samples pushed since the last take, folded into one value (`None`: no sample yet).
#[derive(Clone, Copy, Debug)]
struct Fold<T> {
    acc: Option<T>,
}

impl<T: Copy> Fold<T> {
    const fn new() -> Self {
        Self { acc: None }
    }

    #[inline]
    fn push(&mut self, v: T, combine: impl FnOnce(T, T) -> T) {
        self.acc = Some(match self.acc {
            None => v,
            Some(a) => combine(a, v),
        });
    }

    /// The folded value, if any sample came since the last drain; resets.
    #[inline]
    fn drain(&mut self) -> Option<T> {
        self.acc.take()
    }
}

/// Declares an accumulator over `Fold<$acc>` whose result is `$out`: `new(init)`, `push`, `take`.
macro_rules! accumulator {
    (
        $(#[$doc:meta])*
        $name:ident $(<$t:ident: $bound:path>)?, sample $sample:ty, fold $acc:ty, result $out:ty,
        push |$a:ident, $v:ident| $combine:expr, start |$s:ident| $start:expr,
        take |$x:ident| $finish:expr
    ) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug)]
        pub struct $name $(<$t: $bound>)? {
            fold: Fold<$acc>,
            last: $out,
        }

        impl $(<$t: $bound>)? $name $(<$t>)? {
            /// An accumulator whose result before the first sample is `init`.
            pub fn new(init: $out) -> Self {
                Self { fold: Fold::new(), last: init }
            }

            /// Adds one sample of the lower layer.
            #[inline]
            pub fn push(&mut self, $s: $sample) {
                self.fold.push($start, |$a, $v| $combine);
            }

            /// The result over the samples since the previous take (or the previous result if
            /// there was none); resets.
            #[inline]
            pub fn take(&mut self) -> $out {
                if let Some($x) = self.fold.drain() {
                    self.last = $finish;
                }
                self.last
            }
        }
    };
}

accumulator! {
    /// `mean(x)`: the arithmetic mean (of an `int`: a `real`).
    Mean<T: Summable>, sample T, fold (T, u64), result T::Mean,
    push |a, v| (a.0.plus(v.0), a.1 + 1), start |v| (v, 1),
    take |x| x.0.mean(x.1)
}

accumulator! {
    /// `sum(x)`.
    Sum<T: Summable>, sample T, fold T, result T,
    push |a, v| a.plus(v), start |v| v,
    take |x| x
}

accumulator! {
    /// `min(x)` over `real` or `int`; NaN samples lose (NaN only if every sample was NaN).
    Min<T: Ordered>, sample T, fold T, result T,
    push |a, v| a.lesser(v), start |v| v,
    take |x| x
}

accumulator! {
    /// `max(x)` over `real` or `int`; NaN samples lose (NaN only if every sample was NaN).
    Max<T: Ordered>, sample T, fold T, result T,
    push |a, v| a.greater(v), start |v| v,
    take |x| x
}

accumulator! {
    /// `first(x)`: the oldest sample since the previous take.
    First<T: Copy>, sample T, fold T, result T,
    push |a, _v| a, start |v| v,
    take |x| x
}

accumulator! {
    /// `last(x)`: the newest sample since the previous take.
    Last<T: Copy>, sample T, fold T, result T,
    push |_a, v| v, start |v| v,
    take |x| x
}

accumulator! {
    /// `any(x)` over `bool`.
    Any, sample bool, fold bool, result bool,
    push |a, v| a || v, start |v| v,
    take |x| x
}

accumulator! {
    /// `all(x)` over `bool`.
    All, sample bool, fold bool, result bool,
    push |a, v| a && v, start |v| v,
    take |x| x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_of_reals_vectors_and_ints() {
        let mut m = Mean::<f64>::new(0.0);
        m.push(1.0);
        m.push(2.0);
        assert_eq!(m.take(), 1.5);
        m.push(4.0);
        assert_eq!(m.take(), 4.0, "reset after take");
        assert_eq!(m.take(), 4.0, "no sample: previous result");

        let mut mi = Mean::<i64>::new(-1.0);
        assert_eq!(mi.take(), -1.0, "init before any sample");
        mi.push(1);
        mi.push(2);
        assert_eq!(mi.take(), 1.5, "mean of int is real");

        let mut mv = Mean::<Vec3>::new(Vec3::zeros());
        mv.push(Vec3::new(1.0, 2.0, 3.0));
        mv.push(Vec3::new(3.0, 0.0, -3.0));
        assert_eq!(mv.take(), Vec3::new(2.0, 1.0, 0.0));
        let mut m2 = Mean::<Vec2>::new(Vec2::zeros());
        m2.push(Vec2::new(1.0, 1.0));
        assert_eq!(m2.take(), Vec2::new(1.0, 1.0));
    }

    #[test]
    fn sum_of_values() {
        let mut s = Sum::<i64>::new(0);
        s.push(3);
        s.push(-5);
        assert_eq!(s.take(), -2);
        s.push(i64::MAX);
        s.push(1);
        assert_eq!(s.take(), i64::MAX, "saturates");
        let mut sv = Sum::<Vec2>::new(Vec2::zeros());
        sv.push(Vec2::new(0.5, 1.0));
        sv.push(Vec2::new(0.5, 1.0));
        assert_eq!(sv.take(), Vec2::new(1.0, 2.0));
        let mut sf = Sum::<f64>::new(7.0);
        assert_eq!(sf.take(), 7.0);
        sf.push(0.25);
        assert_eq!(sf.take(), 0.25);
    }

    #[test]
    fn min_max_ignore_nan() {
        let mut lo = Min::<f64>::new(0.0);
        let mut hi = Max::<f64>::new(0.0);
        for v in [3.0, f64::NAN, -2.0, 5.0] {
            lo.push(v);
            hi.push(v);
        }
        assert_eq!((lo.take(), hi.take()), (-2.0, 5.0));
        lo.push(f64::NAN);
        assert!(lo.take().is_nan(), "only NaN samples: NaN");
        lo.push(f64::NAN);
        lo.push(1.0);
        assert_eq!(lo.take(), 1.0, "NaN first, then a real value");
        let mut mi = Max::<i64>::new(0);
        mi.push(-4);
        mi.push(-9);
        assert_eq!(mi.take(), -4);
        assert_eq!(mi.take(), -4);
        let mut mn = Min::<i64>::new(0);
        mn.push(-4);
        mn.push(-9);
        assert_eq!(mn.take(), -9);
    }

    #[test]
    fn first_and_last() {
        let mut f = First::new('x');
        let mut l = Last::new('x');
        assert_eq!((f.take(), l.take()), ('x', 'x'));
        for c in ['a', 'b', 'c'] {
            f.push(c);
            l.push(c);
        }
        assert_eq!((f.take(), l.take()), ('a', 'c'));
        f.push('d');
        assert_eq!(f.take(), 'd');
        assert_eq!(f.take(), 'd');
    }

    #[test]
    fn any_and_all() {
        let mut a = Any::new(false);
        let mut e = All::new(true);
        for v in [false, true] {
            a.push(v);
            e.push(v);
        }
        assert_eq!((a.take(), e.take()), (true, false));
        a.push(false);
        e.push(true);
        assert_eq!((a.take(), e.take()), (false, true));
        assert_eq!((a.take(), e.take()), (false, true), "no sample: previous");
        let mut init = All::new(false);
        assert!(!init.take());
    }
}
