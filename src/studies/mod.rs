//! The experiments (DESIGN §8), one file or folder each, every one a plan of rows run through
//! [`crate::runtime::run_trial`] and turned into rows and a report: the scripted runs of the
//! control chain ([`scripted`]), the scripted door openings ([`door_opening`]), the assisted
//! door runs and their sweep ([`assist_sweep`]), one synthetic operator's trial
//! ([`operator_trial`]) and many ([`operator_sweep`]), the feasibility study of paper Table II
//! ([`feasibility`]: plan, shards, report), the punch study of Table I ([`punch`]), the paper's
//! Figs. 4 and 5 ([`figures`]), the ProMP reports ([`promp_reports`]), with the statistics they
//! share ([`statistics`]) and the table of where a trial's wall time went ([`profile`]).

pub mod assist_sweep;
pub mod door_opening;
pub mod feasibility;
pub mod figures;
pub mod operator_sweep;
pub mod operator_trial;
pub mod profile;
pub mod promp_reports;
pub mod punch;
pub mod punch_choice;
pub mod punch_data;
pub mod punch_fit;
pub mod punch_sensitivity;
pub mod scripted;
pub mod statistics;
