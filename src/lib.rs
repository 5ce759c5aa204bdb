//! # teleassist
//!
//! A deterministic simulation testbed for the teleoperation-assistance system of Penco et al.,
//! "Mixed Reality Teleoperation Assistance for Direct Control of Humanoids" (IEEE RA-L 2024):
//! synthetic operators drive a simulated Nadia-class humanoid by direct control and with
//! ProMP-based assistance, and the studies measure the difference.
//!
//! The modules read bottom-up as the data flow of one trial, then of many; each imports only
//! the ones above it in this list (`tests/house` checks it against `ARCHITECTURE.md`):
//!
//! - [`pose`] — SO(3)/SE(3) helpers; every orientation math goes through them.
//! - [`random`] — seeded draws on the caller's RNG; no global RNG anywhere.
//! - [`files`] — atomic writes and the labelled CSV tables; no half-written file.
//! - [`plot`] — multi-panel PNG/SVG line figures.
//! - [`robot`] — immutable `Model` from the URDF, reusable `Data`, one algorithm a file; per-tick
//!   calls allocate nothing; the nominal Nadia configuration.
//! - [`promp`] — probabilistic movement primitives: learn, condition, recognize, pose ProMPs,
//!   model files; Σ stays symmetric positive semi-definite.
//! - [`scenario`] — scenario files: schema, loading, validation that names every problem.
//! - [`sim`] — the `Plant` trait, engine-neutral world objects, the rapier and MuJoCo
//!   backends; the only holder of ground truth.
//! - [`perception`] — the head camera's fiducial estimate; sees the world only through the
//!   ground truth its caller hands it.
//! - [`control`] — the QP interface and solvers, the IK QP, the whole-body QP, the joint hold;
//!   a failed solve holds, never panics.
//! - [`assist`] — templates, blending, the interface's state machine, recognition and
//!   conditioning in the object frame, the autonomy; never reaches into the plant.
//! - [`operator`] — the `Operator` seam and every driver of a trial: synthetic operators,
//!   scripted operator, demonstrator, template follower, scripts; sees only the displayed
//!   scene.
//! - [`training`] — the demonstrator's recordings on the ghost robot and the task models
//!   learned from them, cached as files; same scenario, same bytes.
//! - [`runtime`] — one trial, written once: `run_trial` is the only loop that steps a plant;
//!   ground truth sealed from the driver and the assistance.
//! - [`record`] — MCAP recordings of trials and a bounded reader; log time is simulated time.
//! - [`studies`] — the experiments, each a plan of rows run through `run_trial` and a report;
//!   results byte-identical for a seed and any thread count.
//!
//! The command line (`src/bin/teleassist`) sits on top: the only place that knows clap,
//! indicatif and stdout.

pub mod pose;
pub mod random;

pub mod files;
pub mod plot;

pub mod promp;
pub mod robot;
pub mod scenario;

pub mod perception;
pub mod sim;

pub mod control;

pub mod assist;

pub mod operator;

pub mod training;

pub mod runtime;

pub mod record;

pub mod studies;
