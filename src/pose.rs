//! SO(3)/SE(3) helpers on nalgebra shared by every module.
//!
//! Conventions (DESIGN §3): SI units, radians, world Z up; quaternions in files are
//! `[x, y, z, w]`; a pose variable is named for its frames, `t_world_handle` maps handle-frame
//! coordinates into the world frame.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// A rigid transform. Name variables `t_<to>_<from>`.
pub type Pose = Isometry3<f64>;

/// Tolerance on `|‖q‖ − 1|` above which a quaternion read from a file is rejected rather than
/// normalized: recorded data is unit to float precision, anything further off is a wrong column.
pub const UNIT_QUATERNION_TOLERANCE: f64 = 1e-3;

/// Why a quaternion from user data was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QuaternionError {
    #[error("quaternion has a non-finite component")]
    NonFinite,
    #[error("quaternion norm {norm} is not 1 (tolerance {UNIT_QUATERNION_TOLERANCE})")]
    NotUnit { norm: f64 },
}

/// Builds a unit quaternion from file order `[x, y, z, w]`, renormalizing values within
/// [`UNIT_QUATERNION_TOLERANCE`] of unit norm and refusing zero, non-unit or non-finite ones.
pub fn quaternion_from_xyzw(xyzw: [f64; 4]) -> Result<UnitQuaternion<f64>, QuaternionError> {
    if xyzw.iter().any(|c| !c.is_finite()) {
        return Err(QuaternionError::NonFinite);
    }
    let q = Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    let norm = q.norm();
    if (norm - 1.0).abs() > UNIT_QUATERNION_TOLERANCE {
        return Err(QuaternionError::NotUnit { norm });
    }
    Ok(UnitQuaternion::new_normalize(q))
}

/// File order `[x, y, z, w]` of a unit quaternion.
pub fn quaternion_to_xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.i, q.j, q.k, q.w]
}

/// SO(3) exponential map: rotation vector (axis × angle) to unit quaternion.
/// Uses the series for small angles so that the map is smooth through zero.
pub fn so3_exp(rotation_vector: &Vector3<f64>) -> UnitQuaternion<f64> {
    let angle = rotation_vector.norm();
    let half = 0.5 * angle;
    // sin(θ/2)/θ, with its Taylor series below 1e-4 where the quotient loses digits.
    let k = if angle < 1e-4 {
        0.5 - angle * angle / 48.0
    } else {
        half.sin() / angle
    };
    UnitQuaternion::new_unchecked(Quaternion::new(
        half.cos(),
        k * rotation_vector.x,
        k * rotation_vector.y,
        k * rotation_vector.z,
    ))
}

/// SO(3) logarithm: the rotation vector of `q` with angle in `[0, π]`.
/// `atan2` keeps full precision near zero and near π, where `acos(w)` does not.
pub fn so3_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    // q and −q are the same rotation; pick w ≥ 0 so the angle lands in [0, π].
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    let angle = 2.0 * s.atan2(w);
    // θ / sin(θ/2); below s = 1e-8 it equals 2/w to double precision.
    let k = if s < 1e-8 { 2.0 / w } else { angle / s };
    v * k
}

/// Geodesic distance on SO(3): the angle of `a⁻¹ b`, in `[0, π]`.
pub fn geodesic_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    so3_log(&(a.inverse() * b)).norm()
}

/// Flips quaternions in place so consecutive ones lie in the same hemisphere (`q_{i-1}·q_i ≥ 0`),
/// which keeps a recorded orientation path continuous in the 4-D embedding.
pub fn make_sign_continuous(quaternions: &mut [UnitQuaternion<f64>]) {
    for i in 1..quaternions.len() {
        if quaternions[i - 1].coords.dot(&quaternions[i].coords) < 0.0 {
            quaternions[i] = UnitQuaternion::new_unchecked(-quaternions[i].into_inner());
        }
    }
}

/// Karcher (intrinsic) mean of orientations: iterate `m ← m · exp(mean log(m⁻¹ qᵢ))`.
/// Returns `None` for an empty slice. Converges in a handful of iterations for data spread
/// well below π, which is the case for demonstrations of one task.
pub fn mean_orientation(quaternions: &[UnitQuaternion<f64>]) -> Option<UnitQuaternion<f64>> {
    let first = *quaternions.first()?;
    let mut mean = first;
    for _ in 0..50 {
        let step = quaternions
            .iter()
            .map(|q| so3_log(&(mean.inverse() * q)))
            .sum::<Vector3<f64>>()
            / quaternions.len() as f64;
        mean *= so3_exp(&step);
        if step.norm() < 1e-14 {
            break;
        }
    }
    Some(mean)
}

/// A pose from a position and an `[x, y, z, w]` quaternion already validated.
pub fn pose_from_parts(position: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Pose {
    Pose::from_parts(Translation3::from(position), rotation)
}

/// Geodesic interpolation on SO(3): `a · exp(t · log(a⁻¹ b))`, `a` at 0 and `b` at 1, along
/// the shorter arc (at exactly π apart, the arc `so3_log` picks).
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    a * so3_exp(&(so3_log(&(a.inverse() * b)) * t))
}

/// Pose interpolation: positions linearly, orientations by [`slerp`].
pub fn interpolate_pose(a: &Pose, b: &Pose, t: f64) -> Pose {
    let position = a.translation.vector.lerp(&b.translation.vector, t);
    pose_from_parts(position, slerp(&a.rotation, &b.rotation, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_of_identity_is_zero() {
        assert_eq!(so3_log(&UnitQuaternion::identity()), Vector3::zeros());
    }

    #[test]
    fn log_exp_round_trip_near_pi() {
        let v = Vector3::new(0.0, 0.0, std::f64::consts::PI - 1e-9);
        assert!((so3_log(&so3_exp(&v)) - v).norm() < 1e-12);
    }

    #[test]
    fn non_unit_quaternion_is_refused() {
        assert!(matches!(
            quaternion_from_xyzw([0.0, 0.0, 0.0, 0.0]),
            Err(QuaternionError::NotUnit { .. })
        ));
        assert!(quaternion_from_xyzw([0.0, 0.0, 0.0, f64::NAN]).is_err());
        assert!(quaternion_from_xyzw([0.0, 0.0, 0.0, 1.0 + 1e-6]).is_ok());
    }

    #[test]
    fn mean_of_symmetric_pair_is_midpoint() {
        let a = so3_exp(&Vector3::new(0.3, 0.0, 0.0));
        let b = so3_exp(&Vector3::new(-0.3, 0.0, 0.0));
        let m = mean_orientation(&[a, b]).unwrap();
        assert!(geodesic_angle(&m, &UnitQuaternion::identity()) < 1e-12);
    }
}
