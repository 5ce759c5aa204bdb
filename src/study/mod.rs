//! Studies and developer runs over the whole stack (DESIGN §8). [`scripted`]: the scripted
//! stand, reach, push and punch runs of the control chain on the rapier plant (issue 4).

pub mod scripted;

pub use scripted::{Script, TrialError, TrialFigures, TrialOptions, run_script};
