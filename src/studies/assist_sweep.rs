//! Assisted door opening end to end, by the scripted operator (`teleassist trial --assisted`,
//! `teleassist assist-sweep`): the operator drives the assistance, the assistance drives the
//! robot, the robot opens the door on the plant.
//!
//! Every run is [`run_trial`] on a [`TrialSetup::door_assistance`] driven by a
//! [`ScriptedOperator`]: the head camera (seeded noise, occlusion by the door's own boxes)
//! sees the marker on the leaf; every control tick the operator reads the panel and acts, the
//! assistance turns its input, the object estimate and the robot's own palm into a palm target
//! and gripper commands. Ground truth enters only the plant, the camera model (where the
//! marker really is) and the figures. The sweep runs seeds 1..N from every start pose, and as
//! many recognition-only runs with the operator meaning the other task.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::statistics::mean_sd;
use crate::assist::{AssistState, Event, LogEntry};
use crate::operator::{ScriptedOperator, ScriptedOperatorSpec};
use crate::pose::geodesic_angle;
use crate::random::derive_seed;
use crate::robot::fingers_in_palm;
use crate::runtime::{RunError, TrialFigures, TrialSetup, TrialSpec, run_trial};
use crate::sim::{GraspAttempt, PlantBackend};
use crate::training::{DoorTask, door_task_goal, palm_frame};

/// Simulated seconds an assisted run may take before it counts as failed.
pub const ASSISTED_TIME_LIMIT_S: f64 = 30.0;

/// How the assisted runs go (default: 30 s, the scripted operator's defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct AssistedRunOptions {
    pub time_limit_s: f64,
    pub operator: ScriptedOperatorSpec,
}

impl Default for AssistedRunOptions {
    fn default() -> Self {
        AssistedRunOptions {
            time_limit_s: ASSISTED_TIME_LIMIT_S,
            operator: ScriptedOperatorSpec::default(),
        }
    }
}

/// What one assisted run did (times in simulated s from the start).
#[derive(Debug, Clone, PartialEq)]
pub struct AssistedRunFigures {
    pub start_pose: String,
    pub seed: u64,
    pub intended: DoorTask,
    /// The recognized task (`None`: never recognized).
    pub recognized: Option<DoorTask>,
    /// Its estimated pace and the observed samples it was predicted from.
    pub recognized_speed: Option<f64>,
    pub recognized_from_samples: Option<usize>,
    /// Its log-likelihood lead over the runner-up.
    pub recognized_gap: Option<f64>,
    /// Predictions that came out ambiguous before the decision.
    pub ambiguous_predictions: usize,
    /// Error of the object estimate the reference was placed with (ground truth vs estimate).
    pub object_position_error_m: Option<f64>,
    pub object_orientation_error_rad: Option<f64>,
    /// The interface's transitions.
    pub events: Vec<Event>,
    /// When each state was entered first.
    pub available_at_s: Option<f64>,
    pub generating_at_s: Option<f64>,
    pub previewing_at_s: Option<f64>,
    pub executing_at_s: Option<f64>,
    pub affordance_at_s: Option<f64>,
    pub done_at_s: Option<f64>,
    /// Largest palm distance between the ghost's preview and the reference.
    pub preview_max_deviation_m: Option<f64>,
    /// Largest distance between the commanded and the measured palm while executing.
    pub max_tracking_deviation_m: f64,
    pub success_angle_rad: f64,
    pub opened_at_s: Option<f64>,
    pub unlatched_at_s: Option<f64>,
    pub max_opening_rad: f64,
    pub grasp: Option<GraspAttempt>,
    pub progress_at_end: f64,
    pub trial: TrialFigures,
}

impl AssistedRunFigures {
    pub fn opened(&self) -> bool {
        self.opened_at_s.is_some()
    }

