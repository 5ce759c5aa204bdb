//! The ProMP weight distribution and its learning from demonstrations (paper eqs. 1–3).
//!
//! A trajectory of `n` dimensions is `y(z) = Φ(z) w + ε` with `w ~ N(μ_w, Σ_w)` (paper eq. 1),
//! `Φ(z)` block-diagonal with the same `m` basis functions per dimension; weights are stored
//! dimension-major, `w[d * m + i]`, and `Σ_w` is the full `nm × nm` cross-dimension covariance.

use std::sync::OnceLock;

use nalgebra::{DMatrix, DMatrixView, DVector, Dyn};

use super::basis::Basis;
use super::error::PrompError;

/// Ridge factor λ of paper eq. 2.
pub const DEFAULT_RIDGE: f64 = 1e-12;

/// Sample period assumed for demonstrations without timestamps (IHMC's CSV files have none).
pub const DEFAULT_SAMPLE_PERIOD: f64 = 0.1;

/// Relative tolerance on `Σ_w`'s symmetry and smallest eigenvalue accepted by
/// [`ProMP::from_weight_distribution`].
pub const COVARIANCE_TOLERANCE: f64 = 1e-9;

/// How demonstrations of different lengths are put on a common phase axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PhaseAlignment {
    /// DESIGN §5.1 and IHMC (the default): resample every demonstration by linear
    /// interpolation in phase to the mean length, then fit at `linspace(0, 1, mean length)`.
    #[default]
    ResampleToMeanLength,
    /// movement_primitives: fit each demonstration at its own phases `linspace(0, 1, T_i)`.
    OwnPhases,
}

/// Parameters of [`ProMP::learn`].
#[derive(Debug, Clone, PartialEq)]
pub struct LearnOptions {
    /// Basis shared by all dimensions.
    pub basis: Basis,
    /// Ridge factor λ (paper eq. 2).
    pub ridge: f64,
    /// Resampling to the mean length (default) or fitting at each demonstration's phases.
    pub alignment: PhaseAlignment,
    /// Seconds between samples of the demonstrations.
    pub sample_period: f64,
}

impl Default for LearnOptions {
    fn default() -> Self {
        Self {
            basis: Basis::default(),
            ridge: DEFAULT_RIDGE,
            alignment: PhaseAlignment::default(),
            sample_period: DEFAULT_SAMPLE_PERIOD,
        }
    }
}

/// A learned ProMP together with the per-demonstration weights `w_i` of paper eq. 2.
#[derive(Debug, Clone, PartialEq)]
pub struct Learned {
    /// The learned weight distribution.
    pub promp: ProMP,
    /// `w_i` of each demonstration, in input order (dimension-major).
    pub demonstration_weights: Vec<DVector<f64>>,
}

/// A probabilistic movement primitive: the Gaussian `N(μ_w, Σ_w)` over basis weights, its
/// basis, and the timing of the demonstrations it came from.
///
/// A learned `Σ_w` has rank at most `D − 1` for `D` demonstrations, usually far below `n·m`;
/// the model then also keeps a factor `U` (`n·m × r`, `Σ_w = U Uᵀ`) and conditions,
/// recognizes and scores in the `r`-dimensional space of its columns (see
/// [`ProMP::weight_covariance_factor`]). The posterior of a factored model is factored too
/// and forms its dense `Σ_w` only when [`ProMP::weight_covariance`] is first called.
#[derive(Debug, Clone)]
pub struct ProMP {
    basis: Basis,
    dims: usize,
    mean_weights: DVector<f64>,
    covariance: WeightCovariance,
    mean_length: usize,
    sample_period: f64,
}

/// `Σ_w` as a dense matrix, a factor `U` with `Σ_w = U Uᵀ`, or both. At least one is present:
/// `dense` is initialized whenever `factor` is `None`.
#[derive(Debug, Clone)]
struct WeightCovariance {
    factor: Option<DMatrix<f64>>,
    dense: OnceLock<DMatrix<f64>>,
}

impl WeightCovariance {
    fn dense(covariance: DMatrix<f64>) -> Self {
        Self {
            factor: None,
            dense: OnceLock::from(covariance),
        }
    }

