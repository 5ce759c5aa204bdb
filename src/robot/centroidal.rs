//! Centroidal momentum matrix `A_G` and drift `Ȧ_G v` (Orin, Goswami & Lee, "Centroidal
//! dynamics of a humanoid robot", Auton. Robots 2013; Pinocchio `ccrba`, `dccrba`,
//! `computeCentroidalMomentumTimeVariation`).
//!
//! Column i of `A_G` is the momentum of the subtree moved by DoF i, `I^c_i (o_m_i S_i)` with
//! world composite inertias, its moment taken about the CoM. The drift is the rate of change of
//! `h_G` at zero joint acceleration, `Σ_k (I_k a_k + v_k ×* I_k v_k)` with the velocity-product
//! accelerations `a_k`, moved to the CoM (`ċ × m ċ = 0`, so moving the point adds nothing).

use nalgebra::DVector;

use super::data::Data;
use super::frame_acceleration::velocity_product_accelerations;
use super::jacobian::base_column;
use super::kinematics::forward_kinematics;
use super::model::Model;
use super::spatial::Force;

/// World composite inertias `data.o_ycrb` and the CoM from `data.o_m_i`.
pub(crate) fn world_composite_inertias(model: &Model, data: &mut Data) {
    let nb = model.n_bodies();
    for k in 0..nb {
        data.o_ycrb[k] = data.o_m_i[k].act_inertia(&model.bodies[k].inertia);
    }
    for k in (1..nb).rev() {
        let parent = model.bodies[k].parent;
        data.o_ycrb[parent] = data.o_ycrb[parent].add(&data.o_ycrb[k]);
    }
    data.com = data.o_ycrb[0].com;
    data.mass = data.o_ycrb[0].mass;
}

#[inline]
fn set_column(data: &mut Data, col: usize, f: &Force) {
    let mut c = data.ag.column_mut(col);
    c.fixed_rows_mut::<3>(0).copy_from(&f.linear);
    c.fixed_rows_mut::<3>(3).copy_from(&f.angular);
}

/// Fills `data.ag` (A_G), `data.hg` (h_G = A_G v), `data.com`, `data.vcom` for (q, v).
pub fn ccrba(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    assert_eq!(v.len(), model.nv(), "v has the wrong length");
    forward_kinematics(model, data, q);
    world_composite_inertias(model, data);
    let com = data.com;
    for i in 0..6 {
        let twist = base_column(&data.o_m_i[0], i);
        let column = data.o_ycrb[0].mul_motion(&twist).moment_about(&com);
        set_column(data, i, &column);
    }
    for k in 1..model.n_bodies() {
        let twist = data.o_m_i[k].act_motion(&model.bodies[k].motion_subspace);
        let column = data.o_ycrb[k].mul_motion(&twist).moment_about(&com);
        set_column(data, Model::dof(k), &column);
    }
    data.hg = &data.ag * v;
    data.vcom = data.hg.fixed_rows::<3>(0) / data.mass;
}

/// [`ccrba`], then the drift `data.dag_v = Ȧ_G v`. Leaves in `data.v` and `data.a` what
/// [`super::compute_acceleration_drift`] would (the same pass), so that
/// [`super::frame_acceleration_drift`] can follow it directly.
pub fn ccrba_with_drift(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    ccrba(model, data, q, v);
    velocity_product_accelerations(model, data, v);
    let base_inertia = &model.bodies[0].inertia;
    let v0 = data.v[0];
    let mut total = data.o_m_i[0].act_force(&v0.cross_force(&base_inertia.mul_motion(&v0)));
    for k in 1..model.n_bodies() {
        let inertia = &model.bodies[k].inertia;
        let (twist, acc) = (data.v[k], data.a[k]);
        let f = inertia.mul_motion(&acc) + twist.cross_force(&inertia.mul_motion(&twist));
        total += data.o_m_i[k].act_force(&f);
    }
    let drift = total.moment_about(&data.com);
    data.dag_v.fixed_rows_mut::<3>(0).copy_from(&drift.linear);
    data.dag_v.fixed_rows_mut::<3>(3).copy_from(&drift.angular);
}
