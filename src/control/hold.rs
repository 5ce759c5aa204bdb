//! A joint-space holding controller: PD to a reference posture plus a gravity feedforward for
//! a robot standing on both soles. It is the plant's reference load for the stand test and the
//! plant benchmark, and the whole-body controller's safe hold; not the paper's whole-body
//! controller (that is [`super::wbc`]).
//!
//! `τ = τ_ff(q) + K_p (q_ref − q) − K_d q̇`, with the feedforward
//! `τ_ff = [g(q) − Σ_s J_sᵀ w_s]_joints`: the generalized gravity of [`crate::robot`] at the
//! measured configuration minus what the ground carries. The sole wrenches `w_s` (6 each,
//! `LocalWorldAligned` at the sole origins, `J_s` the sole Jacobians) are the least-squares
//! solution of the six floating-base rows `g_base = Σ_s J_s,baseᵀ w_s`, so that `(τ_ff, w)` is
//! a static equilibrium of the measured posture: the base needs no wrench from nowhere.
//! Without the contact term the legs would be compensated as if they hung from the pelvis.

use nalgebra::{DVector, Matrix6, Matrix6xX, SMatrix, Vector6};

use crate::robot::{
    Data, FrameIndex, Model, ReferenceFrame, compute_generalized_gravity, compute_joint_jacobians,
    crba, frame_jacobian,
};
use crate::sim::{PlantError, check_vector};

/// Per-joint PD gains (joint order).
#[derive(Debug, Clone, PartialEq)]
pub struct JointHoldGains {
    /// Stiffness, N·m/rad.
    pub kp: DVector<f64>,
    /// Damping, N·m·s/rad.
    pub kd: DVector<f64>,
}

impl JointHoldGains {
    /// Gains by one rule for every joint: the stiffness reaches the joint's effort limit at a
    /// position error of `saturation_error` (rad), `kp = τ_max / e_sat`, so strong joints are
    /// stiff and weak ones soft; the damping is `kd = 2 ζ √(kp I)` with `I = 1 / (M⁻¹)_ii`
    /// at `q_ref` (armature included in M): the inertia the joint sees when the base and every
    /// other joint move freely, the lightest load it can have. Sizing the damping on that load
    /// keeps the explicit damping of the plant's step stable: with the heavier
    /// `M_ii` (the rest of the robot locked) the largest eigenvalue of `dt M⁻¹ K_d` on
    /// nadia at the nominal pose is 3.2, beyond the explicit limit of 2, and the legs chatter
    /// tick to tick; with `1 / (M⁻¹)_ii` it is 0.77.
    pub fn from_effort_limits(
        model: &Model,
        q_ref: &DVector<f64>,
        armature: f64,
        saturation_error: f64,
        damping_ratio: f64,
    ) -> Result<JointHoldGains, PlantError> {
        check_vector("q_ref", q_ref, model.nq())?;
        for (field, value) in [
            ("armature", armature),
            ("saturation_error", saturation_error),
            ("damping_ratio", damping_ratio),
        ] {
            if !(value.is_finite() && value >= 0.0) || (field != "armature" && value == 0.0) {
                return Err(PlantError::InvalidConfig {
                    field,
                    value: value.to_string(),
                    expected: "a finite positive value (armature may be 0)",
                });
            }
        }
        let mut data = Data::new(model);
        crba(model, &mut data, q_ref);
        let n = model.n_joints();
        let mut mass = data.m.clone();
        for i in 0..n {
            mass[(6 + i, 6 + i)] += armature;
        }
        // M is symmetric positive definite for a valid model (CRBA of positive inertias).
        let inverse = mass
            .cholesky()
            .ok_or_else(|| PlantError::InvalidConfig {
                field: "model",
                value: model.name().to_string(),
                expected: "a positive definite mass matrix at q_ref",
            })?
            .inverse();
        let mut kp = DVector::zeros(n);
        let mut kd = DVector::zeros(n);
        for (i, joint) in model.joints().iter().enumerate() {
            let inertia = 1.0 / inverse[(6 + i, 6 + i)];
            kp[i] = joint.effort_limit / saturation_error;
            kd[i] = 2.0 * damping_ratio * (kp[i] * inertia).sqrt();
        }
        Ok(JointHoldGains { kp, kd })
    }
}

/// PD + two-sole gravity feedforward toward a fixed posture (see the module documentation).
/// Owns its workspace: [`JointHold::torques`] allocates nothing.
#[derive(Debug, Clone)]
pub struct JointHold {
    q_ref: DVector<f64>,
    gains: JointHoldGains,
    soles: [FrameIndex; 2],
    data: Data,
    jacobians: [Matrix6xX<f64>; 2],
    tau: DVector<f64>,
}

impl JointHold {
    /// A controller holding `q_ref` with the weight carried by the two `soles` (frame names).
    pub fn new(
        model: &Model,
        q_ref: DVector<f64>,
        gains: JointHoldGains,
        soles: [&str; 2],
    ) -> Result<JointHold, PlantError> {
        check_vector("q_ref", &q_ref, model.nq())?;
        check_vector("kp", &gains.kp, model.n_joints())?;
        check_vector("kd", &gains.kd, model.n_joints())?;
        let find = |name: &str| {
            model
                .frame_index(name)
                .ok_or_else(|| PlantError::NoSuchLink {
                    name: name.to_string(),
                    purpose: "sole frame of the holding controller",
                })
        };
        Ok(JointHold {
            soles: [find(soles[0])?, find(soles[1])?],
            q_ref,
            gains,
            data: Data::new(model),
            jacobians: [Matrix6xX::zeros(model.nv()), Matrix6xX::zeros(model.nv())],
            tau: DVector::zeros(model.n_joints()),
        })
    }

    /// The reference posture.
    pub fn reference(&self) -> &DVector<f64> {
        &self.q_ref
    }

    /// The gains.
    pub fn gains(&self) -> &JointHoldGains {
        &self.gains
    }

    /// Joint torques for the measured state `(q, v)`.
    pub fn torques(&mut self, model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> &DVector<f64> {
        compute_generalized_gravity(model, &mut self.data, q);
        compute_joint_jacobians(model, &mut self.data, q);
        let n = model.n_joints();
        for (s, &sole) in self.soles.iter().enumerate() {
            frame_jacobian(
                model,
                &mut self.data,
                sole,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jacobians[s],
            );
        }
        // Base rows: g_base = Aᵀ w with A = [J_L,base; J_R,base] (12 × 6); least-norm
        // w = A (AᵀA)⁻¹ g_base. AᵀA is positive definite while the soles are apart.
        let mut a = SMatrix::<f64, 12, 6>::zeros();
        for s in 0..2 {
            a.fixed_view_mut::<6, 6>(6 * s, 0)
                .copy_from(&self.jacobians[s].fixed_columns::<6>(0));
        }
        let g_base = Vector6::from_iterator(self.data.g.rows(0, 6).iter().copied());
        let normal: Matrix6<f64> = a.transpose() * a;
        let wrenches = match normal.cholesky() {
            Some(c) => a * c.solve(&g_base),
            None => SMatrix::<f64, 12, 1>::zeros(),
        };
        for i in 0..n {
            let mut carried = 0.0;
            for s in 0..2 {
                for r in 0..6 {
                    carried += self.jacobians[s][(r, 6 + i)] * wrenches[6 * s + r];
                }
            }
            self.tau[i] = self.data.g[6 + i] - carried;
        }
        for i in 0..n {
            self.tau[i] +=
                self.gains.kp[i] * (self.q_ref[7 + i] - q[7 + i]) - self.gains.kd[i] * v[6 + i];
        }
        &self.tau
    }
}
