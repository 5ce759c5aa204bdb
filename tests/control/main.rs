//! The control chain: the QP interface and the active-set solver against Clarabel, the IK QP
//! on nadia.urdf (kinematics only), and the whole-body controller on the rapier plant (stand,
//! reaches, push, punch, infeasible task sets, no allocation per tick).

#[path = "../support/mod.rs"]
mod support;

mod control_active_set;
mod control_ik;
mod control_qp;
mod sim_wbc;
mod sim_wbc_alloc;
