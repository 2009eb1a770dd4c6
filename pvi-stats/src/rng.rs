//! Random numbers: xoshiro256** seeded through SplitMix64 (no dependency,
//! the same stream on every machine and every run).

/// Seeded pseudo-random numbers.
#[derive(Clone, Debug)]
pub struct Rng([u64; 4]);

impl Rng {
    /// The generator for `seed`: its four words of state from SplitMix64.
    pub fn new(seed: u64) -> Rng {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng([next(), next(), next(), next()])
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.0;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Uniform in 0..n (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize % n.max(1)
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// One of `items`, uniformly (panics on an empty slice).
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

#[cfg(test)]
mod tests {
    use super::Rng;

    #[test]
    fn the_stream_is_xoshiro256_starstar_seeded_by_splitmix64() {
        // SplitMix64 from 0 gives the state; the first outputs of
        // xoshiro256** from it, computed by hand from the reference algorithm.
        let mut r = Rng::new(0);
        assert_eq!(r.0[0], 0xE220_A839_7B1D_CDAF);
        let first = r.next_u64();
        let s1 = 0x6E78_9E6A_A1B9_65F4_u64;
        assert_eq!(first, s1.wrapping_mul(5).rotate_left(7).wrapping_mul(9));
    }

    #[test]
    fn draws_stay_in_their_ranges_with_the_right_moments() {
        let mut r = Rng::new(42);
        let n = 100_000;
        let (mut sum, mut sum_sq, mut hits) = (0.0, 0.0, 0);
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            let v = r.range(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&v));
            assert!(r.below(7) < 7);
            let z = r.normal();
            sum += z;
            sum_sq += z * z;
            hits += usize::from(r.chance(0.25));
        }
        let mean = sum / n as f64;
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((sum_sq / n as f64 - 1.0).abs() < 0.02, "variance");
        assert!((hits as f64 / n as f64 - 0.25).abs() < 0.01, "chance");
        assert_eq!(r.below(0), 0);
        assert_eq!(*r.pick(&[5]), 5);
    }
}
