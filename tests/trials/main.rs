//! Whole trials on the rapier plant: the trial loop itself, the scripted door openings, the
//! assisted robot's autonomy loop, synthetic operators' trials, and the training phase that makes their task models.
//! The slowest tests of the suite, several of them, so both test threads stay busy.

#[path = "../support/mod.rs"]
mod support;

mod assist_autonomy;
mod operator_trial;
mod runtime;
mod sim_door_opening;
mod training;
