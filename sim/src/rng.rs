//! The simulator's pseudo-random numbers: xoshiro256** seeded through splitmix64.
//!
//! Guarantees: no global state and no wall clock; the same seed gives the same sequence on every
//! platform (only integer arithmetic and IEEE-754 basic operations plus `ln`, `sqrt`, `cos`);
//! independent streams come from [`Rng::stream`] so that, e.g., asking for percepts never changes
//! the physics.

/// A small, fast, seedable generator (xoshiro256**, Blackman and Vigna 2018).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

/// One step of splitmix64: the recommended way to expand a 64-bit seed into xoshiro state.
fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// A generator for `seed` (any value, zero included).
    pub fn new(seed: u64) -> Rng {
        let mut x = seed;
        Rng { s: [splitmix64(&mut x), splitmix64(&mut x), splitmix64(&mut x), splitmix64(&mut x)] }
    }

    /// An independent generator for stream `index` of `seed` (physics, sensors, network, ...).
    pub fn stream(seed: u64, index: u64) -> Rng {
        let mut x = seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03);
        Rng::new(splitmix64(&mut x))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// True with probability `p` (clamped to [0, 1]).
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p.clamp(0.0, 1.0)
    }

    /// The uniforms of one [`Rng::gauss`] draw, taken now (the stream moves exactly as `gauss`
    /// moves it); the transform runs only if the value is needed: `deferred.value()` equals
    /// what `gauss(sigma)` would have returned.
    pub fn gauss_deferred(&mut self, sigma: f64) -> DeferredGauss {
        if sigma == 0.0 {
            return DeferredGauss { sigma, u: 1.0, v: 0.0 };
        }
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        DeferredGauss { sigma, u, v }
    }

    /// Normally distributed with mean 0 and standard deviation `sigma` (Box–Muller; one of the
    /// pair is discarded so that every call consumes the same amount of the stream).
    pub fn gauss(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 {
            return 0.0;
        }
        // 1 − u lies in (0, 1], so the logarithm is finite.
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A normal draw whose uniforms are taken but whose (costly) transform is not yet computed.
#[derive(Clone, Copy, Debug)]
pub struct DeferredGauss {
    sigma: f64,
    u: f64,
    v: f64,
}

impl DeferredGauss {
    /// The value, bit for bit what [`Rng::gauss`] returns for the same stream position.
    pub fn value(self) -> f64 {
        if self.sigma == 0.0 {
            return 0.0;
        }
        self.sigma * (-2.0 * self.u.ln()).sqrt() * (std::f64::consts::TAU * self.v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deferred_draw_is_the_same_number_and_moves_the_stream_the_same() {
        for sigma in [0.0, 0.02, 1.0] {
            let (mut a, mut b) = (Rng::new(7), Rng::new(7));
            for _ in 0..100 {
                assert_eq!(a.gauss(sigma).to_bits(), b.gauss_deferred(sigma).value().to_bits());
            }
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn same_seed_same_sequence_different_seed_differs() {
        let (mut a, mut b, mut c) = (Rng::new(7), Rng::new(7), Rng::new(8));
        let xs: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
        assert_ne!(Rng::stream(7, 0), Rng::stream(7, 1));
    }

    #[test]
    fn uniform_and_gauss_have_the_expected_moments() {
        let mut r = Rng::new(1);
        let n = 20_000;
        let us: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
        assert!(us.iter().all(|u| (0.0..1.0).contains(u)));
        let mean = us.iter().sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        let gs: Vec<f64> = (0..n).map(|_| r.gauss(2.0)).collect();
        let m = gs.iter().sum::<f64>() / n as f64;
        let var = gs.iter().map(|g| (g - m) * (g - m)).sum::<f64>() / n as f64;
        assert!(m.abs() < 0.05, "{m}");
        assert!((var.sqrt() - 2.0).abs() < 0.05, "{var}");
        assert_eq!(r.gauss(0.0), 0.0);
    }
}
