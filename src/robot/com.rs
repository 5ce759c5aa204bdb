//! Centre of mass, its velocity and its Jacobian (Pinocchio `centerOfMass`,
//! `jacobianCenterOfMass`), all in the world frame.

use nalgebra::{DVector, Vector3};

use super::centroidal::world_composite_inertias;
use super::data::Data;
use super::jacobian::base_column;
use super::kinematics::{forward_kinematics, propagate_velocities};
use super::model::Model;
use super::spatial::Motion;

/// `data.com` for configuration q.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &DVector<f64>) {
    forward_kinematics(model, data, q);
    let mut weighted = Vector3::zeros();
    for (body, o_m_i) in model.bodies.iter().zip(&data.o_m_i) {
        weighted += o_m_i.transform_point(&body.inertia.com) * body.inertia.mass;
    }
    data.mass = model.total_mass;
    data.com = weighted / model.total_mass;
}

/// `data.com` and `data.vcom` for (q, v); body twists land in `data.v`.
pub fn center_of_mass_with_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) {
    center_of_mass(model, data, q);
    propagate_velocities(model, data, v);
    let mut momentum = Vector3::zeros();
    for ((body, o_m_i), twist) in model.bodies.iter().zip(&data.o_m_i).zip(&data.v) {
        let local = twist.linear + twist.angular.cross(&body.inertia.com);
        momentum += o_m_i.rotation * local * body.inertia.mass;
    }
    data.vcom = momentum / model.total_mass;
}

/// `data.jcom` (3 × nv) and `data.com`: column i is the CoM velocity from a unit rate of DoF i,
/// the subtree's share of the mass times the velocity of the subtree's CoM.
pub fn jacobian_center_of_mass(model: &Model, data: &mut Data, q: &DVector<f64>) {
    forward_kinematics(model, data, q);
    world_composite_inertias(model, data);
    let total = data.mass;
    let column = |twist: &Motion, sub_mass: f64, sub_com: &Vector3<f64>| {
        (twist.linear + twist.angular.cross(sub_com)) * (sub_mass / total)
    };
    for i in 0..6 {
        let c = column(
            &base_column(&data.o_m_i[0], i),
            data.o_ycrb[0].mass,
            &data.o_ycrb[0].com,
        );
        data.jcom.set_column(i, &c);
    }
    for k in 1..model.n_bodies() {
        let twist = data.o_m_i[k].act_motion(&model.bodies[k].motion_subspace);
        let c = column(&twist, data.o_ycrb[k].mass, &data.o_ycrb[k].com);
        data.jcom.set_column(Model::dof(k), &c);
    }
}