    fn factored(factor: DMatrix<f64>) -> Self {
        Self {
            factor: Some(factor),
            dense: OnceLock::new(),
        }
    }

    fn get(&self) -> &DMatrix<f64> {
        self.dense.get_or_init(|| {
            // Invariant: `dense` is only uninitialized when a factor is present.
            let factor = self
                .factor
                .as_ref()
                .expect("Σ_w has a dense form or a factor");
            let mut covariance = factor * factor.transpose();
            symmetrize(&mut covariance);
            covariance
        })
    }
}

impl PartialEq for ProMP {
    /// Equal basis, timing, `μ_w`, `Σ_w` and factor (forms the dense `Σ_w` of both).
    fn eq(&self, other: &Self) -> bool {
        self.basis == other.basis
            && self.dims == other.dims
            && self.mean_length == other.mean_length
            && self.sample_period == other.sample_period
            && self.mean_weights == other.mean_weights
            && self.covariance.factor == other.covariance.factor
            && self.weight_covariance() == other.weight_covariance()
    }
}

/// `linspace(0, 1, len)`: the phase of each sample of a trajectory of `len` samples
/// (`[0]` for a single sample).
pub fn linspace_phases(len: usize) -> Vec<f64> {
    match len {
        0 => Vec::new(),
        1 => vec![0.0],
        _ => (0..len).map(|j| j as f64 / (len - 1) as f64).collect(),
    }
}

/// Resamples the rows of `values` (samples at `linspace(0, 1, T)`) to `len` samples at
/// `linspace(0, 1, len)` by linear interpolation in phase. `values` needs ≥ 2 rows.
pub fn resample_linear(values: &DMatrix<f64>, len: usize) -> DMatrix<f64> {
    let rows = values.nrows();
    let mut out = DMatrix::zeros(len, values.ncols());
    for (k, z) in linspace_phases(len).into_iter().enumerate() {
        let position = z * (rows - 1) as f64;
        let lower = (position.floor() as usize).min(rows - 2);
        let fraction = position - lower as f64;
        for d in 0..values.ncols() {
            out[(k, d)] = (1.0 - fraction) * values[(lower, d)] + fraction * values[(lower + 1, d)];
        }
    }
    out
}

/// Ridge-regression weights of one demonstration, paper eq. 2:
/// `w = (ΦᵀΦ + λI)⁻¹ Φᵀ ξ`, per dimension, by a Cholesky solve (no inverse formed).
/// `values` is `T × n` with row `t` observed at `phases[t]`; returns `w[d * m + i]`.
pub fn fit_weights(
    basis: &Basis,
    phases: &[f64],
    values: &DMatrix<f64>,
    ridge: f64,
) -> Result<DVector<f64>, PrompError> {
    if phases.len() != values.nrows() {
        return Err(PrompError::InvalidArgument {
            what: "phases".into(),
            reason: format!("{} phases for {} samples", phases.len(), values.nrows()),
        });
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(PrompError::InvalidArgument {
            what: "ridge".into(),
            reason: format!("{ridge} must be finite and ≥ 0"),
        });
    }
    let phi = basis.phi(phases);
    let mut gram = phi.tr_mul(&phi);
    for i in 0..gram.nrows() {
        gram[(i, i)] += ridge;
    }
    let rhs = phi.tr_mul(values); // m × n
    let cholesky = gram
        .cholesky()
        .ok_or_else(|| PrompError::NotPositiveDefinite {
            what: "ΦᵀΦ + λI (too few samples for the basis; raise the ridge factor)".into(),
        })?;
    let w = cholesky.solve(&rhs); // m × n, column d = weights of dimension d
    // Column-major storage of the m × n solution is exactly the dimension-major layout.
    Ok(DVector::from_column_slice(w.as_slice()))
}