    /// The figures as aligned text lines.
    pub fn render(&self) -> String {
        let time = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.3} s"));
        let mut s = String::new();
        s += &format!(
            "assisted run                start `{}`, seed {}, intends `{}`\n",
            self.start_pose,
            self.seed,
            self.intended.name()
        );
        s += &format!(
            "recognized                  {} (lead {}; {} ambiguous before; from {} samples, pace {})\n",
            self.recognized.map_or("nothing", |t| t.name()),
            self.recognized_gap
                .map_or("-".to_string(), |g| format!("{g:.1}")),
            self.ambiguous_predictions,
            self.recognized_from_samples
                .map_or("-".to_string(), |n| n.to_string()),
            self.recognized_speed
                .map_or("-".to_string(), |v| format!("{v:.3}"))
        );
        if let (Some(p), Some(a)) = (
            self.object_position_error_m,
            self.object_orientation_error_rad,
        ) {
            s += &format!(
                "object estimate error       {:.1} mm, {:.4} rad\n",
                p * 1e3,
                a
            );
        }
        s += &format!(
            "panel / motion / preview    {} / {} / {}\n",
            time(self.available_at_s),
            time(self.generating_at_s),
            time(self.previewing_at_s)
        );
        s += &format!(
            "execute / template / done   {} / {} / {}\n",
            time(self.executing_at_s),
            time(self.affordance_at_s),
            time(self.done_at_s)
        );
        s += &format!(
            "preview / tracking dev.     {} / {:.1} mm\n",
            self.preview_max_deviation_m
                .map_or("-".to_string(), |d| format!("{:.1} mm", d * 1e3)),
            self.max_tracking_deviation_m * 1e3
        );
        s += &format!(
            "opened past {:.3} rad        {} (unlatched {}, max {:.3} rad)\n",
            self.success_angle_rad,
            time(self.opened_at_s),
            time(self.unlatched_at_s),
            self.max_opening_rad
        );
        s += &self.trial.render();
        s
    }
}

/// One run from start pose `start_name` with `seed` (perception noise and the operator's
/// draws), the operator intending `intended`; stopped at the preview when `recognition_only`
/// (for recognition statistics: what happens after does not depend on which task was meant).
pub fn assisted_run(
    setup: &TrialSetup,
    options: &AssistedRunOptions,
    start_name: &str,
    intended: DoorTask,
    seed: u64,
    recognition_only: bool,
) -> Result<AssistedRunFigures, RunError> {
    let (start_index, start) = setup.start(start_name)?;
    let door = setup.door.as_ref().ok_or_else(|| RunError::NoDoor {
        path: setup.source.clone(),
    })?;
    let hand = setup.hand_at(start);
    let fingers = fingers_in_palm(&setup.model, palm_frame(&setup.model, hand)?);
    let t_world_door = door.geometry.door_pose;
    let mut operator_rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[start_index as u64, 1]));
    let goal = t_world_door * door_task_goal(intended, &door.kinematics, &door.template, &fingers)?;
    let mut operator = ScriptedOperator::draw(goal, &options.operator, &mut operator_rng);
    let spec = TrialSpec {
        stop_at_recognition: recognition_only,
        ..TrialSpec::new(start_name, options.time_limit_s, seed)
    };
    let outcome = run_trial(setup, &spec, &mut operator)?;
    let door_figures = outcome.door.unwrap_or_default();
    let mut figures = AssistedRunFigures {
        start_pose: start.name.clone(),
        seed,
        intended,
        recognized: None,
        recognized_speed: None,
        recognized_from_samples: None,
        recognized_gap: None,
        ambiguous_predictions: 0,
        object_position_error_m: None,
        object_orientation_error_rad: None,
        events: Vec::new(),
        available_at_s: None,
        generating_at_s: None,
        previewing_at_s: None,
        executing_at_s: None,
        affordance_at_s: None,
        done_at_s: None,
        preview_max_deviation_m: None,
        max_tracking_deviation_m: 0.0,
        success_angle_rad: door.success_angle_rad,
        opened_at_s: door_figures.opened_at_s,
        unlatched_at_s: door_figures.unlatched_at_s,
        max_opening_rad: door_figures.max_opening_rad,
        grasp: outcome.attempts.last().and_then(|a| a.grasp),
        progress_at_end: 0.0,
        trial: outcome.figures,
    };
    let Some(assistance) = outcome.assistance else {
        return Ok(figures);
    };
    let plant_dt = setup.settings.plant.dt;
    let seconds = |tick: u64| tick as f64 * plant_dt;
    for event in &assistance.events {
        let slot = match event.to {
            AssistState::Available => &mut figures.available_at_s,
            AssistState::Generating => &mut figures.generating_at_s,
            AssistState::Previewing => &mut figures.previewing_at_s,
            AssistState::Executing => &mut figures.executing_at_s,
            AssistState::Affordance => &mut figures.affordance_at_s,
            AssistState::Done => &mut figures.done_at_s,
            _ => continue,
        };
        slot.get_or_insert(seconds(event.tick));
    }
    for entry in &assistance.log {
        match entry {
            LogEntry::Ambiguous { .. } if figures.recognized.is_none() => {
                figures.ambiguous_predictions += 1
            }
            LogEntry::Recognized(r) if figures.recognized.is_none() => {
                figures.recognized = DoorTask::ALL.get(r.task).copied();
                figures.recognized_speed = Some(r.speed);
                figures.recognized_from_samples = Some(r.observed_samples);
                figures.recognized_gap = Some(r.log_likelihood_gap);
                figures.object_position_error_m = Some(
                    (r.t_world_object.translation.vector - t_world_door.translation.vector).norm(),
                );
                figures.object_orientation_error_rad = Some(geodesic_angle(
                    &r.t_world_object.rotation,
                    &t_world_door.rotation,
                ));
            }
            _ => {}
        }
    }
    figures.events = assistance.events;
    figures.preview_max_deviation_m = assistance.preview_max_deviation_m;
    figures.max_tracking_deviation_m = assistance.max_tracking_deviation_m;
    figures.progress_at_end = assistance.progress_at_end;
    Ok(figures)
}

