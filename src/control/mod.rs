//! The control chain (DESIGN §6.2; paper §II-G): QPs behind one interface ([`qp`]), the IK QP
//! that streams the ghost robot ([`ik`]), and minimum-jerk references for targets
//! ([`reference`]). The whole-body momentum QP comes next (issue 4).

pub mod ik;
pub mod qp;
pub mod reference;

pub use ik::{FrameTarget, IkError, IkOutput, IkSettings, IkSolver, IkTargets};
pub use qp::{ClarabelQp, ClarabelSettings, QpProblem, QpSolution, QpSolver, QpStatus};
pub use reference::MinimumJerkPose;
