//! Normalized Gaussian radial basis functions over the phase `z` (DESIGN §5.1):
//! `b_i(z) = exp(-(z - c_i)² / (2h))`, `φ_i(z) = b_i(z) / Σ_j b_j(z)`.
//!
//! One basis serves every dimension of a ProMP; the block-diagonal `Φ` of paper eq. 1 is never
//! formed. Weight vectors are laid out dimension-major, `w[d * m + i]`.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::error::PrompError;

/// Default number of basis functions per dimension (IHMC).
pub const DEFAULT_BASIS_COUNT: usize = 20;

/// A named basis convention.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BasisPreset {
    /// IHMC's promp library: `h = 1/m²`, centres evenly spaced over `[-2h, 1 + 2h]`.
    #[default]
    Ihmc,
    /// movement_primitives (DFKI): centres `linspace(0, 1, m)`, `h = -1 / (8 m² ln 0.7)`.
    Dfki,
}

/// Normalized Gaussian RBFs with `count` centres evenly spaced over
/// `[first_centre, last_centre]` and common variance `width` (the `h` above).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Basis {
    count: usize,
    width: f64,
    first_centre: f64,
    last_centre: f64,
}

impl Basis {
    /// A basis from explicit parameters; `count ≥ 1`, `width > 0`, finite centres with
    /// `first_centre ≤ last_centre` (equal only for a single function).
    pub fn new(
        count: usize,
        width: f64,
        first_centre: f64,
        last_centre: f64,
    ) -> Result<Self, PrompError> {
        let invalid = |reason: String| Err(PrompError::InvalidBasis { reason });
        if count == 0 {
            return invalid("count must be at least 1".into());
        }
        if !(width.is_finite() && width > 0.0) {
            return invalid(format!("width {width} must be finite and positive"));
        }
        if !(first_centre.is_finite() && last_centre.is_finite()) {
            return invalid("centre span must be finite".into());
        }
        if first_centre > last_centre || (count > 1 && first_centre == last_centre) {
            return invalid(format!(
                "centre span [{first_centre}, {last_centre}] must be increasing"
            ));
        }
        Ok(Self {
            count,
            width,
            first_centre,
            last_centre,
        })
    }

    /// The preset `preset` with `count` functions.
    pub fn from_preset(preset: BasisPreset, count: usize) -> Result<Self, PrompError> {
        if count == 0 {
            return Err(PrompError::InvalidBasis {
                reason: "count must be at least 1".into(),
            });
        }
        let m = count as f64;
        match preset {
            BasisPreset::Ihmc => {
                let h = 1.0 / (m * m);
                Self::new(count, h, -2.0 * h, 1.0 + 2.0 * h)
            }
            BasisPreset::Dfki => {
                let h = -1.0 / (8.0 * m * m * 0.7_f64.ln());
                let last = if count == 1 { 0.0 } else { 1.0 };
                Self::new(count, h, 0.0, last)
            }
        }
    }

    /// IHMC preset (the default) with `count` functions.
    pub fn ihmc(count: usize) -> Result<Self, PrompError> {
        Self::from_preset(BasisPreset::Ihmc, count)
    }

    /// movement_primitives (DFKI) preset with `count` functions.
    pub fn dfki(count: usize) -> Result<Self, PrompError> {
        Self::from_preset(BasisPreset::Dfki, count)
    }

    /// Number of functions `m` per dimension.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Common variance `h` of the Gaussians.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// First centre `c_0`.
    pub fn first_centre(&self) -> f64 {
        self.first_centre
    }

    /// Last centre `c_{m-1}`.
    pub fn last_centre(&self) -> f64 {
        self.last_centre
    }

    /// Centre `c_i`.
    pub fn centre(&self, i: usize) -> f64 {
        if self.count == 1 {
            return self.first_centre;
        }
        let t = i as f64 / (self.count - 1) as f64;
        self.first_centre + t * (self.last_centre - self.first_centre)
    }