/// One sweep row: a start pose's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    pub start_pose: String,
    pub runs: Vec<AssistedRunFigures>,
    /// Recognition-only runs with the operator meaning `push-leaf`.
    pub push_leaf_runs: Vec<AssistedRunFigures>,
}

/// Runs `runs` seeded assisted door openings (seeds 1..=runs) and as many recognition-only
/// runs meaning the other task from every start pose, in parallel on the current rayon pool;
/// results in start-pose and seed order whatever the thread count.
pub fn sweep(
    setup: &TrialSetup,
    options: &AssistedRunOptions,
    runs: u64,
    on_run: &(dyn Fn() + Sync),
) -> Result<Vec<SweepRow>, RunError> {
    use rayon::prelude::*;
    let starts = setup.start_names();
    let jobs: Vec<(usize, DoorTask, u64)> = (0..starts.len())
        .flat_map(|s| {
            (1..=runs).flat_map(move |seed| {
                [
                    (s, DoorTask::OpenLever, seed),
                    (s, DoorTask::PushLeaf, seed),
                ]
            })
        })
        .collect();
    let results: Vec<Result<AssistedRunFigures, RunError>> = jobs
        .par_iter()
        .map(|&(s, task, seed)| {
            let r = assisted_run(
                setup,
                options,
                &starts[s],
                task,
                seed,
                task != DoorTask::OpenLever,
            );
            on_run();
            r
        })
        .collect();
    let mut rows: Vec<SweepRow> = starts
        .iter()
        .map(|s| SweepRow {
            start_pose: s.clone(),
            runs: Vec::new(),
            push_leaf_runs: Vec::new(),
        })
        .collect();
    for ((s, task, _), result) in jobs.iter().zip(results) {
        let figures = result?;
        match task {
            DoorTask::OpenLever => rows[*s].runs.push(figures),
            DoorTask::PushLeaf => rows[*s].push_leaf_runs.push(figures),
        }
    }
    Ok(rows)
}

