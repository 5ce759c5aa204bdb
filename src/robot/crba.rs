//! Composite rigid-body algorithm: the joint-space inertia matrix M(q) (Featherstone §6.2,
//! table 6.2; Pinocchio `crba`).

use nalgebra::DVector;

use super::data::Data;
use super::kinematics::forward_kinematics;
use super::model::Model;

/// Fills `data.m` (nv × nv, both triangles) with M(q), joint armature on the diagonal.
///
/// Walks each DoF's ancestors only, so the cost is O(n · depth) instead of O(n²) products.
pub fn crba(model: &Model, data: &mut Data, q: &DVector<f64>) {
    forward_kinematics(model, data, q);
    let nb = model.n_bodies();
    for k in 0..nb {
        data.ycrb[k] = model.bodies[k].inertia;
    }
    data.m.fill(0.0);
    for k in (1..nb).rev() {
        let body = &model.bodies[k];
        let dof = Model::dof(k);
        // F = I^c_k S_k, carried up the ancestors: M[j, k] = S_jᵀ F.
        let mut force = data.ycrb[k].mul_motion(&body.motion_subspace);
        data.m[(dof, dof)] = body.motion_subspace.dot(&force) + model.joints[k - 1].armature;
        let mut j = k;
        loop {
            force = data.li_m_i[j].act_force(&force);
            j = model.bodies[j].parent;
            if j == 0 {
                for r in 0..3 {
                    data.m[(r, dof)] = force.linear[r];
                    data.m[(r + 3, dof)] = force.angular[r];
                }
                break;
            }
            data.m[(Model::dof(j), dof)] = model.bodies[j].motion_subspace.dot(&force);
        }
        let parent = body.parent;
        let carried = data.li_m_i[k].act_inertia(&data.ycrb[k]);
        data.ycrb[parent] = data.ycrb[parent].add(&carried);
    }
    // The base block is the composite inertia of the whole robot in the base frame (S = 1₆).
    let base = data.ycrb[0].to_matrix();
    data.m.fixed_view_mut::<6, 6>(0, 0).copy_from(&base);
    let nv = model.nv();
    for c in 0..nv {
        for r in (c + 1)..nv {
            data.m[(r, c)] = data.m[(c, r)];
        }
    }
}
