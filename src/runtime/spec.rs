//! What to run in one trial ([`TrialSpec`]): where from, for how long, with which seed, when to
//! stop early, what disturbs the robot and what to keep.

use nalgebra::Vector3;

use crate::sim::Side;

/// One trial of a [`super::TrialSetup`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    /// A start pose of the setup, by name.
    pub start_pose: String,
    /// Simulated seconds before the trial ends (not completed).
    pub time_limit_s: f64,
    /// Sets the perception noise (the driver draws from its own seed).
    pub seed: u64,
    /// End the trial when the robot falls (default). A scripted run may go on to measure.
    pub stop_on_fall: bool,
    /// End the trial as soon as the assistance recognizes a task (recognition statistics:
    /// what happens after does not depend on which task was meant).
    pub stop_at_recognition: bool,
    /// An external push on a palm.
    pub push: Option<PalmPush>,
    pub record: Recording,
}

impl TrialSpec {
    /// A trial from `start_pose` of at most `time_limit_s` s with `seed`, stopping on a fall,
    /// nothing recorded.
    pub fn new(start_pose: &str, time_limit_s: f64, seed: u64) -> TrialSpec {
        TrialSpec {
            start_pose: start_pose.to_string(),
            time_limit_s,
            seed,
            stop_on_fall: true,
            stop_at_recognition: false,
            push: None,
            record: Recording::default(),
        }
    }
}

/// What a trial keeps besides its figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Recording {
    /// The time history (50 Hz).
    pub history: bool,
    /// What an MCAP recording draws ([`super::SceneTrack`], one entry per history sample;
    /// implies `history`).
    pub scene: bool,
    /// The wall time of every WBC tick (for a benchmark's percentiles).
    pub wbc_tick_times: bool,
}

/// An external force on a palm (world, N, applied at the palm) from `from_s` until `until_s`,
/// switched at the control rate like every command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PalmPush {
    pub side: Side,
    pub force: Vector3<f64>,
    pub from_s: f64,
    pub until_s: f64,
    /// Whether the whole-body controller is told (a feed-forward); otherwise the push is an
    /// unknown disturbance left to the feedback.
    pub known_to_wbc: bool,
}
