//! Recursive Newton–Euler algorithm: inverse dynamics τ = M(q) a + h(q, v) (Featherstone §5.3,
//! table 5.1; Pinocchio `rnea`, `nonLinearEffects`, `computeGeneralizedGravity`).
//!
//! Gravity enters as a fictitious upward acceleration of the world, `a₀ = −g`.

use nalgebra::{DVector, Vector3};

use super::data::Data;
use super::kinematics::{base_twist, forward_kinematics};
use super::model::{GRAVITY, Model};
use super::spatial::Motion;

/// Which terms of the RNEA are present.
#[derive(Clone, Copy)]
enum Terms<'a> {
    Full(&'a DVector<f64>, &'a DVector<f64>),
    VelocityOnly(&'a DVector<f64>),
    GravityOnly,
}

/// Runs the two passes and writes the generalized forces into `data.tau`.
fn rnea_passes(model: &Model, data: &mut Data, q: &DVector<f64>, terms: Terms<'_>) {
    forward_kinematics(model, data, q);
    let (v, a) = match terms {
        Terms::Full(v, a) => (Some(v), Some(a)),
        Terms::VelocityOnly(v) => (Some(v), None),
        Terms::GravityOnly => (None, None),
    };
    if let Some(v) = v {
        assert_eq!(v.len(), model.nv(), "v has the wrong length");
    }
    if let Some(a) = a {
        assert_eq!(a.len(), model.nv(), "a has the wrong length");
    }
    let up = Motion::new(-GRAVITY, Vector3::zeros());
    let nb = model.n_bodies();

    // Forward pass: body twists, accelerations (with gravity) and the net wrenches I a + v ×* I v.
    let base_inertia = &model.bodies[0].inertia;
    let v0 = v.map(base_twist).unwrap_or_default();
    let a0 = a.map(base_twist).unwrap_or_default() + data.o_m_i[0].act_inv_motion(&up);
    data.v[0] = v0;
    data.a[0] = a0;
    data.f[0] = base_inertia.mul_motion(&a0) + v0.cross_force(&base_inertia.mul_motion(&v0));
    for k in 1..nb {
        let body = &model.bodies[k];
        let li_m_i = &data.li_m_i[k];
        let dof = Model::dof(k);
        let mut acc = li_m_i.act_inv_motion(&data.a[body.parent]);
        if let Some(a) = a {
            acc = acc + body.motion_subspace * a[dof];
        }
        match v {
            Some(v) => {
                let joint_twist = body.motion_subspace * v[dof];
                let twist = li_m_i.act_inv_motion(&data.v[body.parent]) + joint_twist;
                acc = acc + twist.cross_motion(&joint_twist);
                data.v[k] = twist;
                data.f[k] = body.inertia.mul_motion(&acc)
                    + twist.cross_force(&body.inertia.mul_motion(&twist));
            }
            None => {
                data.v[k] = Motion::zero();
                data.f[k] = body.inertia.mul_motion(&acc);
            }
        }
        data.a[k] = acc;
    }

    // Backward pass: τ_k = S_kᵀ f_k, and each body's wrench is carried to its parent.
    for k in (1..nb).rev() {
        let body = &model.bodies[k];
        let dof = Model::dof(k);
        let mut tau = body.motion_subspace.dot(&data.f[k]);
        if let Some(a) = a {
            tau += model.joints[k - 1].armature * a[dof];
        }
        data.tau[dof] = tau;
        let carried = data.li_m_i[k].act_force(&data.f[k]);
        data.f[body.parent] += carried;
    }
    for r in 0..3 {
        data.tau[r] = data.f[0].linear[r];
        data.tau[r + 3] = data.f[0].angular[r];
    }
}

/// Inverse dynamics: `data.tau = M(q) a + h(q, v)` (base wrench in the base frame first).
/// Also leaves body twists in `data.v`, accelerations in `data.a`, joint wrenches in `data.f`.
pub fn rnea(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>) {
    rnea_passes(model, data, q, Terms::Full(v, a));
}

/// Coriolis, centrifugal and gravity terms: `data.nle = h(q, v) = RNEA(q, v, 0)`.
pub fn nonlinear_effects(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    // The passes write into `tau`; swapping buffers leaves the caller's `data.tau` untouched.
    std::mem::swap(&mut data.tau, &mut data.nle);
    rnea_passes(model, data, q, Terms::VelocityOnly(v));
    std::mem::swap(&mut data.tau, &mut data.nle);
}

/// Gravity term: `data.g = g(q) = RNEA(q, 0, 0)`.
pub fn compute_generalized_gravity(model: &Model, data: &mut Data, q: &DVector<f64>) {
    std::mem::swap(&mut data.tau, &mut data.g);
    rnea_passes(model, data, q, Terms::GravityOnly);
    std::mem::swap(&mut data.tau, &mut data.g);
}
