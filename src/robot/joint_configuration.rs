//! The configuration space as a Lie group, SE(3) × ℝⁿ (Pinocchio `integrate`, `difference`).
//!
//! The base moves by the SE(3) exponential of its body-frame twist, `M ← M exp(v dt)`, so a
//! constant twist traces a screw; the quaternion is renormalized after every step.

use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::model::Model;
use crate::pose::{so3_exp, so3_log};

/// Coefficients of `V(ω) = 1 + a [ω]× + b [ω]×²`, the left Jacobian of SO(3) that maps a
/// body twist's linear part to the translation of `exp` (Murray, Li & Sastry eq. 2.36).
fn left_jacobian_coefficients(angle: f64) -> (f64, f64) {
    if angle < 1e-4 {
        let t2 = angle * angle;
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t2 = angle * angle;
        (
            (1.0 - angle.cos()) / t2,
            (angle - angle.sin()) / (t2 * angle),
        )
    }
}

fn base_rotation(q: &DVector<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[6], q[3], q[4], q[5]))
}

fn write_base(out: &mut DVector<f64>, p: &Vector3<f64>, r: &UnitQuaternion<f64>) {
    out[0] = p.x;
    out[1] = p.y;
    out[2] = p.z;
    out[3] = r.i;
    out[4] = r.j;
    out[5] = r.k;
    out[6] = r.w;
}

/// Draws every joint position of `q` uniformly within its limits (an unbounded or wider range
/// is cut to [−π, π]), as Pinocchio's `randomConfiguration` does for the joints; the base
/// entries `q[0..7]` are left as they are, since where to put the base is the caller's choice.
pub fn randomize_joint_positions(model: &Model, rng: &mut impl rand::Rng, q: &mut DVector<f64>) {
    use rand::RngExt;
    for (i, joint) in model.joints().iter().enumerate() {
        let lower = joint.lower_limit.max(-std::f64::consts::PI);
        let upper = joint.upper_limit.min(std::f64::consts::PI);
        q[7 + i] = if upper > lower {
            rng.random_range(lower..upper)
        } else {
            lower
        };
    }
}

/// `out = q ⊕ v dt`: SE(3) exponential of the body twist for the base, `q + v dt` for joints.
pub fn integrate(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    dt: f64,
    out: &mut DVector<f64>,
) {
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    assert_eq!(v.len(), model.nv(), "v has the wrong length");
    assert_eq!(out.len(), model.nq(), "out has the wrong length");
    let linear = Vector3::new(v[0], v[1], v[2]) * dt;
    let angular = Vector3::new(v[3], v[4], v[5]) * dt;
    let (a, b) = left_jacobian_coefficients(angular.norm());
    let k = angular.cross_matrix();
    let step_translation = (Matrix3::identity() + k * a + k * k * b) * linear;
    let rotation = base_rotation(q);
    let position = Vector3::new(q[0], q[1], q[2]) + rotation * step_translation;
    let new_rotation = UnitQuaternion::new_normalize((rotation * so3_exp(&angular)).into_inner());
    write_base(out, &position, &new_rotation);
    for i in 0..model.n_joints() {
        out[7 + i] = q[7 + i] + v[6 + i] * dt;
    }
}

/// `out = q1 ⊖ q0`, the velocity that [`integrate`] over unit time maps q0 to q1: the SE(3)
/// logarithm of `M0⁻¹ M1` for the base, `q1 − q0` for joints.
pub fn difference(model: &Model, q0: &DVector<f64>, q1: &DVector<f64>, out: &mut DVector<f64>) {
    assert_eq!(q0.len(), model.nq(), "q0 has the wrong length");
    assert_eq!(q1.len(), model.nq(), "q1 has the wrong length");
    assert_eq!(out.len(), model.nv(), "out has the wrong length");
    let r0 = base_rotation(q0);
    let r1 = base_rotation(q1);
    let relative = r0.inverse() * r1;
    let translation =
        r0.inverse() * (Vector3::new(q1[0], q1[1], q1[2]) - Vector3::new(q0[0], q0[1], q0[2]));
    let angular = so3_log(&relative);
    let angle = angular.norm();
    // V⁻¹ = 1 − ½ [ω]× + c [ω]×².
    let c = if angle < 1e-4 {
        1.0 / 12.0 + angle * angle / 720.0
    } else {
        (1.0 - angle * angle.sin() / (2.0 * (1.0 - angle.cos()))) / (angle * angle)
    };
    let k = angular.cross_matrix();
    let linear = (Matrix3::identity() - k * 0.5 + k * k * c) * translation;
    for r in 0..3 {
        out[r] = linear[r];
        out[r + 3] = angular[r];
    }
    for i in 0..model.n_joints() {
        out[6 + i] = q1[7 + i] - q0[7 + i];
    }
}
