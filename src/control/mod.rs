//! The control chain (DESIGN §6.2; paper §II-G): QPs behind one interface ([`qp`]; Clarabel as
//! the reference, a warm-started dense active-set solver for the ticks, [`active_set`]), the IK
//! QP that streams the ghost robot ([`ik`]), minimum-jerk references for targets
//! ([`reference`](mod@reference)), the whole-body momentum QP that turns the ghost into joint
//! torques ([`wbc`]), and the joint PD + gravity hold it falls back on ([`hold`]).

pub mod active_set;
mod dense;
pub mod hold;
pub mod ik;
pub mod qp;
pub mod reference;
pub mod wbc;

pub use active_set::{ActiveSetQp, ActiveSetSettings, Constraint, SolveStart};
pub use hold::{JointHold, JointHoldGains};
pub use ik::{FrameTarget, IkError, IkOutput, IkSettings, IkSolver, IkTargets};
pub use qp::{ClarabelQp, ClarabelSettings, QpProblem, QpSolution, QpSolver, QpStatus};
pub use reference::MinimumJerkPose;
pub use wbc::{
    WbcCommand, WbcError, WbcOutput, WbcReferences, WbcSettings, WbcTickTimes, WholeBodyController,
};
