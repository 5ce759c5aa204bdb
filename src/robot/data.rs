//! The reusable workspace of the algorithms (Pinocchio's `Data`). Sized once by
//! [`Data::new`]; the algorithms write their results into its fields and allocate nothing.
//!
//! Field names follow Pinocchio: `li_m_i[k]` is body k in its parent's frame (`liMi`),
//! `o_m_i[k]` body k in the world (`oMi`), `o_m_f[f]` frame f in the world (`oMf`).

use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3, Vector6};

use super::model::Model;
use super::spatial::{Force, Inertia, Motion, Se3};

#[derive(Debug, Clone)]
pub struct Data {
    /// Body placements relative to the parent body (base: relative to the world).
    pub li_m_i: Vec<Se3>,
    /// Body placements in the world.
    pub o_m_i: Vec<Se3>,
    /// Frame placements in the world (after [`super::update_frame_placements`]).
    pub o_m_f: Vec<Se3>,
    /// Body twists in the body frame.
    pub v: Vec<Motion>,
    /// Body spatial accelerations in the body frame (gravity included by the RNEA).
    pub a: Vec<Motion>,
    /// Body wrenches in the body frame (RNEA: transmitted through each body's joint).
    pub f: Vec<Force>,
    /// Composite rigid-body inertias of each subtree, world frame (centroidal, CoM Jacobian).
    pub o_ycrb: Vec<Inertia>,
    /// Joint torques from [`super::rnea`].
    pub tau: DVector<f64>,
    /// Non-linear effects `h(q, v)` from [`super::nonlinear_effects`].
    pub nle: DVector<f64>,
    /// Generalized gravity `g(q)` from [`super::compute_generalized_gravity`].
    pub g: DVector<f64>,
    /// Joint-space inertia matrix from [`super::crba`], full and symmetric.
    pub m: DMatrix<f64>,
    /// World Jacobian of every joint: column i is the twist, at the world origin in world
    /// axes, that unit rate of DoF i gives its body ([`super::compute_joint_jacobians`]).
    pub j: Matrix6xX<f64>,
    /// Centroidal momentum matrix `A_G` ([linear; angular] about the CoM, world axes).
    pub ag: Matrix6xX<f64>,
    /// Centroidal momentum `h_G = A_G v`.
    pub hg: Vector6<f64>,
    /// Centroidal momentum drift `Ȧ_G v` (Pinocchio's `dAg v`).
    pub dag_v: Vector6<f64>,
    /// Centre of mass, world frame.
    pub com: Vector3<f64>,
    /// Centre-of-mass velocity, world frame.
    pub vcom: Vector3<f64>,
    /// Centre-of-mass Jacobian (3 × nv, world frame).
    pub jcom: Matrix3xX<f64>,
    /// Total mass, kg.
    pub mass: f64,
    /// Kinetic energy from [`super::kinetic_energy`].
    pub kinetic_energy: f64,
    /// CRBA scratch: world composite inertias as 6×6 matrices.
    pub(crate) o_ycrb_matrix: Vec<Matrix6<f64>>,
    /// CRBA scratch: column i is the world momentum `I^c_i J_i` of DoF i's subtree.
    pub(crate) subtree_momenta: Matrix6xX<f64>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Data {
        let nb = model.n_bodies();
        let nv = model.nv();
        let nf = model.frames().len();
        Data {
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            o_m_f: vec![Se3::identity(); nf],
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            o_ycrb: vec![Inertia::zero(); nb],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            g: DVector::zeros(nv),
            m: DMatrix::zeros(nv, nv),
            j: Matrix6xX::zeros(nv),
            ag: Matrix6xX::zeros(nv),
            hg: Vector6::zeros(),
            dag_v: Vector6::zeros(),
            com: Vector3::zeros(),
            vcom: Vector3::zeros(),
            jcom: Matrix3xX::zeros(nv),
            mass: model.total_mass(),
            kinetic_energy: 0.0,
            o_ycrb_matrix: vec![Matrix6::zeros(); nb],
            subtree_momenta: Matrix6xX::zeros(nv),
        }
    }
}
