//! Outlier check before conditioning (beyond the paper, DESIGN §5.1 (b)).
//!
//! Each via-point `y*` at phase `z` is scored by its Mahalanobis distance under the ProMP's
//! predictive distribution of an observation there, `N(Φ(z) μ_w, Φ(z) Σ_w Φ(z)ᵀ + Σ*_y)`.
//! A via-point farther than `k` is replaced by `μ + (k/d)(y* − μ)`: the point of the
//! `k`-σ ellipsoid on the ray from the mean, which is the nearest point of the ellipsoid in
//! the Mahalanobis metric (in whitened coordinates the ellipsoid is a sphere).

use nalgebra::{DMatrix, DVector};

use super::condition::{ObservationNoise, ViaPoint};
use super::error::PrompError;
use super::model::ProMP;

/// Default radius of the accepted region, in standard deviations.
pub const DEFAULT_OUTLIER_SIGMAS: f64 = 3.0;

/// `sqrt((x − μ)ᵀ Σ⁻¹ (x − μ))` by a Cholesky solve; `Σ` must be positive definite.
pub fn mahalanobis_distance(
    mean: &DVector<f64>,
    covariance: &DMatrix<f64>,
    x: &DVector<f64>,
) -> Result<f64, PrompError> {
    let cholesky =
        covariance
            .clone()
            .cholesky()
            .ok_or_else(|| PrompError::NotPositiveDefinite {
                what: "covariance of the Mahalanobis distance".into(),
            })?;
    let mut whitened = x - mean;
    if !cholesky.l_dirty().solve_lower_triangular_mut(&mut whitened) {
        return Err(PrompError::NotPositiveDefinite {
            what: "covariance of the Mahalanobis distance".into(),
        });
    }
    Ok(whitened.norm())
}

/// `x` if its Mahalanobis distance is at most `k`, else its scaled projection onto the
/// `k`-σ ellipsoid, `μ + (k/d)(x − μ)`.
pub fn project_into_ellipsoid(
    mean: &DVector<f64>,
    covariance: &DMatrix<f64>,
    x: &DVector<f64>,
    k: f64,
) -> Result<DVector<f64>, PrompError> {
    let d = mahalanobis_distance(mean, covariance, x)?;
    Ok(if d <= k {
        x.clone()
    } else {
        mean + (x - mean) * (k / d)
    })
}

/// Result of [`ProMP::map_outlier_via_points`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutlierReport {
    /// The via-points, outliers moved onto the `k`-σ ellipsoid, inliers untouched.
    pub via_points: Vec<ViaPoint>,
    /// Mahalanobis distance of each original via-point.
    pub distances: Vec<f64>,
    /// Whether each via-point was moved.
    pub moved: Vec<bool>,
}

impl ProMP {
    /// Predictive distribution of an observation at phase `z` with noise `noise`.
    pub fn observation_distribution(
        &self,
        z: f64,
        noise: &ObservationNoise,
    ) -> (DVector<f64>, DMatrix<f64>) {
        let (mean, mut covariance) = self.predictive_distribution(&[z]);
        match noise {
            ObservationNoise::Variance(v) => {
                for i in 0..covariance.nrows() {
                    covariance[(i, i)] += v;
                }
            }
            ObservationNoise::Covariance(c) => covariance += c,
        }
        (mean, covariance)
    }

    /// Scores each via-point independently against the prior and maps the ones beyond `k`
    /// standard deviations onto the `k`-σ ellipsoid (see the module documentation).
    pub fn map_outlier_via_points(
        &self,
        via_points: &[ViaPoint],
        k: f64,
    ) -> Result<OutlierReport, PrompError> {
        if !(k.is_finite() && k >= 0.0) {
            return Err(PrompError::InvalidArgument {
                what: "outlier radius k".into(),
                reason: format!("{k} must be finite and ≥ 0"),
            });
        }
        let mut report = OutlierReport {
            via_points: Vec::with_capacity(via_points.len()),
            distances: Vec::with_capacity(via_points.len()),
            moved: Vec::with_capacity(via_points.len()),
        };
        for (index, via) in via_points.iter().enumerate() {
            via.validate(index, self.dims())?;
            let (mean, covariance) = self.observation_distribution(via.phase, &via.noise);
            let d = mahalanobis_distance(&mean, &covariance, &via.value)?;
            let mut mapped = via.clone();
            if d > k {
                mapped.value = &mean + (&via.value - &mean) * (k / d);
            }
            report.distances.push(d);
            report.moved.push(d > k);
            report.via_points.push(mapped);
        }
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_lands_on_the_ellipsoid() {
        let mean = DVector::from_vec(vec![1.0, 2.0]);
        let cov = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 2.0]);
        let far = DVector::from_vec(vec![30.0, -10.0]);
        let mapped = project_into_ellipsoid(&mean, &cov, &far, 3.0).unwrap();
        assert!((mahalanobis_distance(&mean, &cov, &mapped).unwrap() - 3.0).abs() < 1e-12);
        let near = DVector::from_vec(vec![1.5, 2.0]);
        assert_eq!(
            project_into_ellipsoid(&mean, &cov, &near, 3.0).unwrap(),
            near
        );
    }
}
