//! How widely an orientation ProMP spreads, sample by sample, as angles: the statistic our
//! punch demonstrator is fitted on against IHMC's learned LeftPunch models (whose
//! demonstrations are not public), computed the same way for both kinds of model.
//!
//! A model's orientation at phase `z` is Gaussian in its own coordinates: the quaternion
//! itself for IHMC's models, the rotation vector `r` of `q = q_ref exp(r)` for ours
//! ([`PoseProMP`]). Both are mapped, to first order about the mean, to the rotation vector
//! `φ` of the world-frame deviation `q = exp(φ) q̄`, so that
//! - the *spread* at `z` is `√tr Cov φ(z)`, the RMS angle of a draw from its mean;
//! - the *turn spread* is `√tr Cov(φ(z) − R(r̄) φ(0))`, that of the rotation from the start
//!   `q(z) q(0)⁻¹` (`r̄` the mean turn), which a constant offset of the whole motion (a robot
//!   standing at another heading) leaves alone;
//! - the *mean turn* is the geodesic angle from the mean at 0 to the mean at `z`.

use nalgebra::{DMatrix, Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};

use super::condition::ViaPoint;
use super::error::PrompError;
use super::model::{ProMP, linspace_phases};
use super::pose::{PoseProMP, ValueLayout};
use crate::pose::{geodesic_angle, so3_exp};

/// Per-sample angular spread of an orientation ProMP (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSpread {
    pub phases: Vec<f64>,
    /// Geodesic angle of the mean at each phase from the mean at phase 0, rad.
    pub mean_turn_rad: Vec<f64>,
    /// RMS angle of the orientation about its mean, rad.
    pub spread_rad: Vec<f64>,
    /// RMS angle of the rotation from phase 0 about its mean, rad.
    pub turn_spread_rad: Vec<f64>,
}

/// The spread of a ProMP over raw quaternions `qx, qy, qz, qw` (IHMC's models), at `phases`.
pub fn quaternion_spread(promp: &ProMP, phases: &[f64]) -> Result<OrientationSpread, PrompError> {
    if promp.dims() != 4 {
        return Err(PrompError::InvalidArgument {
            what: "quaternion ProMP".into(),
            reason: format!("{} dimensions, expected 4 (qx, qy, qz, qw)", promp.dims()),
        });
    }
    Ok(spread_of(phases, |z| {
        let (mean, covariance) = promp.predictive_distribution(&[0.0, z]);
        let unit = |offset: usize| {
            let y = Vector4::from_iterator(mean.rows(offset, 4).iter().copied());
            let norm = y.norm();
            let q = y / norm;
            // φ = 2 vec(δq ⊗ q̄⁻¹) with δq the normalized quaternion's change.
            let normalize = (Matrix4::identity() - q * q.transpose()) / norm;
            let (v, w) = (Vector3::new(q.x, q.y, q.z), q.w);
            let mut left = Matrix3x4::zeros();
            left.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(Matrix3::identity() * w + v.cross_matrix()));
            left.fixed_view_mut::<3, 1>(0, 3).copy_from(&(-v));
            let rotation = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::from(q));
            (rotation, 2.0 * left * normalize)
        };
        let (q0, j0) = unit(0);
        let (qz, jz) = unit(4);
        Moments {
            start: q0,
            at: qz,
            jacobian_start: DMatrix::from_iterator(3, 4, j0.iter().copied()),
            jacobian_at: DMatrix::from_iterator(3, 4, jz.iter().copied()),
            covariance,
        }
    }))
}

/// The spread of an orientation-layout [`PoseProMP`] (ours), at `phases`.
pub fn rotation_vector_spread(
    model: &PoseProMP,
    phases: &[f64],
) -> Result<OrientationSpread, PrompError> {
    if model.layout() != ValueLayout::Orientation {
        return Err(PrompError::InvalidArgument {
            what: "orientation ProMP".into(),
            reason: format!("layout {:?}, expected Orientation", model.layout()),
        });
    }
    Ok(spread_of(phases, |z| {
        let (mean, covariance) = model.promp().predictive_distribution(&[0.0, z]);
        let at = |offset: usize| {
            let r = Vector3::new(mean[offset], mean[offset + 1], mean[offset + 2]);
            let q = model.reference() * so3_exp(&r);
            // q(r̄ + δr) ≈ q exp(J_r δr) = exp(R(q) J_r δr) q.
            let jacobian = q.to_rotation_matrix().matrix() * right_jacobian(&r);
            (q, DMatrix::from_iterator(3, 3, jacobian.iter().copied()))
        };
        let (start, jacobian_start) = at(0);
        let (at_z, jacobian_at) = at(3);
        Moments {
            start,
            at: at_z,
            jacobian_start,
            jacobian_at,
            covariance,
        }
    }))
}

