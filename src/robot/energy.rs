//! Kinetic energy `½ vᵀ M v`, summed body by body (Pinocchio `computeKineticEnergy`).

use nalgebra::DVector;

use super::data::Data;
use super::kinematics::forward_kinematics_with_velocity;
use super::model::Model;

/// Kinetic energy for (q, v), also stored in `data.kinetic_energy`.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) -> f64 {
    forward_kinematics_with_velocity(model, data, q, v);
    let energy = 0.5
        * model
            .bodies
            .iter()
            .zip(&data.v)
            .map(|(body, twist)| twist.dot(&body.inertia.mul_motion(twist)))
            .sum::<f64>();
    data.kinetic_energy = energy;
    energy
}