    /// `φ(z)` into `out` (length `m`), without allocating.
    ///
    /// For evenly spaced centres the ratio of neighbouring Gaussians is itself geometric:
    /// `b_{i+1}/b_i = exp(−Δ(Δ + 2(c_i − z))/(2h))` and consecutive ratios differ by the
    /// constant factor `exp(−Δ²/h)`. Starting from the centre nearest to `z` (the largest
    /// `b_i`, set to 1) the values follow by multiplications in both directions: three `exp`
    /// per phase instead of `m`, every factor ≤ 1 so nothing overflows, and the normalizing sum
    /// is ≥ 1 whatever `z`.
    pub fn values_into(&self, z: f64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.count);
        if self.count == 1 {
            out[0] = 1.0;
            return;
        }
        let spacing = (self.last_centre - self.first_centre) / (self.count - 1) as f64;
        let last = (self.count - 1) as f64;
        let nearest = ((z - self.first_centre) / spacing).round().clamp(0.0, last) as usize;
        let offset = self.centre(nearest) - z;
        let inv_two_h = 0.5 / self.width;
        let step = (-spacing * spacing / self.width).exp();
        out[nearest] = 1.0;
        let mut ratio = (-spacing * (spacing + 2.0 * offset) * inv_two_h).exp();
        let mut value = 1.0;
        for o in out[nearest + 1..].iter_mut() {
            value *= ratio;
            *o = value;
            ratio *= step;
        }
        let mut ratio = (-spacing * (spacing - 2.0 * offset) * inv_two_h).exp();
        let mut value = 1.0;
        for o in out[..nearest].iter_mut().rev() {
            value *= ratio;
            *o = value;
            ratio *= step;
        }
        let sum: f64 = out.iter().sum();
        for o in out.iter_mut() {
            *o /= sum;
        }
    }

    /// `dφ/dz (z)` into `out` (length `m`): with `g_i = -(z - c_i)/h`,
    /// `φ_i' = φ_i (g_i − Σ_j φ_j g_j)`.
    pub fn derivatives_into(&self, z: f64, out: &mut [f64]) {
        self.values_into(z, out);
        let g = |i: usize| -(z - self.centre(i)) / self.width;
        let mean_g: f64 = out.iter().enumerate().map(|(i, phi)| phi * g(i)).sum();
        for (i, o) in out.iter_mut().enumerate() {
            *o *= g(i) - mean_g;
        }
    }

    /// `φ(z)` as a new vector.
    pub fn values(&self, z: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.count];
        self.values_into(z, &mut out);
        out
    }

    /// The `T × m` matrix whose row `t` is `φ(z_t)ᵀ`.
    pub fn phi(&self, phases: &[f64]) -> DMatrix<f64> {
        self.matrix(phases, Self::values_into)
    }

    /// The `T × m` matrix whose row `t` is `dφ/dz (z_t)ᵀ`.
    pub fn phi_derivative(&self, phases: &[f64]) -> DMatrix<f64> {
        self.matrix(phases, Self::derivatives_into)
    }

    fn matrix(&self, phases: &[f64], row: fn(&Self, f64, &mut [f64])) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(phases.len(), self.count);
        let mut buffer = vec![0.0; self.count];
        for (t, &z) in phases.iter().enumerate() {
            row(self, z, &mut buffer);
            for (i, &b) in buffer.iter().enumerate() {
                out[(t, i)] = b;
            }
        }
        out
    }
}

impl Default for Basis {
    fn default() -> Self {
        let m = DEFAULT_BASIS_COUNT as f64;
        let h = 1.0 / (m * m);
        Self {
            count: DEFAULT_BASIS_COUNT,
            width: h,
            first_centre: -2.0 * h,
            last_centre: 1.0 + 2.0 * h,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_a_partition_of_unity() {
        for basis in [Basis::ihmc(20).unwrap(), Basis::dfki(7).unwrap()] {
            for z in [0.0, 0.13, 0.5, 1.0, 3.0, -5.0] {
                let s: f64 = basis.values(z).iter().sum();
                assert!((s - 1.0).abs() < 1e-14, "z = {z}: {s}");
            }
        }
    }

    /// The defining formula, one `exp` per function.
    fn direct_values(basis: &Basis, z: f64) -> Vec<f64> {
        let b: Vec<f64> = (0..basis.count())
            .map(|i| (-(z - basis.centre(i)).powi(2) / (2.0 * basis.width())).exp())
            .collect();
        let sum: f64 = b.iter().sum();
        b.iter().map(|v| v / sum).collect()
    }

    /// Relative 1e-12: deep in the tails (values ~1e-106 at an exponent of ~240) the formula
    /// itself is only good to ~240 ε.
    #[test]
    fn recurrence_matches_the_defining_formula() {
        for count in [1, 2, 5, 20, 30] {
            for basis in [Basis::ihmc(count).unwrap(), Basis::dfki(count).unwrap()] {
                for k in 0..=240 {
                    let z = -0.1 + 1.2 * k as f64 / 240.0;
                    let fast = basis.values(z);
                    let direct = direct_values(&basis, z);
                    for (f, d) in fast.iter().zip(&direct) {
                        assert!(
                            (f - d).abs() <= 1e-12 * d.max(1e-290),
                            "m = {count}, z = {z}: {f:e} vs {d:e}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn derivative_matches_central_difference() {
        let basis = Basis::ihmc(12).unwrap();
        let eps = 1e-6;
        for z in [0.05, 0.4, 0.97] {
            let mut d = vec![0.0; 12];
            basis.derivatives_into(z, &mut d);
            let plus = basis.values(z + eps);
            let minus = basis.values(z - eps);
            for i in 0..12 {
                let numeric = (plus[i] - minus[i]) / (2.0 * eps);
                assert!((numeric - d[i]).abs() < 1e-5 * (1.0 + d[i].abs()));
            }
        }
    }

    #[test]
    fn presets_match_their_definitions() {
        let ihmc = Basis::default();
        assert_eq!(ihmc, Basis::ihmc(20).unwrap());
        assert_eq!(ihmc.width(), 1.0 / 400.0);
        assert!((ihmc.centre(0) + 2.0 / 400.0).abs() < 1e-15);
        assert!((ihmc.centre(19) - (1.0 + 2.0 / 400.0)).abs() < 1e-15);
        let dfki = Basis::dfki(10).unwrap();
        assert_eq!(dfki.centre(0), 0.0);
        assert_eq!(dfki.centre(9), 1.0);
        assert!((dfki.width() + 1.0 / (800.0 * 0.7_f64.ln())).abs() < 1e-18);
    }

    #[test]
    fn invalid_parameters_are_refused() {
        assert!(Basis::new(0, 0.1, 0.0, 1.0).is_err());
        assert!(Basis::new(3, -0.1, 0.0, 1.0).is_err());
        assert!(Basis::new(3, 0.1, 1.0, 0.0).is_err());
        assert!(Basis::new(3, f64::NAN, 0.0, 1.0).is_err());
    }
}