/// The RMS angle, over all `mean_length` samples of a motion, by which the paper's Table I
/// protocol misses a motion with `promp`'s first two moments (raw quaternions, IHMC's
/// models): the model conditioned on the motion's first `observed` samples (via-point
/// variance `via_variance`, own timing) against the motion. The conditioning is linear in
/// the observations, so its expected squared error is the posterior's variance whatever the
/// motions' distribution beyond its mean and covariance; to first order in the angles.
pub fn quaternion_prediction_rms(
    promp: &ProMP,
    observed: usize,
    via_variance: f64,
) -> Result<f64, PrompError> {
    let phases = linspace_phases(promp.mean_length());
    let posterior = promp.condition_on_via_points(&via_points_at_mean(
        promp,
        &phases,
        observed,
        via_variance,
    ))?;
    Ok(rms(&quaternion_spread(&posterior, &phases)?.spread_rad))
}

/// [`quaternion_prediction_rms`] of an orientation-layout [`PoseProMP`] (ours).
pub fn rotation_vector_prediction_rms(
    model: &PoseProMP,
    observed: usize,
    via_variance: f64,
) -> Result<f64, PrompError> {
    let phases = linspace_phases(model.promp().mean_length());
    let via = via_points_at_mean(model.promp(), &phases, observed, via_variance);
    let posterior = model.condition_on_via_points(&via)?;
    Ok(rms(&rotation_vector_spread(&posterior, &phases)?.spread_rad))
}

/// Via-points at the first `observed` of `phases`, at the mean: the posterior's covariance
/// does not depend on the observed values, and its mean stays the prior's.
fn via_points_at_mean(
    promp: &ProMP,
    phases: &[f64],
    observed: usize,
    via_variance: f64,
) -> Vec<ViaPoint> {
    phases
        .iter()
        .take(observed)
        .map(|&z| ViaPoint::new(z, promp.mean_at(z), via_variance))
        .collect()
}

fn rms(values: &[f64]) -> f64 {
    (values.iter().map(|v| v * v).sum::<f64>() / values.len().max(1) as f64).sqrt()
}

/// The joint distribution of a model's coordinates at phase 0 and at `z`, with the maps of
/// each to the world-frame rotation vector of its deviation.
struct Moments {
    start: nalgebra::UnitQuaternion<f64>,
    at: nalgebra::UnitQuaternion<f64>,
    jacobian_start: DMatrix<f64>,
    jacobian_at: DMatrix<f64>,
    /// Sample-major: the coordinates at 0, then at `z`.
    covariance: DMatrix<f64>,
}

fn spread_of(phases: &[f64], moments: impl Fn(f64) -> Moments) -> OrientationSpread {
    let mut spread = OrientationSpread {
        phases: phases.to_vec(),
        mean_turn_rad: Vec::with_capacity(phases.len()),
        spread_rad: Vec::with_capacity(phases.len()),
        turn_spread_rad: Vec::with_capacity(phases.len()),
    };
    for &z in phases {
        let m = moments(z);
        let n = m.jacobian_at.ncols();
        let turn = m.at * m.start.inverse();
        let mut absolute = DMatrix::zeros(3, 2 * n);
        absolute.view_mut((0, n), (3, n)).copy_from(&m.jacobian_at);
        let mut relative = absolute.clone();
        relative
            .view_mut((0, 0), (3, n))
            .copy_from(&(-turn.to_rotation_matrix().matrix() * &m.jacobian_start));
        // Rounding may leave a zero variance (the turn at 0) slightly negative.
        let rms = |map: &DMatrix<f64>| {
            (map * &m.covariance * map.transpose())
                .trace()
                .max(0.0)
                .sqrt()
        };
        spread.mean_turn_rad.push(geodesic_angle(&m.start, &m.at));
        spread.spread_rad.push(rms(&absolute));
        spread.turn_spread_rad.push(rms(&relative));
    }
    spread
}

