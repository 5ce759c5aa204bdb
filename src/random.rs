//! Random draws shared by every seeded model (operators, perception noise, synthetic data).
//! All take the caller's RNG (one `ChaCha8Rng` per trial, DESIGN §4); none keeps state.

use rand::{Rng, RngExt};

/// A standard normal draw by Box–Muller (two uniforms per draw, the cosine branch only, so the
/// number of RNG calls per draw is fixed and seeded streams stay aligned).
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A uniform draw in `[lo, hi)`.
pub fn uniform(rng: &mut impl Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A seed for one independent stream, derived from a base seed and labels (a trial key:
/// start pose, repetition, purpose) by SplitMix64 mixing (DESIGN §4): distinct keys give
/// unrelated streams, the same key the same stream on every machine.
pub fn derive_seed(base: u64, labels: &[u64]) -> u64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    labels.iter().fold(mix(base), |acc, &l| mix(acc ^ mix(l)))
}
