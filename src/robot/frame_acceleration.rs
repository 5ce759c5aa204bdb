//! Frame acceleration drift `J̇ v`: the classical acceleration of a frame's origin when the
//! generalized acceleration is zero (Featherstone §2.11 and §5.3; Pinocchio
//! `getFrameClassicalAcceleration` after `forwardKinematics(q, v, 0)`).
//!
//! With `q̈ = 0` the body spatial accelerations are the velocity products
//! `a_k = ᵏX_parent a_parent + v_k × S_k q̇_k` (`a_base = 0`: the base twist is constant in the
//! base frame). A frame's *classical* linear acceleration adds `ω × v` to the spatial one, so
//! that `[p̈; ω̇]` in world axes is the time derivative of the `LocalWorldAligned` twist
//! `J(q) v`: it is `J̇ v`, the drift term of a task-space acceleration `J q̈ + J̇ v`.

use nalgebra::{DVector, Vector6};

use super::data::Data;
use super::kinematics::{base_twist, forward_kinematics};
use super::model::{FrameIndex, Model};
use super::spatial::Motion;

/// Forward kinematics, then the body twists `data.v` and the zero-acceleration body
/// accelerations `data.a` (body frames, no gravity) for `(q, v)`. Read frames out with
/// [`frame_acceleration_drift`].
pub fn compute_acceleration_drift(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) {
    forward_kinematics(model, data, q);
    velocity_product_accelerations(model, data, v);
}

/// The second half of [`compute_acceleration_drift`], from `data.li_m_i`: `data.v` and the
/// velocity-product accelerations `data.a` (also what [`super::ccrba_with_drift`] needs).
pub(crate) fn velocity_product_accelerations(model: &Model, data: &mut Data, v: &DVector<f64>) {
    assert_eq!(v.len(), model.nv(), "v has the wrong length");
    data.v[0] = base_twist(v);
    data.a[0] = Motion::zero();
    for k in 1..model.n_bodies() {
        let body = &model.bodies[k];
        let li_m_i = &data.li_m_i[k];
        let joint_twist = body.motion_subspace * v[Model::dof(k)];
        let twist = li_m_i.act_inv_motion(&data.v[body.parent]) + joint_twist;
        data.a[k] = li_m_i.act_inv_motion(&data.a[body.parent]) + twist.cross_motion(&joint_twist);
        data.v[k] = twist;
    }
}

/// `J̇ v` of `frame` in `LocalWorldAligned` (`[p̈; ω̇]` of the frame origin in world axes at
/// `q̈ = 0`), from `data.o_m_i`, `data.v`, `data.a` left by [`compute_acceleration_drift`].
/// Also updates `data.o_m_f[frame]`.
pub fn frame_acceleration_drift(model: &Model, data: &mut Data, frame: FrameIndex) -> Vector6<f64> {
    let f = &model.frames[frame];
    let o_m_f = data.o_m_i[f.body].compose(&f.placement);
    data.o_m_f[frame] = o_m_f;
    let twist = f.placement.act_inv_motion(&data.v[f.body]);
    let acceleration = f.placement.act_inv_motion(&data.a[f.body]);
    // Classical = spatial + ω × v at the frame origin (frame axes), then rotated to the world.
    let linear = o_m_f.rotation * (acceleration.linear + twist.angular.cross(&twist.linear));
    let angular = o_m_f.rotation * acceleration.angular;
    Vector6::new(
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    )
}