/// The right Jacobian of SO(3)'s exponential: `exp(r + δ) ≈ exp(r) exp(J_r(r) δ)`.
fn right_jacobian(r: &Vector3<f64>) -> Matrix3<f64> {
    let angle = r.norm();
    let k = r.cross_matrix();
    if angle < 1e-6 {
        return Matrix3::identity() - 0.5 * k + k * k / 6.0;
    }
    let a2 = angle * angle;
    Matrix3::identity() - (1.0 - angle.cos()) / a2 * k
        + (angle - angle.sin()) / (a2 * angle) * k * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::quaternion_to_xyzw;
    use crate::promp::{Basis, LearnOptions};
    use nalgebra::{DVector, UnitQuaternion};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Demonstrations of a yaw turn `a ramp(z)` (about the vertical) after a heading offset `h`:
    /// the spread at 0 is the offsets' SD, the turn spread at 1 the turns' SD.
    fn demonstrations(rng: &mut ChaCha8Rng) -> Vec<(f64, f64)> {
        (0..400)
            .map(|_| {
                (
                    0.2 * crate::random::standard_normal(rng),
                    0.5 + 0.1 * crate::random::standard_normal(rng),
                )
            })
            .collect()
    }

    /// 0 up to phase 0.4, then a smooth step to 1: a turn that starts after the first third.
    fn ramp(z: f64) -> f64 {
        let u = ((z - 0.4) / 0.6).clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    }

    fn path(h: f64, a: f64, t: usize) -> DMatrix<f64> {
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        let rows: Vec<[f64; 4]> = (0..t)
            .map(|j| {
                let z = j as f64 / (t - 1) as f64;
                let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), h + a * ramp(z)) * tilt;
                quaternion_to_xyzw(&q)
            })
            .collect();
        DMatrix::from_fn(t, 4, |r, c| rows[r][c])
    }

    /// Draws of `demonstrations` with `seed`, and the paths learned as our rotation-vector
    /// model and as a raw-quaternion one (IHMC's kind), 8 basis functions each.
    fn learned(seed: u64) -> (Vec<(f64, f64)>, PoseProMP, ProMP) {
        let draws = demonstrations(&mut ChaCha8Rng::seed_from_u64(seed));
        let paths: Vec<DMatrix<f64>> = draws.iter().map(|&(h, a)| path(h, a, 30)).collect();
        let options = LearnOptions {
            basis: Basis::ihmc(8).expect("basis"),
            ..LearnOptions::default()
        };
        let ours = PoseProMP::learn(ValueLayout::Orientation, &paths, &options)
            .expect("learn")
            .model;
        let theirs = ProMP::learn(&paths, &options).expect("learn").promp;
        (draws, ours, theirs)
    }

    fn sd(values: &[f64]) -> f64 {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64).sqrt()
    }

    #[test]
    fn both_models_recover_the_offsets_and_turns_they_were_learned_from() {
        let (draws, ours, theirs) = learned(3);
        let offsets: Vec<f64> = draws.iter().map(|d| d.0).collect();
        let turns: Vec<f64> = draws.iter().map(|d| d.1).collect();
        let phases = [0.0, 0.5, 1.0];
        for spread in [
            rotation_vector_spread(&ours, &phases).expect("ours"),
            quaternion_spread(&theirs, &phases).expect("theirs"),
        ] {
            assert!(
                (spread.spread_rad[0] - sd(&offsets)).abs() < 0.01,
                "{spread:?}"
            );
            assert!(spread.turn_spread_rad[0] < 1e-3, "{spread:?}");
            assert!(
                (spread.turn_spread_rad[2] - sd(&turns)).abs() < 0.01,
                "{spread:?}"
            );
            let mean_turn = turns.iter().sum::<f64>() / turns.len() as f64;
            assert!(
                (spread.mean_turn_rad[2] - mean_turn).abs() < 0.01,
                "{spread:?}"
            );
            assert!(
                (spread.mean_turn_rad[1] - ramp(0.5) * mean_turn).abs() < 0.01,
                "{spread:?}"
            );
        }
    }

    #[test]
    fn observing_the_offset_leaves_only_the_turn_to_predict() {
        // Offsets and turns independent: after the first third the offset is known and the
        // turn still unknown, so the error is that of the turn alone; observing everything
        // leaves almost nothing.
        let (_, ours, theirs) = learned(5);
        for (prior, third, all) in [
            (
                rotation_vector_prediction_rms(&ours, 0, 1e-6).expect("prior"),
                rotation_vector_prediction_rms(&ours, 10, 1e-6).expect("third"),
                rotation_vector_prediction_rms(&ours, 30, 1e-6).expect("all"),
            ),
            (
                quaternion_prediction_rms(&theirs, 0, 1e-6).expect("prior"),
                quaternion_prediction_rms(&theirs, 10, 1e-6).expect("third"),
                quaternion_prediction_rms(&theirs, 30, 1e-6).expect("all"),
            ),
        ] {
            // The turn (SD 0.1 rad) starts after the observed third, so all of it is left:
            // 0.1 times the RMS of the ramp over the phases, about 0.047.
            assert!(
                prior > 0.2 && third < 0.08 && third > 0.02,
                "{prior} {third}"
            );
            assert!(all < 0.01, "{all}");
        }
    }

    #[test]
    fn a_quaternion_spread_needs_four_dimensions() {
        let basis = Basis::ihmc(3).expect("basis");
        let promp = ProMP::from_weight_distribution(
            basis,
            1,
            DVector::zeros(3),
            DMatrix::identity(3, 3),
            10,
            0.1,
        )
        .expect("model");
        assert!(quaternion_spread(&promp, &[0.0]).is_err());
    }
}
