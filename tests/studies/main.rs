//! The studies and the command line: the feasibility study's harness, the punch study, the
//! figures, the statistics' laws, MCAP recordings read back, and the ProMP commands and report
//! jobs run through the `teleassist` binary.

#[path = "../support/mod.rs"]
mod support;

mod promp_cli;
mod promp_jobs;
mod punch_fit;
mod record_mcap;
mod slurm_merge;
mod study_feasibility;
mod study_figures;
mod study_punch;
mod study_rerun;
mod study_resume;
mod study_statistics;