impl ProMP {
    /// Learns a ProMP from demonstrations (`T_i × n` matrices, one sample per row, each
    /// spanning phase 0 to 1): per-demonstration ridge weights (paper eq. 2), then the
    /// maximum-likelihood mean and covariance with `1/D` (paper eq. 3). The mean length is the
    /// rounded mean of the `T_i`.
    pub fn learn(
        demonstrations: &[DMatrix<f64>],
        options: &LearnOptions,
    ) -> Result<Learned, PrompError> {
        let first = demonstrations.first().ok_or(PrompError::NoDemonstrations)?;
        let dims = first.ncols();
        if dims == 0 {
            return Err(PrompError::DimensionMismatch {
                index: 0,
                expected: 1,
                got: 0,
            });
        }
        if !(options.sample_period.is_finite() && options.sample_period > 0.0) {
            return Err(PrompError::InvalidArgument {
                what: "sample period".into(),
                reason: format!("{} must be finite and positive", options.sample_period),
            });
        }
        for (index, demo) in demonstrations.iter().enumerate() {
            if demo.ncols() != dims {
                return Err(PrompError::DimensionMismatch {
                    index,
                    expected: dims,
                    got: demo.ncols(),
                });
            }
            if demo.nrows() < 2 {
                return Err(PrompError::DemonstrationTooShort {
                    index,
                    samples: demo.nrows(),
                });
            }
            if demo.iter().any(|v| !v.is_finite()) {
                return Err(PrompError::NonFinite {
                    what: format!("demonstration {index}"),
                });
            }
        }
        let total: usize = demonstrations.iter().map(|d| d.nrows()).sum();
        let mean_length = (total as f64 / demonstrations.len() as f64).round() as usize;

        let basis = &options.basis;
        let demonstration_weights = match options.alignment {
            PhaseAlignment::ResampleToMeanLength => {
                let phases = linspace_phases(mean_length);
                demonstrations
                    .iter()
                    .map(|demo| {
                        fit_weights(
                            basis,
                            &phases,
                            &resample_linear(demo, mean_length),
                            options.ridge,
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()?
            }
            PhaseAlignment::OwnPhases => demonstrations
                .iter()
                .map(|demo| fit_weights(basis, &linspace_phases(demo.nrows()), demo, options.ridge))
                .collect::<Result<Vec<_>, _>>()?,
        };

        let (mean_weights, weight_covariance) = weight_statistics(&demonstration_weights);
        let mut covariance = WeightCovariance::dense(weight_covariance);
        // Σ_w = U Uᵀ with the columns of U the centred weights over √D (paper eq. 3), kept
        // when at most half as wide as Σ_w: the factored updates cost O((p + n·m) D²) against
        // O((n·m)² p) dense, a clear gain only while D is well below n·m.
        let size = mean_weights.len();
        let count = demonstration_weights.len();
        if 2 * count <= size {
            let scale = 1.0 / (count as f64).sqrt();
            covariance.factor = Some(DMatrix::from_fn(size, count, |i, j| {
                (demonstration_weights[j][i] - mean_weights[i]) * scale
            }));
        }
        Ok(Learned {
            promp: Self {
                basis: basis.clone(),
                dims,
                mean_weights,
                covariance,
                mean_length,
                sample_period: options.sample_period,
            },
            demonstration_weights,
        })
    }

    /// A ProMP from an explicit weight distribution, validated: sizes `n·m`, finite numbers,
    /// `Σ_w` symmetric and positive semi-definite within [`COVARIANCE_TOLERANCE`] (relative to
    /// its largest diagonal entry), `mean_length ≥ 2`, positive sample period.
    /// The stored covariance is the exact symmetric part of the one given.
    pub fn from_weight_distribution(
        basis: Basis,
        dims: usize,
        mean_weights: DVector<f64>,
        weight_covariance: DMatrix<f64>,
        mean_length: usize,
        sample_period: f64,
    ) -> Result<Self, PrompError> {
        let invalid = |field: &str, reason: String| {
            Err(PrompError::InvalidModel {
                field: field.into(),
                reason,
            })
        };
        let size = dims * basis.count();
        if dims == 0 {
            return invalid("dims", "must be at least 1".into());
        }
        if mean_weights.len() != size {
            return invalid(
                "mean_weights",
                format!(
                    "{} entries, expected dims × basis count = {dims} × {} = {size}",
                    mean_weights.len(),
                    basis.count()
                ),
            );
        }
        if weight_covariance.shape() != (size, size) {
            return invalid(
                "weight_covariance",
                format!(
                    "{} × {}, expected {size} × {size}",
                    weight_covariance.nrows(),
                    weight_covariance.ncols()
                ),
            );
        }
        if mean_weights.iter().any(|v| !v.is_finite()) {
            return invalid("mean_weights", "non-finite entry".into());
        }
        if weight_covariance.iter().any(|v| !v.is_finite()) {
            return invalid("weight_covariance", "non-finite entry".into());
        }
        if mean_length < 2 {
            return invalid("mean_length", format!("{mean_length} must be at least 2"));
        }
        if !(sample_period.is_finite() && sample_period > 0.0) {
            return invalid(
                "sample_period",
                format!("{sample_period} must be finite and positive"),
            );
        }
        let scale = weight_covariance
            .diagonal()
            .iter()
            .fold(0.0_f64, |a, &b| a.max(b.abs()))
            .max(f64::MIN_POSITIVE);
        let asymmetry = (&weight_covariance - weight_covariance.transpose()).amax();
        if asymmetry > COVARIANCE_TOLERANCE * scale {
            return invalid(
                "weight_covariance",
                format!("not symmetric (largest |Σ - Σᵀ| = {asymmetry:e})"),
            );
        }
        let symmetric = symmetric_part(&weight_covariance);
        let smallest = symmetric
            .clone()
            .symmetric_eigenvalues()
            .iter()
            .fold(f64::INFINITY, |a, &b| a.min(b));
        if smallest < -COVARIANCE_TOLERANCE * scale {
            return invalid(
                "weight_covariance",
                format!("not positive semi-definite (smallest eigenvalue {smallest:e})"),
            );
        }
        Ok(Self {
            basis,
            dims,
            mean_weights,
            covariance: WeightCovariance::dense(symmetric),
            mean_length,
            sample_period,
        })
    }

    /// Adds the factor `U` (`n·m × r`, `r < n·m`) of this model's `Σ_w = U Uᵀ`, checked:
    /// finite, and `U Uᵀ` equal to `Σ_w` within [`COVARIANCE_TOLERANCE`] relative to the
    /// largest diagonal entry. Errors name the field `weight_covariance_factor`.
    pub fn with_weight_covariance_factor(&self, factor: DMatrix<f64>) -> Result<Self, PrompError> {
        let invalid = |reason: String| {
            Err(PrompError::InvalidModel {
                field: "weight_covariance_factor".into(),
                reason,
            })
        };
        let size = self.mean_weights.len();
        if factor.nrows() != size || factor.ncols() == 0 || factor.ncols() >= size {
            return invalid(format!(
                "{} × {}, expected {size} rows and 1 to {} columns",
                factor.nrows(),
                factor.ncols(),
                size - 1
            ));
        }
        if factor.iter().any(|v| !v.is_finite()) {
            return invalid("non-finite entry".into());
        }
        let covariance = self.weight_covariance();
        let scale = covariance
            .diagonal()
            .iter()
            .fold(0.0_f64, |a, &b| a.max(b.abs()))
            .max(f64::MIN_POSITIVE);
        let gap = (&factor * factor.transpose() - covariance).amax();
        if gap > COVARIANCE_TOLERANCE * scale {
            return invalid(format!(
                "U Uᵀ differs from weight_covariance by up to {gap:e}"
            ));
        }
        let mut model = self.clone();
        model.covariance.factor = Some(factor);
        Ok(model)
    }

    /// The basis shared by all dimensions.
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// Number of trajectory dimensions `n`.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// `μ_w`, length `n·m`, dimension-major.
    pub fn mean_weights(&self) -> &DVector<f64> {
        &self.mean_weights
    }

    /// `Σ_w`, `n·m × n·m`, symmetric PSD (formed from the factor on first use for
    /// posteriors of factored models).
    pub fn weight_covariance(&self) -> &DMatrix<f64> {
        self.covariance.get()
    }

    /// `U` (`n·m × r`, `r < n·m`) with `Σ_w = U Uᵀ`, when the model has one: models learned
    /// from at most `n·m / 2` demonstrations, their posteriors, and model files that store it.
    pub fn weight_covariance_factor(&self) -> Option<&DMatrix<f64>> {
        self.covariance.factor.as_ref()
    }

    /// Mean number of samples of the demonstrations.
    pub fn mean_length(&self) -> usize {
        self.mean_length
    }

    /// Seconds between samples.
    pub fn sample_period(&self) -> f64 {
        self.sample_period
    }

    /// Seconds from phase 0 to phase 1 at the demonstrated pace: `(mean_length − 1) ×
    /// sample_period`, since sample `j` of `T` sits at phase `j / (T − 1)`.
    pub fn mean_duration(&self) -> f64 {
        (self.mean_length - 1) as f64 * self.sample_period
    }

    /// Mean `Φ(z) μ_w` at one phase.
    pub fn mean_at(&self, z: f64) -> DVector<f64> {
        let phi = self.basis.values(z);
        let m = self.basis.count();
        DVector::from_fn(self.dims, |d, _| {
            phi.iter()
                .zip(&self.mean_weights.as_slice()[d * m..(d + 1) * m])
                .map(|(a, b)| a * b)
                .sum()
        })
    }

    /// Mean `Φ(z) μ_w` into `out` (length `n`) without allocating, for per-tick playback;
    /// `basis_scratch` must hold `m` values.
    pub fn mean_at_into(&self, z: f64, basis_scratch: &mut [f64], out: &mut [f64]) {
        let m = self.basis.count();
        self.basis.values_into(z, basis_scratch);
        for (d, o) in out.iter_mut().enumerate() {
            *o = basis_scratch
                .iter()
                .zip(&self.mean_weights.as_slice()[d * m..(d + 1) * m])
                .map(|(a, b)| a * b)
                .sum();
        }
    }

    /// Covariance `Φ(z) Σ_w Φ(z)ᵀ` (`n × n`) of the trajectory at one phase.
    pub fn covariance_at(&self, z: f64) -> DMatrix<f64> {
        let (_, covariance) = self.predictive_distribution(&[z]);
        covariance
    }

    /// Mean trajectory, `T × n`, row `t` at `phases[t]`.
    pub fn mean_trajectory(&self, phases: &[f64]) -> DMatrix<f64> {
        let phi = self.basis.phi(phases);
        let m = self.basis.count();
        let weights = DMatrix::from_column_slice(m, self.dims, self.mean_weights.as_slice());
        phi * weights
    }

    /// Derivative of the mean trajectory with respect to phase, `dΦ/dz μ_w`, `T × n`.
    /// Divide by the duration (in seconds) for a velocity.
    pub fn mean_phase_velocity(&self, phases: &[f64]) -> DMatrix<f64> {
        let dphi = self.basis.phi_derivative(phases);
        let m = self.basis.count();
        let weights = DMatrix::from_column_slice(m, self.dims, self.mean_weights.as_slice());
        dphi * weights
    }

    /// Standard deviation of each dimension at each phase, `T × n`.
    pub fn std_trajectory(&self, phases: &[f64]) -> DMatrix<f64> {
        let m = self.basis.count();
        let mut out = DMatrix::zeros(phases.len(), self.dims);
        if let Some(factor) = self.weight_covariance_factor() {
            // Var = ‖φ(z)ᵀ U_d‖² with U_d the rows of dimension d.
            let phi = self.basis.phi(phases);
            for d in 0..self.dims {
                let projected = &phi * factor.rows(d * m, m);
                for t in 0..phases.len() {
                    out[(t, d)] = projected.row(t).norm();
                }
            }
            return out;
        }
        let covariance = self.weight_covariance();
        let mut phi = vec![0.0; m];
        for (t, &z) in phases.iter().enumerate() {
            self.basis.values_into(z, &mut phi);
            for d in 0..self.dims {
                let block = covariance.view((d * m, d * m), (m, m));
                let mut variance = 0.0;
                for i in 0..m {
                    for j in 0..m {
                        variance += phi[i] * block[(i, j)] * phi[j];
                    }
                }
                out[(t, d)] = variance.max(0.0).sqrt();
            }
        }
        out
    }

    /// Joint Gaussian of the trajectory at `phases`, stacked sample-major (`index = t·n + d`):
    /// mean `H μ_w` and covariance `H Σ_w Hᵀ`, with `H` the stacked block rows `Φ(z_t)`.
    pub fn predictive_distribution(&self, phases: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let (n, m, k) = (self.dims, self.basis.count(), phases.len());
        let phi = self.basis.phi(phases);
        let projected = match self.weight_covariance_factor() {
            // H Σ_w Hᵀ = G Gᵀ with G = H U.
            Some(factor) => {
                let g = self.project_factor(factor, &phi);
                &g * g.transpose()
            }
            None => self.project_covariance(&phi).1,
        };
        // Dimension-major `d·k + t` to sample-major `t·n + d`.
        let mut covariance = DMatrix::from_fn(n * k, n * k, |r, c| {
            projected[((r % n) * k + r / n, (c % n) * k + c / n)]
        });
        symmetrize(&mut covariance);
        let mut mean = DVector::zeros(n * k);
        for d in 0..n {
            let block = &phi * self.mean_weights.rows(d * m, m);
            for t in 0..k {
                mean[t * n + d] = block[t];
            }
        }
        (mean, covariance)
    }

    /// For the `k × m` basis rows `Φ` of `k` phases: `Aᵀ = H Σ_w` (`nk × nm`) and
    /// `H Σ_w Hᵀ` (`nk × nk`), stacked dimension-major (`d·k + t`), each from `n` dense
    /// products with `Φ` instead of products with the mostly-zero `H`.
    pub(crate) fn project_covariance(&self, phi: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, m, k) = (self.dims, self.basis.count(), phi.nrows());
        let phi_t = phi.transpose();
        let covariance = self.weight_covariance();
        // A = Σ Hᵀ: the columns of dimension e are Σ[:, block e] Φᵀ.
        let mut a = DMatrix::zeros(n * m, n * k);
        for e in 0..n {
            a.columns_mut(e * k, k)
                .gemm(1.0, &covariance.columns(e * m, m), &phi_t, 0.0);
        }
        // H Σ Hᵀ: the columns of dimension d are Aᵀ[:, block d] Φᵀ.
        let a_t = a.transpose();
        let mut projected = DMatrix::zeros(n * k, n * k);
        for d in 0..n {
            projected
                .columns_mut(d * k, k)
                .gemm(1.0, &a_t.columns(d * m, m), &phi_t, 0.0);
        }
        (a_t, projected)
    }

    /// For the `k × m` basis rows `Φ` of `k` phases and a factor `U` of `Σ_w`: `G = H U`
    /// (`nk × r`), stacked dimension-major (`d·k + t`). Block `d` is `Φ U_d`, `U_d` the `m`
    /// rows of dimension `d` (each row of `H` touches one dimension's weights); read as an
    /// `m × nr` matrix, `U`'s column-major data holds the `U_d[:, c]` side by side, so all
    /// blocks come from one product whose column-major data is already `G`'s.
    pub(crate) fn project_factor(&self, factor: &DMatrix<f64>, phi: &DMatrix<f64>) -> DMatrix<f64> {
        let (n, m, k, r) = (self.dims, self.basis.count(), phi.nrows(), factor.ncols());
        let blocks = DMatrixView::from_slice(factor.as_slice(), m, n * r);
        (phi * blocks).reshape_generic(Dyn(n * k), Dyn(r))
    }

    /// The system `[G, y − H μ_w; 0, 0]` (`nk + r` rows, `r + 1` columns; rows `d·k + t`)
    /// of the factored updates, for a factor `U`, the basis rows `Φ` of the `k` observation
    /// phases and `observed(d, t)` the observed value of dimension `d` at phase `t`.
    pub(crate) fn factored_system(
        &self,
        factor: &DMatrix<f64>,
        phi: &DMatrix<f64>,
        observed: impl Fn(usize, usize) -> f64,
    ) -> DMatrix<f64> {
        let (n, m, k, r) = (self.dims, self.basis.count(), phi.nrows(), factor.ncols());
        let mut system = DMatrix::zeros(n * k + r, r + 1);
        system
            .view_mut((0, 0), (n * k, r))
            .copy_from(&self.project_factor(factor, phi));
        // Column d of Φ · (μ_w read as m × n) is H μ_w for dimension d.
        let predicted = phi * DMatrixView::from_slice(self.mean_weights.as_slice(), m, n);
        for d in 0..n {
            for t in 0..k {
                system[(d * k + t, r)] = observed(d, t) - predicted[(t, d)];
            }
        }
        system
    }

    /// The stacked observation matrix `H` (`T·n × n·m`): row `t·n + d` holds `φ(z_t)` in the
    /// columns of dimension `d`.
    pub fn observation_matrix(&self, phases: &[f64]) -> DMatrix<f64> {
        let m = self.basis.count();
        let n = self.dims;
        let mut h = DMatrix::zeros(phases.len() * n, n * m);
        let mut phi = vec![0.0; m];
        for (t, &z) in phases.iter().enumerate() {
            self.basis.values_into(z, &mut phi);
            for d in 0..n {
                for (i, &b) in phi.iter().enumerate() {
                    h[(t * n + d, d * m + i)] = b;
                }
            }
        }
        h
    }

    /// Replaces the weight distribution (used by conditioning, which keeps it valid).
    pub(crate) fn with_weight_distribution(
        &self,
        mean_weights: DVector<f64>,
        weight_covariance: DMatrix<f64>,
    ) -> Self {
        self.with_covariance(mean_weights, WeightCovariance::dense(weight_covariance))
    }

    /// Replaces the weight distribution by `N(μ_w, U Uᵀ)` (used by factored conditioning).
    pub(crate) fn with_factored_weight_distribution(
        &self,
        mean_weights: DVector<f64>,
        factor: DMatrix<f64>,
    ) -> Self {
        self.with_covariance(mean_weights, WeightCovariance::factored(factor))
    }

    fn with_covariance(&self, mean_weights: DVector<f64>, covariance: WeightCovariance) -> Self {
        Self {
            basis: self.basis.clone(),
            dims: self.dims,
            mean_weights,
            covariance,
            mean_length: self.mean_length,
            sample_period: self.sample_period,
        }
    }

    /// Same ProMP with `κ I` added to `Σ_w`: a weight-space prior variance that lets
    /// conditioning reach values outside the span of the demonstrations (with `D`
    /// demonstrations the learned `Σ_w` has rank at most `D − 1`). `κ = 0` is the paper's model.
    pub fn with_added_weight_variance(&self, kappa: f64) -> Result<Self, PrompError> {
        if !(kappa.is_finite() && kappa >= 0.0) {
            return Err(PrompError::InvalidArgument {
                what: "added weight variance".into(),
                reason: format!("{kappa} must be finite and ≥ 0"),
            });
        }
        if kappa == 0.0 {
            return Ok(self.clone());
        }
        // Σ_w + κI is full rank: the factor is dropped.
        let mut weight_covariance = self.weight_covariance().clone();
        for i in 0..weight_covariance.nrows() {
            weight_covariance[(i, i)] += kappa;
        }
        Ok(self.with_weight_distribution(self.mean_weights.clone(), weight_covariance))
    }

    /// Same ProMP with another sample period (e.g. to replay it at another rate).
    pub fn with_sample_period(&self, sample_period: f64) -> Result<Self, PrompError> {
        if !(sample_period.is_finite() && sample_period > 0.0) {
            return Err(PrompError::InvalidArgument {
                what: "sample period".into(),
                reason: format!("{sample_period} must be finite and positive"),
            });
        }
        Ok(Self {
            sample_period,
            ..self.clone()
        })
    }
}

/// Paper eq. 3: `μ_w = (1/D) Σ w_i`, `Σ_w = (1/D) Σ (w_i − μ_w)(w_i − μ_w)ᵀ`, symmetrized.
pub fn weight_statistics(weights: &[DVector<f64>]) -> (DVector<f64>, DMatrix<f64>) {
    let size = weights.first().map_or(0, |w| w.len());
    let count = weights.len().max(1) as f64;
    let mut mean = DVector::zeros(size);
    for w in weights {
        mean += w;
    }
    mean /= count;
    let mut covariance = DMatrix::zeros(size, size);
    for w in weights {
        let centred = w - &mean;
        covariance.ger(1.0 / count, &centred, &centred, 1.0);
    }
    symmetrize(&mut covariance);
    (mean, covariance)
}

/// `A ← (A + Aᵀ)/2`, in place.
pub(crate) fn symmetrize(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let s = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = s;
            a[(j, i)] = s;
        }
    }
}

