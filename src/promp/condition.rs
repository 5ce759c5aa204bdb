//! Conditioning a ProMP on via-points (paper eqs. 5–8).
//!
//! With the via-points stacked into `y*` (`p = k·n` values), the observation matrix `H` (rows
//! `Φ(z_j)`), and the block-diagonal noise `R = Σ*_y`:
//! `S = R + H Σ Hᵀ` (innovation covariance), `L = Σ Hᵀ S⁻¹` (eq. 7),
//! `μ̂ = μ + L (y* − H μ)` (eq. 8), `Σ̂ = Σ − L H Σ` (eq. 8).
//! `S` is only `p × p`; it is factorized by Cholesky, `S = C Cᵀ`, and with `B = C⁻¹ H Σ` the
//! update is `μ̂ = μ + Bᵀ C⁻¹ (y* − H μ)`, `Σ̂ = Σ − BᵀB`: no inverse is formed, `Σ̂` is
//! symmetric by construction and the subtracted term is PSD. Conditioning on several
//! via-points at once equals conditioning on them one after the other.

use nalgebra::{DMatrix, DVector};

use super::error::PrompError;
use super::model::{ProMP, symmetrize};

/// Observation variance per coordinate used when none is given (IHMC: `Σ*_y = 1e-5 I`).
pub const DEFAULT_VIA_POINT_VARIANCE: f64 = 1e-5;

/// Noise `Σ*_y` of one via-point.
#[derive(Debug, Clone, PartialEq)]
pub enum ObservationNoise {
    /// `σ² I` with the given variance `σ² ≥ 0`.
    Variance(f64),
    /// A full `n × n` symmetric PSD covariance.
    Covariance(DMatrix<f64>),
}

/// An observation `y*` of the trajectory at phase `z ∈ [0, 1]` with its noise.
#[derive(Debug, Clone, PartialEq)]
pub struct ViaPoint {
    pub phase: f64,
    pub value: DVector<f64>,
    pub noise: ObservationNoise,
}

impl ViaPoint {
    /// A via-point with isotropic noise of variance `variance` per coordinate.
    pub fn new(phase: f64, value: DVector<f64>, variance: f64) -> Self {
        Self {
            phase,
            value,
            noise: ObservationNoise::Variance(variance),
        }
    }

    /// A via-point with a full noise covariance.
    pub fn with_covariance(phase: f64, value: DVector<f64>, covariance: DMatrix<f64>) -> Self {
        Self {
            phase,
            value,
            noise: ObservationNoise::Covariance(covariance),
        }
    }

    /// Checks phase, length, finiteness and the noise's shape and sign.
    pub fn validate(&self, index: usize, dims: usize) -> Result<(), PrompError> {
        if !(self.phase.is_finite() && (0.0..=1.0).contains(&self.phase)) {
            return Err(PrompError::PhaseOutOfRange { phase: self.phase });
        }
        if self.value.len() != dims {
            return Err(PrompError::ViaPointLength {
                index,
                expected: dims,
                got: self.value.len(),
            });
        }
        if self.value.iter().any(|v| !v.is_finite()) {
            return Err(PrompError::NonFinite {
                what: format!("via-point {index}"),
            });
        }
        let invalid = |reason: String| Err(PrompError::InvalidNoise { index, reason });
        match &self.noise {
            ObservationNoise::Variance(v) => {
                if !(v.is_finite() && *v >= 0.0) {
                    return invalid(format!("variance {v} must be finite and ≥ 0"));
                }
            }
            ObservationNoise::Covariance(c) => {
                if c.shape() != (dims, dims) {
                    return invalid(format!(
                        "covariance is {} × {}, expected {dims} × {dims}",
                        c.nrows(),
                        c.ncols()
                    ));
                }
                if c.iter().any(|v| !v.is_finite()) {
                    return invalid("covariance has a non-finite entry".into());
                }
                let scale = c.amax().max(f64::MIN_POSITIVE);
                if (c - c.transpose()).amax() > 1e-9 * scale {
                    return invalid("covariance is not symmetric".into());
                }
                let smallest = c.clone().symmetric_eigenvalues().min();
                if smallest < -1e-9 * scale {
                    return invalid(format!(
                        "covariance is not positive semi-definite (eigenvalue {smallest:e})"
                    ));
                }
            }
        }
        Ok(())
    }
}

