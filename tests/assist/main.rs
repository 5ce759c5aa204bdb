//! Assistance and the synthetic operator, without a plant: affordance templates, the
//! ProMP-to-template blending, the interface's state machine, prediction in the estimated
//! object frame; the operator's profiles, motor model and awareness.

#[path = "../support/mod.rs"]
mod support;

mod assist_affordance;
mod assist_blend;
mod assist_interface;
mod assist_predict;
mod operator_awareness;
mod operator_motor;
mod operator_profile;
