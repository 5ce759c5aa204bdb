//! Where a trial's wall-clock time goes ([`TrialProfile`]): by part of the loop (plant, IK,
//! the whole-body QP's phases, assistance, operator, perception, recording, metrics) and by
//! phase of the task (the hand free, or holding a door's handle, where contact changes the
//! whole-body QP). It is what says which lever of speed pays; measurement only, never written
//! to a results file (not deterministic).

use std::ops::AddAssign;

use crate::control::WbcTickTimes;

/// Wall-clock seconds a stretch of a trial spent in each part of its loop.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WallTimes {
    /// Simulated seconds of the stretch.
    pub simulated_s: f64,
    /// The plant's steps.
    pub plant_s: f64,
    /// The control chain: IK at 200 Hz, the whole-body QP at 500 Hz, the ghost's
    /// interpolation and the push.
    pub control_s: f64,
    /// Of `control_s`: the IK's solves.
    pub ik_s: f64,
    /// Of `control_s`: the whole-body QP's ticks by phase.
    pub wbc: WbcTickTimes,
    /// Whole-body QP ticks, and those of them that fell back to the full QP.
    pub wbc_ticks: u64,
    pub wbc_full_qp_ticks: u64,
    /// The assistance: the autonomy's step (recognition, conditioning, blending, template).
    pub assistance_s: f64,
    /// The driver's `act`.
    pub operator_s: f64,
    /// The head camera's observation of the door's marker and the displayed scene.
    pub perception_s: f64,
    /// The 50 Hz history and scene track.
    pub recording_s: f64,
    /// The metrics read from the plant after every step.
    pub metrics_s: f64,
    /// Everything: the parts above and the loop's own bookkeeping.
    pub total_s: f64,
}

impl WallTimes {
    /// What the named parts leave of `total_s`.
    pub fn other_s(&self) -> f64 {
        self.total_s
            - self.plant_s
            - self.control_s
            - self.assistance_s
            - self.operator_s
            - self.perception_s
            - self.recording_s
            - self.metrics_s
    }
}

impl AddAssign for WallTimes {
    fn add_assign(&mut self, other: WallTimes) {
        self.simulated_s += other.simulated_s;
        self.plant_s += other.plant_s;
        self.control_s += other.control_s;
        self.ik_s += other.ik_s;
        self.wbc += other.wbc;
        self.wbc_ticks += other.wbc_ticks;
        self.wbc_full_qp_ticks += other.wbc_full_qp_ticks;
        self.assistance_s += other.assistance_s;
        self.operator_s += other.operator_s;
        self.perception_s += other.perception_s;
        self.recording_s += other.recording_s;
        self.metrics_s += other.metrics_s;
        self.total_s += other.total_s;
    }
}

/// A trial's wall-clock time, split at whether the operated hand held a door's handle when a
/// plant tick began.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrialProfile {
    pub free: WallTimes,
    pub holding: WallTimes,
}

impl TrialProfile {
    /// Both phases together.
    pub fn total(&self) -> WallTimes {
        let mut total = self.free;
        total += self.holding;
        total
    }

    /// The phase's times.
    pub(super) fn phase_mut(&mut self, holding: bool) -> &mut WallTimes {
        if holding {
            &mut self.holding
        } else {
            &mut self.free
        }
    }
}

impl AddAssign for TrialProfile {
    fn add_assign(&mut self, other: TrialProfile) {
        self.free += other.free;
        self.holding += other.holding;
    }
}
