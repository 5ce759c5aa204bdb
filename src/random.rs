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
