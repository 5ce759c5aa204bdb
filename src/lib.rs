//! # teleassist
//!
//! A deterministic simulation testbed for the teleoperation-assistance system of Penco et al.,
//! "Mixed Reality Teleoperation Assistance for Direct Control of Humanoids" (IEEE RA-L 2024).
//!
//! Module map (dependencies point downward only; see `ARCHITECTURE.md`):
//!
//! - [`pose`] — SO(3)/SE(3) helpers shared by everything.
//! - [`random`] — seeded draws (standard normal, uniform) on the caller's RNG.
//! - [`promp`] — probabilistic movement primitives: basis, learning, conditioning,
//!   recognition, pose ProMPs, model files (paper §II-A–D).
//! - [`robot`] — URDF → kinematic tree, kinematics, dynamics and centroidal terms (DESIGN §6.1).
//! - [`sim`] — the `Plant` trait and the rapier multibody backend (DESIGN §6.3).
//! - [`scenario`] — scenario files: schema, loading, validation (DESIGN §9).
//! - [`assist`] — the assistance stack: ProMP-to-template blending (paper §II-F).
//! - [`control`] — QP interface and Clarabel backend, the IK QP (kinematics streaming), references
//!   (DESIGN §6.2), the whole-body momentum QP.
//! - [`operator`] — synthetic operators: population profiles, seeded draws, the motor model
//!   (minimum-jerk reaches timed by Fitts' law, noise, tremor, 90 Hz tracking; DESIGN §7).
//! - [`study`] — scripted developer runs of the control chain on the plant (issue 4).
//! - [`plot`] — multi-panel PNG/SVG line figures (paper Figs. 4–6) with `plotters`.

pub mod assist;
pub mod control;
pub mod files;
pub mod operator;
pub mod perception;
pub mod plot;
pub mod pose;
pub mod promp;
pub mod random;
pub mod record;
pub mod robot;
pub mod runtime;
pub mod scenario;
pub mod sim;
pub mod studies;
pub mod training;