impl ProMP {
    /// Posterior ProMP given all `via_points` at once (paper eqs. 5–8).
    ///
    /// The innovation covariance `S` must be positive definite; with zero noise and a
    /// rank-deficient `Σ_w` it is not, and a jitter of `1e-14 · trace(S)/p` (then ×100, twice)
    /// is added to its diagonal before giving up with [`PrompError::NotPositiveDefinite`].
    pub fn condition_on_via_points(&self, via_points: &[ViaPoint]) -> Result<ProMP, PrompError> {
        let n = self.dims();
        for (index, via) in via_points.iter().enumerate() {
            via.validate(index, n)?;
        }
        if via_points.is_empty() {
            return Ok(self.clone());
        }
        let m = self.basis().count();
        let size = n * m;
        let p = via_points.len() * n;
        let sigma = self.weight_covariance();
        let mu = self.mean_weights();

        // Basis rows φ(z_j), k × m.
        let phases: Vec<f64> = via_points.iter().map(|v| v.phase).collect();
        let phi = self.basis().phi(&phases);

        // A = Σ Hᵀ (size × p): column j·n + d is Σ[:, block d] φ(z_j).
        let mut a = DMatrix::zeros(size, p);
        for j in 0..via_points.len() {
            let phi_j = phi.row(j).transpose();
            for d in 0..n {
                let column = sigma.columns(d * m, m) * &phi_j;
                a.set_column(j * n + d, &column);
            }
        }

        // S = H A + R and the innovation y* − H μ.
        let mut s = DMatrix::zeros(p, p);
        let mut innovation = DVector::zeros(p);
        for (j, via) in via_points.iter().enumerate() {
            let phi_j = phi.row(j);
            for d in 0..n {
                let r = j * n + d;
                let rows = a.rows(d * m, m);
                for c in 0..p {
                    s[(r, c)] = (phi_j * rows.column(c))[(0, 0)];
                }
                let predicted = (phi_j * mu.rows(d * m, m))[(0, 0)];
                innovation[r] = via.value[d] - predicted;
            }
            match &via.noise {
                ObservationNoise::Variance(v) => {
                    for d in 0..n {
                        s[(j * n + d, j * n + d)] += v;
                    }
                }
                ObservationNoise::Covariance(c) => {
                    let mut block = s.view_mut((j * n, j * n), (n, n));
                    block += c;
                }
            }
        }
        symmetrize(&mut s);

        let cholesky = factorize_with_jitter(s)?;
        let l = cholesky.l_dirty();
        // B = C⁻¹ Aᵀ (p × size) and v = C⁻¹ (y* − H μ).
        let mut b = a.transpose();
        let mut v = innovation;
        if !(l.solve_lower_triangular_mut(&mut b) && l.solve_lower_triangular_mut(&mut v)) {
            return Err(PrompError::NotPositiveDefinite {
                what: "innovation covariance S".into(),
            });
        }
        let mean = mu + b.tr_mul(&v);
        let mut covariance = sigma - b.tr_mul(&b);
        symmetrize(&mut covariance);
        if mean.iter().chain(covariance.iter()).any(|x| !x.is_finite()) {
            return Err(PrompError::NonFinite {
                what: "conditioned weight distribution".into(),
            });
        }
        Ok(self.with_weight_distribution(mean, covariance))
    }

    /// Posterior ProMP given one via-point.
    pub fn condition_on_via_point(&self, via_point: &ViaPoint) -> Result<ProMP, PrompError> {
        self.condition_on_via_points(std::slice::from_ref(via_point))
    }

    /// Posterior ProMP given the final value (phase 1) with isotropic noise `variance`.
    pub fn condition_on_goal(
        &self,
        goal: DVector<f64>,
        variance: f64,
    ) -> Result<ProMP, PrompError> {
        self.condition_on_via_point(&ViaPoint::new(1.0, goal, variance))
    }
}

fn factorize_with_jitter(
    mut s: DMatrix<f64>,
) -> Result<nalgebra::Cholesky<f64, nalgebra::Dyn>, PrompError> {
    let p = s.nrows();
    let base = (s.trace().abs() / p as f64).max(f64::MIN_POSITIVE) * 1e-14;
    let mut jitter = 0.0;
    for attempt in 0..3 {
        if let Some(c) = s.clone().cholesky() {
            return Ok(c);
        }
        let next = base * 100f64.powi(attempt);
        for i in 0..p {
            s[(i, i)] += next - jitter;
        }
        jitter = next;
    }
    s.cholesky().ok_or_else(|| PrompError::NotPositiveDefinite {
        what: "innovation covariance S = Σ*_y + H Σ_w Hᵀ".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::promp::model::{LearnOptions, linspace_phases};

    fn promp() -> ProMP {
        let demos: Vec<DMatrix<f64>> = (0..5)
            .map(|k| {
                DMatrix::from_fn(40, 2, |t, d| {
                    let z = t as f64 / 39.0;
                    let k = k as f64;
                    if d == 0 {
                        (1.0 + 0.1 * k) * (z * 3.0).sin()
                    } else {
                        (2.0 * z).cos() + 0.05 * k * k * z
                    }
                })
            })
            .collect();
        ProMP::learn(&demos, &LearnOptions::default())
            .unwrap()
            .promp
    }

    #[test]
    fn conditioned_mean_reaches_noise_free_goal() {
        let prior = promp();
        let goal = prior.mean_at(1.0) + DVector::from_vec(vec![0.02, -0.03]);
        let posterior = prior.condition_on_goal(goal.clone(), 1e-12).unwrap();
        assert!((posterior.mean_at(1.0) - goal).amax() < 1e-6);
    }

    #[test]
    fn phase_outside_unit_interval_is_refused() {
        let prior = promp();
        let err = prior
            .condition_on_via_point(&ViaPoint::new(1.5, DVector::zeros(2), 1e-5))
            .unwrap_err();
        assert_eq!(err, PrompError::PhaseOutOfRange { phase: 1.5 });
    }

    #[test]
    fn full_covariance_noise_equals_scalar_noise_when_isotropic() {
        let prior = promp();
        let value = prior.mean_at(0.3).add_scalar(0.01);
        let a = prior
            .condition_on_via_point(&ViaPoint::new(0.3, value.clone(), 1e-4))
            .unwrap();
        let b = prior
            .condition_on_via_point(&ViaPoint::with_covariance(
                0.3,
                value,
                DMatrix::identity(2, 2) * 1e-4,
            ))
            .unwrap();
        let phases = linspace_phases(20);
        assert!((a.mean_trajectory(&phases) - b.mean_trajectory(&phases)).amax() < 1e-12);
    }
}
