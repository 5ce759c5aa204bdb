//! What one trial did ([`TrialOutcome`]): completion and time on task, the attempts, the door's
//! and the palm's figures, the assistance's record, the balance and QP figures, what was kept
//! for looking at afterwards, and where the wall-clock time went.

use super::attempts::{Attempt, FailureKind};
use super::metrics::TrialFigures;
use super::profile::TrialProfile;
use super::scene::{SceneTrack, TrialSample};
use crate::assist::{Event, LogEntry};
use crate::pose::Pose;
use crate::sim::Side;
use nalgebra::Vector3;

/// What one trial did (times in simulated s from its start).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    pub start_pose: String,
    pub seed: u64,
    pub time_limit_s: f64,
    /// The operated hand.
    pub hand: Side,
    /// The door opened past the success angle within the limit.
    pub completed: bool,
    /// When it did; the time limit (or the fall) otherwise.
    pub time_on_task_s: f64,
    pub fell: bool,
    /// What stopped the trial when the simulation or the controller broke down (then not
    /// completed, its time on task the time it happened): a result to report, not a crash.
    pub fault: Option<TrialFault>,
    pub attempts: Vec<Attempt>,
    /// The door's figures (`None` in a world without one).
    pub door: Option<DoorFigures>,
    pub palm: PalmTracking,
    /// What the assistance did (`None` without it).
    pub assistance: Option<AssistanceRecord>,
    pub history: Vec<TrialSample>,
    /// With [`super::Recording::scene`]: the scene per history sample.
    pub scene: Option<SceneTrack>,
    pub figures: TrialFigures,
    /// Where the wall-clock time went (measurement only: not deterministic, never written to
    /// a results file).
    pub profile: TrialProfile,
}

/// The door's figures of a trial (after each step; angles in rad, times in s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DoorFigures {
    pub max_opening_rad: f64,
    pub max_handle_angle_rad: f64,
    pub unlatched_at_s: Option<f64>,
    /// When the leaf passed the success angle.
    pub opened_at_s: Option<f64>,
}

/// How far the operated palm was from the target it was last commanded (after each step,
/// whenever it had one): largest distance and angle, and the largest distance while the hand
/// held a lever.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PalmTracking {
    pub max_position_error_m: f64,
    pub max_orientation_error_rad: f64,
    pub max_position_error_grasped_m: f64,
}

/// A trial the simulation could not carry on: the study records it and goes on.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialFault {
    pub kind: FaultKind,
    /// Simulated time of the step that broke down.
    pub at_s: f64,
    /// What was seen (the first non-finite state entry, the error).
    pub detail: String,
}

/// The kinds of [`TrialFault`], by the name the trials CSV gives them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FaultKind {
    /// The plant's state stopped being a state: a non-finite or absurdly large entry, or an
    /// engine that reset itself after its own instability check.
    Diverged,
    /// The control chain returned an error in the middle of the trial.
    ControllerFailed,
    /// The whole-body QP failed on every tick for longer than
    /// [`crate::runtime::QP_FAILING_LIMIT_S`]: the robot was on the controller's safe joint
    /// hold, not balanced, and what followed says nothing of the operator or the assistance.
    QpFailing,
}

impl FaultKind {
    pub const ALL: [FaultKind; 3] = [
        FaultKind::Diverged,
        FaultKind::ControllerFailed,
        FaultKind::QpFailing,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Diverged => "diverged",
            FaultKind::ControllerFailed => "controller-failed",
            FaultKind::QpFailing => "qp-failing",
        }
    }

    pub fn parse(name: &str) -> Option<FaultKind> {
        FaultKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// What the assistance did in a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistanceRecord {
    /// The interface's transitions.
    pub events: Vec<Event>,
    pub log: Vec<LogEntry>,
    /// Largest palm distance between the ghost's preview and the reference.
    pub preview_max_deviation_m: Option<f64>,
    /// Largest distance between the commanded and the measured palm while executing.
    pub max_tracking_deviation_m: f64,
    pub progress_at_end: f64,
}

impl TrialOutcome {
    /// Attempts that failed.
    pub fn failed_attempts(&self) -> usize {
        self.attempts.iter().filter(|a| a.failure.is_some()).count()
    }

    /// Failed attempts of one kind.
    pub fn failures_of(&self, kind: FailureKind) -> usize {
        self.attempts
            .iter()
            .filter(|a| a.failure == Some(kind))
            .count()
    }

    /// The largest leaf opening, rad (0 without a door).
    pub fn max_opening_rad(&self) -> f64 {
        self.door.map_or(0.0, |d| d.max_opening_rad)
    }

    /// The time history as CSV (one row per [`super::HISTORY_EVERY_TICKS`]; poses as position and
    /// `[x, y, z, w]` quaternion).
    pub fn history_csv(&self) -> String {
        let mut s = String::from(
            "time_s,state,gripper_closed,lever_rad,leaf_rad,latched,\
             hand_x,hand_y,hand_z,hand_qx,hand_qy,hand_qz,hand_qw,\
             target_x,target_y,target_z,target_qx,target_qy,target_qz,target_qw,\
             palm_x,palm_y,palm_z,palm_qx,palm_qy,palm_qz,palm_qw,\
             ghost_x,ghost_y,ghost_z,ghost_qx,ghost_qy,ghost_qz,ghost_qw,\
             com_x,com_y,com_z,com_margin,capture_margin,ghost_com_margin,cop_x,cop_y,cop_margin,feet_fx,feet_fy,feet_fz,\
             other_fx,other_fy,other_fz,other_mx,other_my,other_mz\n",
        );
        let pose = |p: &Pose| {
            let q = crate::pose::quaternion_to_xyzw(&p.rotation);
            let v = p.translation.vector;
            format!(
                "{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                v.x, v.y, v.z, q[0], q[1], q[2], q[3]
            )
        };
        let vector = |v: &Vector3<f64>| format!("{:.3},{:.3},{:.3}", v.x, v.y, v.z);
        for h in &self.history {
            let b = &h.balance;
            s += &format!(
                "{:.3},{:?},{},{:.6},{:.6},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{}\n",
                h.time_s,
                h.state,
                h.gripper_closed,
                h.lever_angle_rad,
                h.leaf_angle_rad,
                h.latched,
                pose(&h.hand),
                pose(&h.palm_target),
                pose(&h.palm),
                pose(&h.ghost_palm),
                b.com.x,
                b.com.y,
                b.com.z,
                b.com_margin_m,
                b.capture_margin_m,
                b.ghost_com_margin_m,
                b.cop.x,
                b.cop.y,
                b.cop_margin_m,
                vector(&b.feet_force),
                vector(&b.other_force),
                vector(&b.other_moment)
            );
        }
        s
    }
}
