//! One trial, written once (DESIGN §1): [`run_trial`] runs a [`TrialSetup`] as a [`TrialSpec`]
//! says, driven by any [`crate::operator::Operator`], and returns its [`TrialOutcome`]. It is
//! the only loop in the crate that steps a plant inside a trial; every study is a plan of rows,
//! each a `run_trial`.
//!
//! The loop, per 1 ms base tick (the camera frames at 30 Hz, the driver and the IK at 200 Hz,
//! the WBC at 500 Hz):
//!
//! ```text
//!  1. head camera ──> perception's estimate of the door        (with the assistance)
//!  2. plant, door, panel ──displayed scene──> driver ──command   (control ticks)
//!       controllers ──> assistance ──> palm target + gripper   or   stream ──> targets
//!  3. targets ──> IK (ghost) ──> WBC ──> torques ──> plant step
//!  4. plant ──> metrics, door, attempts, stop?               (after every step)
//! ```
//!
//! Beside it: the control chain ([`chain`]), what a trial measures (`measure.rs`, with the
//! balance figures of [`metrics`] and the [`attempts`]), ground truth sealed from the driver
//! and the assistance ([`truth`]), what it keeps for looking at afterwards ([`scene`]), where the
//! wall-clock time goes (`profile.rs`), and one error ([`RunError`]).

pub mod attempts;
mod balance;
mod camera;
pub mod chain;
mod error;
pub mod link;
mod measure;
pub mod metrics;
mod outcome;
mod profile;
mod run;
pub mod scene;
mod setup;
mod spec;
pub mod truth;

pub use attempts::{Attempt, FailureKind, PUSHED_M};
pub use balance::BalanceSample;
pub use chain::ControlChain;
pub use error::RunError;
pub use metrics::{BalanceMonitor, FALL_DROP, LIFT_THRESHOLD, TrialFigures};
pub use outcome::{
    AssistanceRecord, DoorFigures, FaultKind, PalmTracking, TrialFault, TrialOutcome,
};
pub use profile::{TrialProfile, WallTimes};
pub use run::{QP_FAILING_LIMIT_S, TrialObserver, run_trial, run_trial_observed};
pub use scene::{HISTORY_EVERY_TICKS, SceneTrack, TrialSample};
pub use setup::{
    InjectedFault, InjectedFaultKind, SetupAssistance, SetupDoor, TrialSettings, TrialSetup,
};
pub use spec::{PalmPush, Recording, TrialSpec};
