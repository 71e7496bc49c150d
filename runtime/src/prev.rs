//! `prev(x, k)`: the value of a sensor k steps of its layer ago (semantics §3.4).
//!
//! Guarantees: a fixed-size ring on the stack or in the layer struct, no heap; before `k` pushes
//! `get(k)` returns the declared initial value.

/// The last `K` values of a sensor, newest first.
#[derive(Clone, Copy, Debug)]
pub struct PrevRing<T: Copy, const K: usize> {
    values: [T; K],
    /// Index of the slot the next `push` overwrites (holds the oldest value).
    next: usize,
}

impl<T: Copy, const K: usize> PrevRing<T, K> {
    /// A ring whose every past value is `init`.
    pub const fn new(init: T) -> Self {
        const { assert!(K >= 1, "PrevRing needs K >= 1") };
        Self { values: [init; K], next: 0 }
    }

    /// The value `k` layer steps ago, `1 ≤ k ≤ K` (`init` before there were `k` steps).
    ///
    /// # Panics
    /// If `k` is 0 or greater than `K`: the compiler emits only constant, checked `k`.
    #[inline]
    pub fn get(&self, k: usize) -> T {
        assert!((1..=K).contains(&k), "prev(x, {k}) outside 1..={K}");
        self.values[(self.next + K - k) % K]
    }

    /// Records this step's value; call once per layer step, after the step has read `get`.
    #[inline]
    pub fn push(&mut self, value: T) {
        self.values[self.next] = value;
        self.next = (self.next + 1) % K;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn init_until_k_steps_then_history() {
        let mut r: PrevRing<i64, 3> = PrevRing::new(-1);
        assert_eq!((r.get(1), r.get(2), r.get(3)), (-1, -1, -1));
        r.push(10);
        assert_eq!((r.get(1), r.get(2), r.get(3)), (10, -1, -1));
        r.push(20);
        r.push(30);
        assert_eq!((r.get(1), r.get(2), r.get(3)), (30, 20, 10));
        r.push(40);
        assert_eq!((r.get(1), r.get(2), r.get(3)), (40, 30, 20));
    }

    #[test]
    fn k_equal_one_is_plain_prev() {
        let mut r = PrevRing::<f64, 1>::new(0.5);
        assert_eq!(r.get(1), 0.5);
        r.push(2.0);
        assert_eq!(r.get(1), 2.0);
        r.push(3.0);
        assert_eq!(r.get(1), 3.0);
    }

    #[test]
    #[should_panic(expected = "outside 1..=2")]
    fn k_out_of_range_is_a_codegen_bug() {
        PrevRing::<u8, 2>::new(0).get(3);
    }
}
