//! Joint and frame Jacobians (Pinocchio `computeJointJacobians`, `getFrameJacobian`).
//!
//! Column i of the world Jacobian is `o_m_i.act(S_i)`: the twist, seen at the world origin in
//! world axes, produced by a unit rate of DoF i. A frame's Jacobian keeps the columns of the
//! DoFs that support its body (the rest are zero) and re-expresses them:
//! `World` as is, `Local` in the frame (`o_m_f⁻¹.act`), `LocalWorldAligned` at the frame's
//! origin with world axes (linear part `v₀ + ω × p_f`).

use nalgebra::{DVector, Matrix6xX};

use super::data::Data;
use super::kinematics::{forward_kinematics, update_frame_placement};
use super::model::{FrameIndex, Model};
use super::spatial::{Motion, Se3};

/// The frame in which a Jacobian expresses velocities (Pinocchio's `ReferenceFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// Twist of the frame seen at its own origin, in its own axes (`LOCAL`).
    Local,
    /// Spatial twist seen at the world origin, in world axes (`WORLD`).
    World,
    /// Twist of the frame seen at its own origin, in world axes (`LOCAL_WORLD_ALIGNED`).
    LocalWorldAligned,
}

#[inline]
fn set_column(out: &mut Matrix6xX<f64>, col: usize, m: &Motion) {
    let mut c = out.column_mut(col);
    c.fixed_rows_mut::<3>(0).copy_from(&m.linear);
    c.fixed_rows_mut::<3>(3).copy_from(&m.angular);
}

#[inline]
fn column(j: &Matrix6xX<f64>, col: usize) -> Motion {
    let c = j.column(col);
    Motion::new(
        c.fixed_rows::<3>(0).into_owned(),
        c.fixed_rows::<3>(3).into_owned(),
    )
}

/// World twist columns of the six base DoFs: `o_m_0.act(e_i)`.
#[inline]
pub(crate) fn base_column(o_m_0: &Se3, i: usize) -> Motion {
    let mut unit = Motion::zero();
    if i < 3 {
        unit.linear[i] = 1.0;
    } else {
        unit.angular[i - 3] = 1.0;
    }
    o_m_0.act_motion(&unit)
}

/// Forward kinematics, then the world Jacobian of every DoF into `data.j` (6 × nv).
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &DVector<f64>) {
    forward_kinematics(model, data, q);
    fill_joint_jacobians(model, data);
}

/// `data.j` from `data.o_m_i`.
pub(crate) fn fill_joint_jacobians(model: &Model, data: &mut Data) {
    for i in 0..6 {
        let col = base_column(&data.o_m_i[0], i);
        set_column(&mut data.j, i, &col);
    }
    for k in 1..model.n_bodies() {
        let col = data.o_m_i[k].act_motion(&model.bodies[k].motion_subspace);
        set_column(&mut data.j, Model::dof(k), &col);
    }
}

/// Jacobian of `frame` in `reference` into `out` (6 × nv) from `data.j` and `data.o_m_i`:
/// call [`compute_joint_jacobians`] first (Pinocchio's `getFrameJacobian`). Also updates
/// `data.o_m_f[frame]`.
pub fn frame_jacobian(
    model: &Model,
    data: &mut Data,
    frame: FrameIndex,
    reference: ReferenceFrame,
    out: &mut Matrix6xX<f64>,
) {
    assert_eq!(
        out.ncols(),
        model.nv(),
        "Jacobian has the wrong number of columns"
    );
    let o_m_f = update_frame_placement(model, data, frame);
    out.fill(0.0);
    let express = |m: Motion| -> Motion {
        match reference {
            ReferenceFrame::World => m,
            ReferenceFrame::Local => o_m_f.act_inv_motion(&m),
            ReferenceFrame::LocalWorldAligned => {
                Motion::new(m.linear + m.angular.cross(&o_m_f.translation), m.angular)
            }
        }
    };
    let mut body = model.frames[frame].body;
    while body > 0 {
        let dof = Model::dof(body);
        set_column(out, dof, &express(column(&data.j, dof)));
        body = model.bodies[body].parent;
    }
    for i in 0..6 {
        set_column(out, i, &express(column(&data.j, i)));
    }
}

/// Forward kinematics, then the Jacobian of one frame into `out`, computing only the columns
/// of the DoFs that support it (Pinocchio's `computeFrameJacobian`).
pub fn compute_frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    frame: FrameIndex,
    reference: ReferenceFrame,
    out: &mut Matrix6xX<f64>,
) {
    forward_kinematics(model, data, q);
    let mut body = model.frames[frame].body;
    while body > 0 {
        let col = data.o_m_i[body].act_motion(&model.bodies[body].motion_subspace);
        set_column(&mut data.j, Model::dof(body), &col);
        body = model.bodies[body].parent;
    }
    for i in 0..6 {
        let col = base_column(&data.o_m_i[0], i);
        set_column(&mut data.j, i, &col);
    }
    frame_jacobian(model, data, frame, reference, out);
}
