//! Studies and developer runs over the whole stack (DESIGN §8). [`scripted`]: the scripted
//! stand, reach, push and punch runs of the control chain on the rapier plant (issue 4).
//! [`door_opening`]: the same chain opening a scenario's door along its affordance template
//! placed with the ground-truth door (issue 5). [`door_tasks`]: the door's task library learned
//! from a scripted demonstrator's reaches; [`assisted_door`]: the same door opened through the
//! assistance (perception, recognition, preview, joystick, template) by a scripted operator,
//! and the seeded sweep behind `teleassist assist-sweep` (issue 6). [`training`]: the training
//! phase, the door's and the punch's models recorded and cached by `teleassist train-tasks`;
//! [`trial`]: one measured trial of a synthetic operator by DC or DC-AA, with [`truth`] sealing
//! ground truth from the operator and the assistance; [`operator_sweep`]: many of them (issue 7).
//! [`feasibility`]: the paper's feasibility study (Table II), its shards and report, with the
//! bootstrap intervals and paired tests of [`statistics`]; [`punch`]: the punch RMS study
//! (paper Table I, Fig. 6) on the models [`cache`] reads back from `train-tasks`; [`figures`]:
//! paper Figs. 4 and 5 (issue 8).

pub mod assisted_door;
pub mod cache;
pub mod door_opening;
pub mod door_tasks;
pub mod feasibility;
pub mod figures;
pub mod operator_sweep;
pub mod punch;
pub mod scripted;
pub mod statistics;
pub mod training;
pub mod trial;
pub mod truth;

pub use door_opening::{DoorRunError, DoorRunFigures, DoorRunOptions, run_door_opening};
pub use scripted::{Script, TrialError, TrialFigures, TrialOptions, run_script};
