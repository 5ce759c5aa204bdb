//! Whole trials: the trial loop itself (on the default plant, MuJoCo; rapier in a build with
//! `--no-default-features`), the scripted door openings (on rapier; tests/mujoco has them on
//! MuJoCo), the assisted robot's autonomy loop, synthetic operators' trials, and the training phase that makes their task models.
//! The slowest tests of the suite, several of them, so both test threads stay busy.

#[path = "../support/mod.rs"]
mod support;

mod assist_autonomy;
mod link;
mod operator_trial;
mod runtime;
mod sim_door_opening;
mod training;
