//! Conditioning a ProMP on via-points (paper eqs. 5–8).
//!
//! With the via-points stacked into `y*` (`p = k·n` values), the observation matrix `H` (rows
//! `Φ(z_j)`), and the block-diagonal noise `R = Σ*_y`:
//! `S = R + H Σ Hᵀ` (innovation covariance), `L = Σ Hᵀ S⁻¹` (eq. 8),
//! `μ̂ = μ + L (y* − H μ)` (eq. 6), `Σ̂ = Σ − L H Σ` (eq. 7); eq. 5 is the Bayes rule they solve.
//! `S` is only `p × p`; it is factorized by Cholesky, `S = C Cᵀ`, and with `B = C⁻¹ H Σ` the
//! update is `μ̂ = μ + Bᵀ C⁻¹ (y* − H μ)`, `Σ̂ = Σ − BᵀB`: no inverse is formed, `Σ̂` is
//! symmetric by construction and the subtracted term is PSD. Conditioning on several
//! via-points at once equals conditioning on them one after the other.
//!
//! Factored form: a learned `Σ_w = U Uᵀ` has rank `r ≤ D − 1` (`D` demonstrations), usually
//! far below `n·m`. With `w = μ + U a`, `a ~ N(0, I_r)`, the update is a regularized
//! least-squares problem in `a` solved by one QR of a `(p + r) × (r + 1)` matrix, and the
//! posterior keeps a factor: `O(p r² + n·m r²)` instead of `O((n·m)² p)` (see
//! `FactoredUpdate`). [`ProMP::condition_on_via_points`] takes it whenever the model has a
//! factor and every via-point's noise is positive definite, the dense update otherwise.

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
    /// Phase `z ∈ [0, 1]`.
    pub phase: f64,
    /// Observed value `y*` (length `n`).
    pub value: DVector<f64>,
    /// Noise `Σ*_y`.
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
    /// Models with a factor `Σ_w = U Uᵀ` and positive definite via-point noise are updated in
    /// the factor's `r`-dimensional space (see the module documentation); the posterior is factored
    /// too. Otherwise the dense update runs: the innovation covariance `S` must be positive
    /// definite; with zero noise and a rank-deficient `Σ_w` it is not, and a jitter of
    /// `1e-14 · trace(S)/p` (then ×100, twice) is added to its diagonal before giving up with
    /// [`PrompError::NotPositiveDefinite`].
    pub fn condition_on_via_points(&self, via_points: &[ViaPoint]) -> Result<ProMP, PrompError> {
        if via_points.is_empty() {
            return Ok(self.clone());
        }
        if let Some((factor, update)) = self.factored_update(via_points)? {
            // Σ̂ = U K Uᵀ = U' U'ᵀ with U' = U T⁻¹ (K = (TᵀT)⁻¹).
            let mean = self.factored_mean(factor, &update);
            let posterior = right_solve_upper_triangular(factor, &update.triangle);
            return Ok(self.with_factored_weight_distribution(mean, posterior));
        }
        let gain = self.innovation_factor(via_points)?;
        let (b, v) = (&gain.whitened_cross_covariance, &gain.whitened_innovation);
        // μ̂ = μ + Bᵀ v (eq. 6).
        let mut mean = self.mean_weights().clone();
        mean.gemv_tr(1.0, b, v, 1.0);
        // Σ̂ = Σ − BᵀB (eq. 7); the product goes through the blocked GEMM kernel.
        let mut covariance = self.weight_covariance().clone();
        covariance.gemm(-1.0, &b.transpose(), b, 1.0);
        symmetrize(&mut covariance);
        if mean.iter().chain(covariance.iter()).any(|x| !x.is_finite()) {
            return Err(PrompError::NonFinite {
                what: "conditioned weight distribution".into(),
            });
        }
        Ok(self.with_weight_distribution(mean, covariance))
    }

    /// Only the posterior mean weights `μ̂` of [`ProMP::condition_on_via_points`]:
    /// `μ̂ = μ + A S⁻¹ (y* − H μ)` with `A = Σ Hᵀ`, by one Cholesky solve with a vector
    /// right-hand side, skipping the `O((nm)² p)` covariance update and the `O(p² nm)`
    /// whitening of `A` (or the factored update without its posterior factor): for
    /// replanning loops that only replay the mean.
    pub fn conditioned_mean_weights(
        &self,
        via_points: &[ViaPoint],
    ) -> Result<DVector<f64>, PrompError> {
        if via_points.is_empty() {
            return Ok(self.mean_weights().clone());
        }
        if let Some((factor, update)) = self.factored_update(via_points)? {
            return Ok(self.factored_mean(factor, &update));
        }
        let mut mean = self.mean_weights().clone();
        let system = self.innovation_system(via_points)?;
        let cholesky = factorize_with_jitter(system.innovation_covariance)?;
        let gain_input = cholesky.solve(&system.innovation); // S⁻¹ (y* − H μ)
        mean.gemv_tr(1.0, &system.cross_covariance_t, &gain_input, 1.0);
        Ok(mean)
    }

    /// `μ̂ = μ + U a*`.
    fn factored_mean(&self, factor: &DMatrix<f64>, update: &FactoredUpdate) -> DVector<f64> {
        let mut mean = self.mean_weights().clone();
        mean.gemv(1.0, factor, &update.latent_mean, 1.0);
        mean
    }

    /// The factor `U` and the factored update for the via-points (validated), or `None` when
    /// the model has no factor, a via-point's noise is not positive definite, or the whitened
    /// system overflows (the dense path handles those). With `T` and `a*` finite, `U T⁻¹` and
    /// `U a*` are too: `‖T⁻¹‖ ≤ 1`.
    fn factored_update(
        &self,
        via_points: &[ViaPoint],
    ) -> Result<Option<(&DMatrix<f64>, FactoredUpdate)>, PrompError> {
        let n = self.dims();
        for (index, via) in via_points.iter().enumerate() {
            via.validate(index, n)?;
        }
        let Some(factor) = self.weight_covariance_factor() else {
            return Ok(None);
        };
        let Some(whitening) = noise_whitening(via_points) else {
            return Ok(None);
        };
        let k = via_points.len();
        let phases: Vec<f64> = via_points.iter().map(|v| v.phase).collect();
        let phi = self.basis().phi(&phases);
        let mut system = self.factored_system(factor, &phi, |d, j| via_points[j].value[d]);
        whiten_rows(&mut system, &whitening, n, k);
        let update = solve_regularized_least_squares(system, factor.ncols());
        Ok(update.is_finite().then_some((factor, update)))
    }

    /// `Aᵀ = H Σ`, `S = H Σ Hᵀ + R` and `y* − H μ` for the via-points, validated.
    ///
    /// The stacked observation index is dimension-major, `d·k + j` for dimension `d` of
    /// via-point `j`, so that `A = Σ Hᵀ` and `S = H A` are built from `n` dense products with
    /// the `k × m` basis matrix `Φ` each.
    fn innovation_system(&self, via_points: &[ViaPoint]) -> Result<InnovationSystem, PrompError> {
        let n = self.dims();
        for (index, via) in via_points.iter().enumerate() {
            via.validate(index, n)?;
        }
        let m = self.basis().count();
        let k = via_points.len();
        let p = n * k;
        let mu = self.mean_weights();
        let phases: Vec<f64> = via_points.iter().map(|v| v.phase).collect();
        let phi = self.basis().phi(&phases);
        let (cross_covariance_t, mut s) = self.project_covariance(&phi);
        for (j, via) in via_points.iter().enumerate() {
            match &via.noise {
                ObservationNoise::Variance(v) => {
                    for d in 0..n {
                        s[(d * k + j, d * k + j)] += v;
                    }
                }
                ObservationNoise::Covariance(c) => {
                    for d in 0..n {
                        for e in 0..n {
                            s[(d * k + j, e * k + j)] += c[(d, e)];
                        }
                    }
                }
            }
        }
        symmetrize(&mut s);
        // Innovation y* − H μ.
        let mut innovation = DVector::zeros(p);
        for d in 0..n {
            let predicted = &phi * mu.rows(d * m, m);
            for (j, via) in via_points.iter().enumerate() {
                innovation[d * k + j] = via.value[d] - predicted[j];
            }
        }

        Ok(InnovationSystem {
            cross_covariance_t,
            innovation_covariance: s,
            innovation,
        })
    }

    /// `B = C⁻¹ H Σ` and `v = C⁻¹ (y* − H μ)` with `S = C Cᵀ`.
    fn innovation_factor(&self, via_points: &[ViaPoint]) -> Result<InnovationFactor, PrompError> {
        let system = self.innovation_system(via_points)?;
        let cholesky = factorize_with_jitter(system.innovation_covariance)?;
        let l = cholesky.l_dirty();
        let mut b = system.cross_covariance_t;
        let mut v = system.innovation;
        if !(solve_lower_triangular_blocked(l, &mut b) && l.solve_lower_triangular_mut(&mut v)) {
            return Err(PrompError::NotPositiveDefinite {
                what: "innovation covariance S".into(),
            });
        }
        Ok(InnovationFactor {
            whitened_cross_covariance: b,
            whitened_innovation: v,
        })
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

/// The linear system of one conditioning step.
struct InnovationSystem {
    /// `Aᵀ = H Σ` (`p × nm`).
    cross_covariance_t: DMatrix<f64>,
    /// `S = H Σ Hᵀ + R` (`p × p`).
    innovation_covariance: DMatrix<f64>,
    /// `y* − H μ` (`p`).
    innovation: DVector<f64>,
}

/// The Cholesky-whitened quantities of one conditioning step.
struct InnovationFactor {
    /// `B = C⁻¹ H Σ` (`p × nm`).
    whitened_cross_covariance: DMatrix<f64>,
    /// `v = C⁻¹ (y* − H μ)` (`p`).
    whitened_innovation: DVector<f64>,
}

/// The factored update (prior `w = μ + U a`, `a ~ N(0, I_r)`, observations
/// `y* − H μ = G a + ε`, `G = H U`, `ε ~ N(0, R)`): the posterior of `a` is
/// `N(a*, (TᵀT)⁻¹)` with `TᵀT = I + Gᵀ R⁻¹ G` and `a* = argmin ‖R^{-1/2}(G a − (y* − H μ))‖² +
/// ‖a‖²`, both from one Householder QR of the whitened, regularized system
/// `[R^{-1/2} G, R^{-1/2}(y* − H μ); I, 0]`. Equal to eqs. 6–7 (Woodbury), with no inverse
/// and no product `Gᵀ R⁻¹ G` formed: the QR stays accurate as the noise goes to 0 (its
/// condition number grows like `1/σ`, not `1/σ²`), and `T` is invertible (singular values ≥ 1).
pub(crate) struct FactoredUpdate {
    /// `T` (`r × r`, upper triangular).
    pub(crate) triangle: DMatrix<f64>,
    /// `a* = T⁻¹ c` (`r`).
    pub(crate) latent_mean: DVector<f64>,
    /// `min ‖…‖² = (y* − H μ)ᵀ (G Gᵀ + R)⁻¹ (y* − H μ)`, the squared Mahalanobis distance of
    /// the observations under the predictive distribution.
    pub(crate) residual_squared: f64,
}

impl FactoredUpdate {
    /// Whether `T` and `a*` are finite (false after an overflow of the whitened system, e.g.
    /// for a noise variance near the smallest normal number; the dense path then runs).
    pub(crate) fn is_finite(&self) -> bool {
        self.triangle
            .iter()
            .chain(&self.latent_mean)
            .all(|v| v.is_finite())
            && self.residual_squared.is_finite()
    }
}

/// Whitening `R^{-1/2}` of one via-point's noise.
#[derive(Clone)]
pub(crate) enum NoiseWhitening {
    /// `1/σ` for `σ² I`.
    Scale(f64),
    /// The Cholesky factor `L` of a full covariance `L Lᵀ`.
    Cholesky(DMatrix<f64>),
}

/// The whitening of each via-point's noise, or `None` if one is not positive definite.
fn noise_whitening(via_points: &[ViaPoint]) -> Option<Vec<NoiseWhitening>> {
    via_points
        .iter()
        .map(|via| match &via.noise {
            ObservationNoise::Variance(v) if *v > 0.0 => {
                Some(NoiseWhitening::Scale(1.0 / v.sqrt()))
            }
            ObservationNoise::Variance(_) => None,
            ObservationNoise::Covariance(c) => c
                .clone()
                .cholesky()
                .map(|l| NoiseWhitening::Cholesky(l.unpack())),
        })
        .collect()
}

/// Applies `R^{-1/2}` to the first `n·k` rows (dimension-major, `d·k + j`) of `system`.
pub(crate) fn whiten_rows(
    system: &mut DMatrix<f64>,
    whitening: &[NoiseWhitening],
    n: usize,
    k: usize,
) {
    for (j, w) in whitening.iter().enumerate() {
        match w {
            NoiseWhitening::Scale(s) => {
                for d in 0..n {
                    system.row_mut(d * k + j).scale_mut(*s);
                }
            }
            NoiseWhitening::Cholesky(l) => {
                let mut rows = DMatrix::from_fn(n, system.ncols(), |d, c| system[(d * k + j, c)]);
                l.solve_lower_triangular_unchecked_mut(&mut rows);
                for d in 0..n {
                    system.row_mut(d * k + j).copy_from(&rows.row(d));
                }
            }
        }
    }
}

/// Completes `system = [W G, W e; 0, 0]` (`p + r` rows, `r + 1` columns, the last `r` rows
/// zero) with the identity block and solves the regularized least-squares problem by QR.
pub(crate) fn solve_regularized_least_squares(
    mut system: DMatrix<f64>,
    r: usize,
) -> FactoredUpdate {
    let rows = system.nrows();
    let p = rows - r;
    for i in 0..r {
        system[(p + i, i)] = 1.0;
    }
    // Householder QR, column by column on contiguous column slices. Before step j the
    // identity rows p + j + 1.. are still zero in columns j..r (fill-in only reaches the rows
    // of the identity's earlier columns), so reflection j spans rows j..=p + j only.
    let data = system.as_mut_slice();
    let mut reflector = vec![0.0; rows];
    for j in 0..r {
        let end = p + j + 1;
        let (head, tail) = data.split_at_mut((j + 1) * rows);
        let column = &mut head[j * rows + j..j * rows + end];
        let norm = dot(column, column).sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if column[0] > 0.0 { -norm } else { norm };
        let v = &mut reflector[..end - j];
        v.copy_from_slice(column);
        v[0] -= alpha;
        let v_norm_squared = 2.0 * norm * (norm + column[0].abs());
        column[0] = alpha;
        for c in 0..(r - j) {
            let target = &mut tail[c * rows + j..c * rows + end];
            let factor = 2.0 * dot(v, target) / v_norm_squared;
            for (t, vi) in target.iter_mut().zip(v.iter()) {
                *t -= factor * vi;
            }
        }
    }
    let residual = &data[r * rows + r..];
    let residual_squared = dot(residual, residual);
    let triangle = DMatrix::from_fn(r, r, |i, j| if i <= j { system[(i, j)] } else { 0.0 });
    let mut latent_mean = DVector::from_fn(r, |i, _| system[(i, r)]);
    // T has singular values ≥ 1 (its Gram matrix is I + Gᵀ R⁻¹ G): the solve cannot fail.
    triangle.solve_upper_triangular_unchecked_mut(&mut latent_mean);
    FactoredUpdate {
        triangle,
        latent_mean,
        residual_squared,
    }
}

/// `aᵀ b` with `LANES` partial sums: independent chains the compiler turns into vector
/// registers, instead of one chain bound by the latency of each addition.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const LANES: usize = 16;
    let mut partial = [0.0; LANES];
    let (chunks_a, chunks_b) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = chunks_a
        .remainder()
        .iter()
        .zip(chunks_b.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in chunks_a.zip(chunks_b) {
        for l in 0..LANES {
            partial[l] += x[l] * y[l];
        }
    }
    partial.iter().sum::<f64>() + tail
}

/// `U T⁻¹` for upper-triangular `T` (`r × r`), by blocks of columns: for each block, one
/// GEMM subtracts the solved columns' contribution, `X_b = U_b − X_{<b} T_{<b,b}`, then
/// substitution within the block, `X[:, j] = (X[:, j] − Σ_{b≤i<j} T_ij X[:, i]) / T_jj`.
pub(crate) fn right_solve_upper_triangular(u: &DMatrix<f64>, t: &DMatrix<f64>) -> DMatrix<f64> {
    const BLOCK: usize = 8;
    let mut x = u.clone();
    let (rows, r) = (x.nrows(), t.ncols());
    let mut start = 0;
    while start < r {
        let size = BLOCK.min(r - start);
        if start > 0 {
            let (solved, mut block) = x.columns_range_pair_mut(0..start, start..start + size);
            block.gemm(-1.0, &solved, &t.view((0, start), (start, size)), 1.0);
        }
        let data = x.as_mut_slice();
        for j in start..start + size {
            let (solved, rest) = data.split_at_mut(j * rows);
            let column = &mut rest[..rows];
            for i in start..j {
                let coefficient = t[(i, j)];
                for (c, s) in column.iter_mut().zip(&solved[i * rows..(i + 1) * rows]) {
                    *c -= coefficient * s;
                }
            }
            let pivot = 1.0 / t[(j, j)];
            column.iter_mut().for_each(|c| *c *= pivot);
        }
        start += size;
    }
    x
}

/// Solves `L X = B` in place for lower-triangular `L` (its upper part is ignored), by blocks
/// of rows: substitution within each diagonal block, then one GEMM update of the rows below
/// (the level-3 form of forward substitution; several times faster than column-by-column
/// substitution for the `p × nm` right-hand side of conditioning). `false` on a zero pivot.
fn solve_lower_triangular_blocked(l: &DMatrix<f64>, b: &mut DMatrix<f64>) -> bool {
    const BLOCK: usize = 16;
    let p = l.nrows();
    let mut start = 0;
    while start < p {
        let size = BLOCK.min(p - start);
        let diagonal = l.view((start, start), (size, size));
        if !diagonal.solve_lower_triangular_mut(&mut b.rows_mut(start, size)) {
            return false;
        }
        let below = p - start - size;
        if below > 0 {
            let (solved, mut rest) = b.rows_range_pair_mut(start..start + size, start + size..);
            rest.gemm(
                -1.0,
                &l.view((start + size, start), (below, size)),
                &solved,
                1.0,
            );
        }
        start += size;
    }
    true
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
    fn added_weight_variance_lets_conditioning_leave_the_demonstrations_span() {
        // Two demonstrations: Σ_w has rank 1, so a 2-D via-point off that line is unreachable.
        let demos: Vec<DMatrix<f64>> = (0..2)
            .map(|k| {
                DMatrix::from_fn(30, 2, |t, d| {
                    (t as f64 / 29.0) * (1.0 + k as f64 + d as f64)
                })
            })
            .collect();
        let prior = ProMP::learn(&demos, &LearnOptions::default())
            .unwrap()
            .promp;
        let target = prior.mean_at(0.5) + DVector::from_vec(vec![0.1, -0.1]);
        let via = ViaPoint::new(0.5, target.clone(), 1e-10);
        let miss = (prior.condition_on_via_point(&via).unwrap().mean_at(0.5) - &target).amax();
        assert!(miss > 1e-2, "rank-1 prior reached the point: {miss}");
        let widened = prior.with_added_weight_variance(1e-4).unwrap();
        let hit = (widened.condition_on_via_point(&via).unwrap().mean_at(0.5) - &target).amax();
        assert!(hit < 1e-5, "{hit}");
    }

    #[test]
    fn zero_noise_conditioning_is_exact_and_finite() {
        // More constraints (3 × 2) than the rank of Σ_w (4 demonstrations → 3), all consistent:
        // S is singular without noise, the jitter fallback keeps the update finite and exact.
        let learned = ProMP::learn(
            &(0..4)
                .map(|k| {
                    DMatrix::from_fn(40, 2, |t, d| {
                        let z = t as f64 / 39.0;
                        (1.0 + 0.2 * k as f64) * (2.0 * z + d as f64).sin() + 0.1 * (k * k) as f64
                    })
                })
                .collect::<Vec<_>>(),
            &LearnOptions::default(),
        )
        .unwrap();
        let prior = &learned.promp;
        let w = &learned.demonstration_weights[2];
        let m = prior.basis().count();
        let value_at = |z: f64| {
            let phi = prior.basis().values(z);
            DVector::from_fn(2, |d, _| (0..m).map(|i| phi[i] * w[d * m + i]).sum())
        };
        let via: Vec<ViaPoint> = [0.0, 0.5, 1.0]
            .iter()
            .map(|&z| ViaPoint::new(z, value_at(z), 0.0))
            .collect();
        let posterior = prior.condition_on_via_points(&via).unwrap();
        for v in &via {
            assert!((posterior.mean_at(v.phase) - &v.value).amax() < 1e-8);
        }
    }

    #[test]
    fn mean_only_update_equals_full_update() {
        let prior = promp();
        let via = vec![
            ViaPoint::new(0.2, prior.mean_at(0.2).add_scalar(0.05), 1e-6),
            ViaPoint::new(1.0, prior.mean_at(1.0).add_scalar(-0.02), 1e-6),
        ];
        let full = prior.condition_on_via_points(&via).unwrap();
        let mean = prior.conditioned_mean_weights(&via).unwrap();
        let scale = full.mean_weights().amax();
        assert!((mean - full.mean_weights()).amax() < 1e-12 * scale);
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