fn symmetric_part(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut s = a.clone();
    symmetrize(&mut s);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(len: usize, slope: f64) -> DMatrix<f64> {
        DMatrix::from_fn(len, 2, |t, d| {
            slope * t as f64 / (len - 1) as f64 + d as f64
        })
    }

    #[test]
    fn resampling_keeps_end_points_and_linear_paths() {
        let path = line(7, 2.0);
        let resampled = resample_linear(&path, 13);
        assert_eq!(resampled.nrows(), 13);
        assert!((resampled - line(13, 2.0)).amax() < 1e-14);
    }

    #[test]
    fn identical_demonstrations_give_zero_covariance() {
        // A path in the span of the basis is fitted exactly.
        let basis = Basis::default();
        let weights = DMatrix::from_fn(basis.count(), 2, |i, d| (i as f64 * 0.3 + d as f64).sin());
        let path = basis.phi(&linspace_phases(30)) * weights;
        let demos = vec![path.clone(), path.clone()];
        let learned = ProMP::learn(&demos, &LearnOptions::default()).unwrap();
        assert!(learned.promp.weight_covariance().amax() < 1e-20);
        let mean = learned.promp.mean_trajectory(&linspace_phases(30));
        assert!((mean - path).amax() < 1e-6);
    }

    #[test]
    fn mean_length_and_duration() {
        let demos = vec![line(30, 1.0), line(41, 1.0)];
        let learned = ProMP::learn(&demos, &LearnOptions::default()).unwrap();
        assert_eq!(learned.promp.mean_length(), 36);
        assert!((learned.promp.mean_duration() - 3.5).abs() < 1e-12);
        assert_eq!(learned.demonstration_weights.len(), 2);
    }

    #[test]
    fn predictive_distribution_equals_explicit_h_sigma_ht() {
        let demos: Vec<DMatrix<f64>> = (0..5)
            .map(|k| DMatrix::from_fn(25, 3, |t, d| ((t * (d + 1)) as f64 * 0.1 + k as f64).sin()))
            .collect();
        let promp = ProMP::learn(&demos, &LearnOptions::default())
            .unwrap()
            .promp;
        let phases = [0.0, 0.3, 0.31, 1.0];
        let (mean, covariance) = promp.predictive_distribution(&phases);
        let h = promp.observation_matrix(&phases);
        assert!((mean - &h * promp.mean_weights()).amax() < 1e-12);
        let explicit = &h * promp.weight_covariance() * h.transpose();
        assert!((covariance - explicit).amax() < 1e-12);
    }

    #[test]
    fn allocation_free_mean_equals_mean_at() {
        let demos = vec![line(20, 1.0), line(26, 2.0)];
        let promp = ProMP::learn(&demos, &LearnOptions::default())
            .unwrap()
            .promp;
        let mut scratch = vec![0.0; promp.basis().count()];
        let mut out = [0.0; 2];
        for z in [0.0, 0.37, 1.0] {
            promp.mean_at_into(z, &mut scratch, &mut out);
            assert_eq!(out.as_slice(), promp.mean_at(z).as_slice());
        }
    }

    #[test]
    fn non_psd_covariance_is_refused() {
        let basis = Basis::ihmc(3).unwrap();
        let mut cov = DMatrix::identity(3, 3);
        cov[(0, 0)] = -1.0;
        let err =
            ProMP::from_weight_distribution(basis, 1, DVector::zeros(3), cov, 10, 0.1).unwrap_err();
        assert!(
            matches!(err, PrompError::InvalidModel { field, .. } if field == "weight_covariance")
        );
    }
}
