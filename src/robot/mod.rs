//! Robot model: URDF → kinematic tree, kinematics, dynamics, centroidal terms (DESIGN §6.1).
//!
//! Laid out as Pinocchio: an immutable [`Model`] built from a URDF, a reusable [`Data`]
//! workspace, and one file per algorithm, each a free function `algo(model, data, q, …)` that
//! writes its result into `data` and allocates nothing.
//!
//! # Conventions (Pinocchio's, so results compare entry by entry)
//!
//! - **Floating base**: a free flyer carries the URDF root link. Configuration
//!   `q = [x, y, z, qx, qy, qz, qw, q_1 … q_n]` (nq = 7 + n): base position in the world and
//!   unit quaternion of its orientation. Velocity `v = [v_x, v_y, v_z, ω_x, ω_y, ω_z, q̇_1 … q̇_n]`
//!   (nv = 6 + n): linear velocity of the base origin and angular velocity, both in the base
//!   frame. Configurations move by [`integrate`] on SE(3) × ℝⁿ.
//! - **Spatial vectors** are `[linear; angular]`; forces are moments about the frame origin.
//! - **Gravity** is (0, 0, −9.81) m/s² in the world frame.
//! - **Joints**: `revolute`, `continuous` (one coordinate, unbounded — Pinocchio uses a
//!   cos/sin pair instead) and `prismatic`; `fixed` joints merge their child link into the
//!   parent body (inertias added); `floating`, `planar`, `spherical` are refused.
//! - **Joint order** in q and v: depth-first preorder from the root, siblings in byte order of
//!   their joint names. That is Pinocchio's order (urdfdom keeps joints in a `std::map`).
//!   Look joints up with [`Model::joint_index`].
//! - **Frames**: every link, every fixed joint and every actuated joint is a named [`Frame`]
//!   ([`Model::frame_index`]); a link's frame is its URDF frame, an actuated joint's frame is
//!   its child link's frame.
//! - **Jacobians** ([`ReferenceFrame`]) follow Pinocchio's `getFrameJacobian`: `World` gives the
//!   spatial twist at the world origin, `Local` the frame's twist in its own axes,
//!   `LocalWorldAligned` the frame's twist at its origin in world axes.
//! - **Centroidal**: `A_G` maps v to `[linear; angular]` momentum about the CoM in world axes.
//! - **Mass**: a body moved by a joint or by the base must have positive mass after merging
//!   (a link without `<inertial>` counts as massless, as in Pinocchio, and is allowed only when
//!   its body gets mass from other links); rotational inertias must be positive definite and
//!   satisfy the triangle inequality. [`LoadOptions::allow_massless_bodies`] relaxes the mass
//!   rule to Pinocchio's for third-party models (romeo's fingers have no `<inertial>`).
//! - **Armature** ([`Model::with_armature`], default 0) is added to M's diagonal and to the
//!   RNEA's τ (`armature · a`), as in Pinocchio 3.
//!
//! # Calling the algorithms
//!
//! Each `algo(model, data, q, …)` runs the forward kinematics it needs itself, so calls are
//! independent; only [`frame_jacobian`] and [`update_frame_placements`] read what an earlier
//! call left in `data` ([`compute_joint_jacobians`] / [`crba`], resp.
//! [`forward_kinematics`]), as Pinocchio's `getFrameJacobian` does. Results: [`crba`] →
//! `data.m` (and `data.j`), [`rnea`] → `data.tau`, [`nonlinear_effects`] → `data.nle`,
//! [`compute_generalized_gravity`] → `data.g`, [`ccrba`] → `data.ag`, `data.hg`, `data.com`,
//! `data.vcom`, [`ccrba_with_drift`] → also `data.dag_v` (and `data.v`, `data.a` as
//! [`compute_acceleration_drift`] leaves them), [`jacobian_center_of_mass`] →
//! `data.jcom`, [`compute_acceleration_drift`] → `data.v`, `data.a` at q̈ = 0 (read a frame's
//! `J̇ v` with [`frame_acceleration_drift`]), frame placements → `data.o_m_f`.
//!
//! A `Data` belongs to the model it was made for. q, v, a are `DVector<f64>` of the sizes
//! above; a wrong length panics (a programming
//! error, not user input). User input — the URDF — never panics: [`UrdfError`] names the
//! file and the link or joint.
//!
//! # Speed
//!
//! Fixed-size spatial algebra ([`spatial`]), per-body constants precomputed in [`Model`]
//! (axis-aligned revolute joints take a cheaper transform), the tree's sparsity (ancestor
//! walks, contiguous subtrees), and no allocation after [`Data::new`]
//! (`tests/models/robot_no_alloc.rs`). `benches/dynamics.rs` compares with Pinocchio.

mod centroidal;
mod com;
mod crba;
mod data;
mod energy;
mod file;
mod frame_acceleration;
mod jacobian;
mod joint_configuration;
mod kinematics;
mod model;
mod nominal;
mod rnea;
pub mod spatial;
mod urdf;

pub use centroidal::{ccrba, ccrba_with_drift};
pub use com::{center_of_mass, center_of_mass_with_velocity, jacobian_center_of_mass};
pub use crba::crba;
pub use data::Data;
pub use energy::kinetic_energy;
pub use file::{RobotFileError, load_robot};
pub use frame_acceleration::{compute_acceleration_drift, frame_acceleration_drift};
pub use jacobian::{
    ReferenceFrame, compute_frame_jacobian, compute_joint_jacobians, frame_jacobian,
};
pub use joint_configuration::{difference, integrate, randomize_joint_positions};
pub use kinematics::{
    forward_kinematics, forward_kinematics_with_velocity, frames_forward_kinematics,
    update_frame_placement, update_frame_placements,
};
pub use model::{ArmatureError, Frame, FrameIndex, FrameKind, GRAVITY, Joint, JointKind, Model};
pub use nominal::{
    HEAD_CAMERA, MissingFrame, NOMINAL_PELVIS_HEIGHT, fingers_in_palm, gaze_at, nadia_urdf_path,
    nominal_configuration, standing_configuration,
};
pub use rnea::{compute_generalized_gravity, nonlinear_effects, rnea};
pub use spatial::{Force, Inertia, Motion, Se3};
pub use urdf::{LoadOptions, UrdfError, UrdfErrorKind};
