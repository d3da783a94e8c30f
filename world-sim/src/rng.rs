//! Portable randomness for the world: ChaCha8 seeded from the scenario seed, one stream per
//! purpose, so that drawing more of one thing (say, more targets) never shifts another (the
//! hidden costs).

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// What a random stream is used for; the discriminant is the ChaCha stream id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// `[targets] random = N`: target positions.
    Targets = 1,
    /// The hidden processing costs.
    Costs = 2,
}

/// The generator for `purpose` under `seed`.
pub fn stream_rng(seed: u64, purpose: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(purpose as u64);
    rng
}

/// Uniform in [0, 1) with 53 random bits: defined here, not by a distribution crate, so the
/// same seed gives the same numbers whatever crate versions are in use.
pub fn unit_f64(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<f64> = (0..4)
            .map(|_| 0.0)
            .scan(stream_rng(7, Stream::Targets), |r, _| Some(unit_f64(r)))
            .collect();
        let b: Vec<f64> = (0..4)
            .map(|_| 0.0)
            .scan(stream_rng(7, Stream::Targets), |r, _| Some(unit_f64(r)))
            .collect();
        let c: Vec<f64> = (0..4)
            .map(|_| 0.0)
            .scan(stream_rng(7, Stream::Costs), |r, _| Some(unit_f64(r)))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|x| (0.0..1.0).contains(x)));
    }
}
