//! From the operator's first motion to a predicted hand reference (paper §II-B–D, §III):
//! recognize the task among those linked to the detected object, estimate the operator's pace,
//! and condition the task's ProMP on the observed motion and on the object.
//!
//! Everything happens in the **estimated object frame**: the task ProMPs were learned from
//! demonstrations recorded in that frame, so the observed world poses are first expressed in
//! it (`T_object_hand = T_world_object⁻¹ · T_world_hand`) and the prediction is mapped back
//! with the same estimate. An error in the estimate moves the whole prediction rigidly with
//! it, as on the real system.

use nalgebra::DMatrix;

use crate::pose::{Pose, quaternion_to_xyzw};
use crate::promp::ProMP;
use crate::promp::condition::ViaPoint;
use crate::promp::error::PrompError;
use crate::promp::model::linspace_phases;
use crate::promp::phase::{ObservedPrefix, phases_at_times, samples_at_speed};
use crate::promp::pose::{PoseProMP, ValueLayout};
use crate::promp::recognize::{
    Decision, Recognition, RecognitionOptions, recognize_each_at_speeds,
};
use crate::promp::speed::{SpeedSearch, estimate_speed};

/// One task the assistance can recognize: a hand-pose ProMP in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub name: String,
    /// The palm pose over the task, object frame ([`ValueLayout::Pose`]).
    pub hand: PoseProMP,
    /// Where the task ends in the object frame, conditioned on as the goal (the object pose
    /// update of paper §II-D), or `None` to leave the end to the demonstrations.
    pub goal_in_object: Option<Pose>,
}

/// Settings of [`predict`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictOptions {
    pub recognition: RecognitionOptions,
    /// Via-point noise variance of the observed samples, per learned coordinate.
    pub via_variance: f64,
    /// Noise variance of the goal.
    pub goal_variance: f64,
    /// Pace estimation range.
    pub speed_search: SpeedSearch,
}

impl Default for PredictOptions {
    fn default() -> Self {
        PredictOptions {
            recognition: RecognitionOptions::default(),
            via_variance: crate::promp::condition::DEFAULT_VIA_POINT_VARIANCE,
            goal_variance: crate::promp::condition::DEFAULT_VIA_POINT_VARIANCE,
            speed_search: SpeedSearch::default(),
        }
    }
}

/// What [`predict`] concluded.
#[derive(Debug, Clone, PartialEq)]
pub enum Prediction {
    /// The best two tasks are too close to call: keep observing.
    Ambiguous { recognition: Recognition },
    /// A task was recognized and its ProMP conditioned.
    Task(PredictedReference),
}

/// The conditioned reference of the recognized task.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedReference {
    /// Index into the library.
    pub task: usize,
    pub recognition: Recognition,
    /// Estimated pace (1 = the demonstrations' mean).
    pub speed: f64,
    /// Conditioned mean palm poses in the world, from motion start to the end, one per sample
    /// period at the estimated pace.
    pub world_poses: Vec<Pose>,
    /// Index of the sample matching the last observation: execution continues from here.
    pub current_index: usize,
}

/// Recognizes and conditions (see the module documentation). `observed` holds the palm's
/// world poses from motion start, one every `sample_period` seconds (the ProMPs' own period).
pub fn predict(
    tasks: &[Task],
    observed: &[Pose],
    t_world_object: &Pose,
    options: &PredictOptions,
) -> Result<Prediction, PrompError> {
    if observed.is_empty() {
        return Err(PrompError::InvalidArgument {
            what: "observations".into(),
            reason: "no observed sample to recognize from".into(),
        });
    }
    if let Some(task) = tasks.iter().find(|t| t.hand.layout() != ValueLayout::Pose) {
        return Err(PrompError::InvalidArgument {
            what: format!("task {:?}", task.name),
            reason: "the hand ProMP must have the pose layout".into(),
        });
    }
    let sample_period = tasks
        .first()
        .map(|t| t.hand.promp().sample_period())
        .unwrap_or(0.0);
    let to_object = t_world_object.inverse();
    let values = pose_rows(observed.iter().map(|p| to_object * p));
    // Each task timed at the pace that explains the prefix best under it: recognition then
    // compares tasks, not an operator's pace with the demonstrator's.
    let mut prefixes = Vec::with_capacity(tasks.len());
    let mut speeds = Vec::with_capacity(tasks.len());
    for task in tasks {
        let learned = task.hand.to_learned_rows(&values)?;
        let prefix = ObservedPrefix::uniform(learned, sample_period);
        speeds.push(estimate_speed(task.hand.promp(), &prefix, &options.speed_search)?.speed);
        prefixes.push(prefix);
    }
    let timed: Vec<(&ProMP, &ObservedPrefix, f64)> = tasks
        .iter()
        .zip(&prefixes)
        .zip(&speeds)
        .map(|((t, p), &s)| (t.hand.promp(), p, s))
        .collect();
    let recognition = recognize_each_at_speeds(&timed, &options.recognition)?;
    let task_index = match recognition.decision {
        Decision::Task(k) => k,
        Decision::Ambiguous { .. } => return Ok(Prediction::Ambiguous { recognition }),
    };
    let task = &tasks[task_index];
    let model = &task.hand;
    let prefix = &prefixes[task_index];
    let learned = &prefix.values;
    let speed = speeds[task_index];
    let duration = model.promp().mean_duration();
    let phases = phases_at_times(&prefix.times, duration, speed);
    let mut via: Vec<ViaPoint> = phases
        .iter()
        .enumerate()
        .map(|(j, &z)| ViaPoint::new(z, learned.row(j).transpose(), options.via_variance))
        .collect();
    if let Some(goal) = &task.goal_in_object {
        let row = pose_rows(std::iter::once(*goal));
        let goal_learned = model.to_learned_rows(&row)?;
        via.push(ViaPoint::new(
            1.0,
            goal_learned.row(0).transpose(),
            options.goal_variance,
        ));
    }
    let conditioned = model.condition_on_via_points(&via)?;
    let samples = samples_at_speed(model.promp(), speed).max(2);
    let mean = conditioned.mean_values(&linspace_phases(samples));
    let world_poses: Vec<Pose> = (0..samples)
        .map(|t| t_world_object * pose_of_row(&mean, t))
        .collect();
    let last_phase = phases.last().copied().unwrap_or(0.0);
    let current_index = ((last_phase * (samples - 1) as f64).round() as usize).min(samples - 1);
    Ok(Prediction::Task(PredictedReference {
        task: task_index,
        recognition,
        speed,
        world_poses,
        current_index,
    }))
}

/// Poses as `T × 7` rows `[x, y, z, qx, qy, qz, qw]` (the pose layout).
pub fn pose_rows(poses: impl Iterator<Item = Pose>) -> DMatrix<f64> {
    let rows: Vec<[f64; 7]> = poses
        .map(|p| {
            let t = p.translation.vector;
            let [qx, qy, qz, qw] = quaternion_to_xyzw(&p.rotation);
            [t.x, t.y, t.z, qx, qy, qz, qw]
        })
        .collect();
    DMatrix::from_fn(rows.len(), 7, |r, c| rows[r][c])
}

fn pose_of_row(values: &DMatrix<f64>, t: usize) -> Pose {
    let q = nalgebra::Quaternion::new(
        values[(t, 6)],
        values[(t, 3)],
        values[(t, 4)],
        values[(t, 5)],
    );
    crate::pose::pose_from_parts(
        nalgebra::Vector3::new(values[(t, 0)], values[(t, 1)], values[(t, 2)]),
        nalgebra::UnitQuaternion::from_quaternion(q),
    )
}
