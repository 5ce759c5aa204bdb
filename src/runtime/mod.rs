//! One trial, written once (DESIGN §1): [`run_trial`] runs a [`TrialSetup`] as a [`TrialSpec`]
//! says, driven by any [`crate::operator::Operator`], and returns its [`TrialOutcome`]. It is
//! the only loop in the crate that steps a plant inside a trial; every study is a plan of rows,
//! each a `run_trial`.
//!
//! The loop, per 1 ms base tick:
//!
//! ```text
//!  head camera ──estimate──> assistance ──palm target──┐          (every tick, with the assistance)
//!  driver <──displayed scene── plant, door, panel      │          (every 5 ms control tick)
//!  driver ──controllers──> assistance ─────────────────┤
//!  driver ──stream───────────────────────────────────> IK (ghost) ──> WBC (2 ms) ──> plant
//!                                                          metrics <── plant (after the step)
//! ```
//!
//! Beside it: the control chain ([`chain`]), what a trial measures ([`metrics`],
//! [`attempts`]), ground truth sealed from the driver and the assistance ([`truth`]), what it
//! keeps for looking at afterwards ([`scene`]), and one error ([`RunError`]).

pub mod attempts;
mod camera;
pub mod chain;
mod error;
pub mod metrics;
mod outcome;
mod run;
pub mod scene;
mod setup;
mod spec;
pub mod truth;

pub use attempts::{Attempt, FailureKind, PUSHED_M};
pub use chain::ControlChain;
pub use error::RunError;
pub use metrics::{BalanceMonitor, FALL_DROP, LIFT_THRESHOLD, TrialFigures};
pub use outcome::{AssistanceRecord, DoorFigures, PalmTracking, TrialOutcome, WallTimes};
pub use run::run_trial;
pub use scene::{HISTORY_EVERY_TICKS, SceneTrack, TrialSample};
pub use setup::{SetupAssistance, SetupDoor, TrialSettings, TrialSetup};
pub use spec::{PalmPush, Recording, TrialSpec};