/// The sweep as a Markdown report (simulated quantities only: byte-identical across machines
/// and thread counts).
pub fn render_sweep(scenario: &str, plant: PlantBackend, rows: &[SweepRow]) -> String {
    let mut s = String::new();
    s += "# Assisted door opening: seeded end-to-end runs\n\n";
    s += &format!(
        "Generated by `teleassist assist-sweep {scenario} --runs {} --plant {plant}`. Each run: \
         the scripted \
         operator (src/operator/scripted.rs) presses assist when the panel shows, makes a \
         demonstration-like reach toward the lever, accepts the preview and holds full tilt; the \
         assistance recognizes the task among the door's two (`open-lever`, `push-leaf`), \
         conditions its ProMP on the observed prefix and on the goal in the estimated door frame \
         (head camera, the scenario's fiducial noise), blends into the push-lever-door template \
         and the robot opens the door on the {plant} plant. Seeds 1..N set the perception noise \
         and the operator's draws. Times are simulated seconds from the start of the run.\n\n",
        rows.first().map_or(0, |r| r.runs.len())
    );
    s += "| start | opened | time to open, mean (SD) [min, max] s | recognized `open-lever` | ambiguous first | object error mean / max mm | preview dev. max mm | tracking dev. max mm | fell |\n";
    s += "|---|---|---|---|---|---|---|---|---|\n";
    for row in rows {
        let n = row.runs.len();
        let opened: Vec<f64> = row.runs.iter().filter_map(|r| r.opened_at_s).collect();
        let (mean, sd) = mean_sd(&opened);
        let min = opened.iter().copied().fold(f64::INFINITY, f64::min);
        let max = opened.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let correct = row
            .runs
            .iter()
            .filter(|r| r.recognized == Some(DoorTask::OpenLever))
            .count();
        let ambiguous = row
            .runs
            .iter()
            .filter(|r| r.ambiguous_predictions > 0)
            .count();
        let errors: Vec<f64> = row
            .runs
            .iter()
            .filter_map(|r| r.object_position_error_m)
            .collect();
        let (error_mean, _) = mean_sd(&errors);
        let error_max = errors.iter().copied().fold(0.0, f64::max);
        let preview = row
            .runs
            .iter()
            .filter_map(|r| r.preview_max_deviation_m)
            .fold(0.0, f64::max);
        let tracking = row
            .runs
            .iter()
            .map(|r| r.max_tracking_deviation_m)
            .fold(0.0, f64::max);
        let fell = row.runs.iter().filter(|r| r.trial.fell).count();
        s += &format!(
            "| {} | {}/{n} ({:.0} %) | {mean:.3} ({sd:.3}) [{min:.3}, {max:.3}] | {correct}/{n} | {ambiguous}/{n} | {:.1} / {:.1} | {:.1} | {:.1} | {fell} |\n",
            row.start_pose,
            opened.len(),
            100.0 * opened.len() as f64 / n.max(1) as f64,
            error_mean * 1e3,
            error_max * 1e3,
            preview * 1e3,
            tracking * 1e3,
        );
    }
    s += "\n## Recognition in context: the operator means `push-leaf`\n\n";
    s += "Recognition-only runs (stopped at the preview) with the operator reaching for the leaf \
          instead of the lever, same seeds.\n\n";
    s += "| start | recognized `push-leaf` | recognized `open-lever` | never decided | ambiguous first |\n|---|---|---|---|---|\n";
    for row in rows {
        let n = row.push_leaf_runs.len();
        let count = |t: Option<DoorTask>| {
            row.push_leaf_runs
                .iter()
                .filter(|r| r.recognized == t)
                .count()
        };
        let ambiguous = row
            .push_leaf_runs
            .iter()
            .filter(|r| r.ambiguous_predictions > 0)
            .count();
        s += &format!(
            "| {} | {}/{n} | {}/{n} | {}/{n} | {ambiguous}/{n} |\n",
            row.start_pose,
            count(Some(DoorTask::PushLeaf)),
            count(Some(DoorTask::OpenLever)),
            count(None),
        );
    }
    s += "\n## Failed runs\n\n";
    let mut any = false;
    for row in rows {
        for r in row.runs.iter().filter(|r| !r.opened()) {
            any = true;
            s += &format!(
                "- `{}` seed {}: recognized {}, fell {}, max opening {:.3} rad, grasp {}\n",
                r.start_pose,
                r.seed,
                r.recognized.map_or("nothing", |t| t.name()),
                r.trial.fell,
                r.max_opening_rad,
                match &r.grasp {
                    None => "never closed".to_string(),
                    Some(a) => format!("{:?}", a.outcome),
                }
            );
        }
    }
    if !any {
        s += "None.\n";
    }
    s
}
