//! Composite rigid-body algorithm: the joint-space inertia matrix M(q) (Featherstone §6.2;
//! Pinocchio `crba`, world-frame variant).
//!
//! With world Jacobian columns `J_i` and world composite inertias `I^c_i` (the subtree of
//! DoF i's body), `M[i, j] = J_iᵀ I^c_j J_j` for every j in i's subtree, and 0 for DoFs on
//! different branches. Composites in the world frame add without transforms, and the subtree
//! of a body is a contiguous range of DoFs (depth-first numbering), so each row is a run of
//! 6-vector dot products.

use nalgebra::{DVector, Vector6};

use super::data::Data;
use super::jacobian::fill_joint_jacobians;
use super::kinematics::forward_kinematics;
use super::model::Model;

/// Fills `data.m` (nv × nv, both triangles) with M(q), joint armature on the diagonal.
/// Also leaves the world joint Jacobian in `data.j`.
pub fn crba(model: &Model, data: &mut Data, q: &DVector<f64>) {
    forward_kinematics(model, data, q);
    fill_joint_jacobians(model, data);
    let nb = model.n_bodies();
    for k in 0..nb {
        data.o_ycrb_matrix[k] = data.o_m_i[k]
            .act_inertia(&model.bodies[k].inertia)
            .to_matrix();
    }
    // Entries between DoFs on different branches are never written: they stay at the zero
    // that `Data::new` put there.
    for k in (1..nb).rev() {
        let body = &model.bodies[k];
        let dof = Model::dof(k);
        let end = Model::dof(body.subtree_end);
        let s: Vector6<f64> = data.j.fixed_view::<6, 1>(0, dof).into_owned();
        let momentum = data.o_ycrb_matrix[k] * s;
        data.subtree_momenta.set_column(dof, &momentum);
        data.m[(dof, dof)] = s.dot(&momentum) + model.joints[k - 1].armature;
        for c in (dof + 1)..end {
            let value = s.dot(&data.subtree_momenta.fixed_view::<6, 1>(0, c));
            data.m[(dof, c)] = value;
            data.m[(c, dof)] = value;
        }
        let composite = data.o_ycrb_matrix[k];
        data.o_ycrb_matrix[body.parent] += composite;
    }
    // Base rows: J_0ᵀ (I^c_j J_j), with J_0 the base's 6 world columns.
    let j0 = data.j.fixed_view::<6, 6>(0, 0).into_owned();
    let base_block = j0.transpose() * data.o_ycrb_matrix[0] * j0;
    for r in 0..6 {
        for c in r..6 {
            data.m[(r, c)] = base_block[(r, c)];
            data.m[(c, r)] = base_block[(r, c)];
        }
    }
    for c in 6..model.nv() {
        let column = j0.transpose() * data.subtree_momenta.fixed_view::<6, 1>(0, c);
        for r in 0..6 {
            data.m[(r, c)] = column[r];
            data.m[(c, r)] = column[r];
        }
    }
}
