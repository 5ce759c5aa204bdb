//! One measured trial of a synthetic operator (DESIGN §1, §8): a [`SyntheticOperator`] opens the
//! scenario's door by DC or DC-AA from a start pose through [`run_trial`](crate::runtime::run_trial) on a
//! [`TrialSetup::door_assistance`], until the door is open past the scenario's success angle,
//! the robot falls or the time limit passes (`teleassist trial --scenario F --start S
//! --operator P --method dc|dc-aa`). In DC the assistance still runs (the panel shows), but
//! the operator never presses assist, so it passes the hand through. The attempts and their
//! failures are the runtime's ([`crate::runtime::attempts`]).
//!
//! Operator `i` (1-based) of a population is the profile's draw with seed
//! `derive_seed(i, [h])`, `h` a hash of the population's name (so populations draw
//! independently and the list's order does not matter); its trial seed is
//! `derive_seed(i, [h, 1])` ([`operator_trial_spec`]).

use crate::assist::LogEntry;
use crate::operator::{
    Method, OperatorDoorModel, OperatorEvent, OperatorParams, OperatorProfile, SyntheticOperator,
};
use crate::random::derive_seed;
use crate::robot::fingers_in_palm;
use crate::runtime::{
    Recording, RunError, TrialObserver, TrialOutcome, TrialSetup, TrialSpec, run_trial_observed,
};
use crate::training::{DoorTaskError, palm_frame};

/// Which operator trial to run.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatorTrialSpec {
    pub start_pose: String,
    pub method: Method,
    /// The operator (one draw of a profile).
    pub operator: OperatorParams,
    /// Sets the perception noise and the operator's misjudgement, motor noise and times.
    pub seed: u64,
    /// Simulated seconds before the trial counts as not completed (default: the scenario's).
    pub time_limit_s: Option<f64>,
    /// Keep the time history (50 Hz) for recording.
    pub record_history: bool,
    /// Also keep what an MCAP recording draws ([`crate::runtime::SceneTrack`], one entry per
    /// history sample; implies `record_history`).
    pub record_scene: bool,
    /// Keep each WBC tick's wall time ([`crate::runtime::TrialFigures::wbc_tick_seconds`]),
    /// for a profile.
    pub record_tick_times: bool,
}

/// The trial of operator `operator` (1-based) of `profile`'s population by `method` from
/// `start_pose` (module documentation).
pub fn operator_trial_spec(
    profile: &OperatorProfile,
    operator: u64,
    start_pose: &str,
    method: Method,
) -> OperatorTrialSpec {
    let key = population_key(&profile.name);
    OperatorTrialSpec {
        start_pose: start_pose.to_string(),
        method,
        operator: profile.sample(derive_seed(operator, &[key])),
        seed: derive_seed(operator, &[key, 1]),
        time_limit_s: None,
        record_history: false,
        record_scene: false,
        record_tick_times: false,
    }
}

/// A stable 64-bit hash of a population's name (FNV-1a).
pub fn population_key(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// What one operator trial did: the trial's outcome and what the operator did.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatorTrial {
    pub method: Method,
    pub outcome: TrialOutcome,
    /// The operator fell back from DC-AA to DC.
    pub fell_back_to_dc: bool,
    pub operator_log: Vec<OperatorEvent>,
}

/// Runs one operator trial (module documentation).
pub fn run_operator_trial(
    setup: &TrialSetup,
    spec: &OperatorTrialSpec,
) -> Result<OperatorTrial, RunError> {
    run_operator_trial_observed(setup, spec, &mut ())
}

/// [`run_operator_trial`], showing each kept sample to `observer` (a live view).
pub fn run_operator_trial_observed(
    setup: &TrialSetup,
    spec: &OperatorTrialSpec,
    observer: &mut dyn TrialObserver,
) -> Result<OperatorTrial, RunError> {
    let (start_index, start) = setup.start(&spec.start_pose)?;
    let door = setup.door.as_ref().ok_or_else(|| RunError::NoDoor {
        path: setup.source.clone(),
    })?;
    let time_limit_s = spec
        .time_limit_s
        .or(setup.scenario_time_limit_s())
        .unwrap_or(f64::NAN);
    let hand = setup.hand_at(start);
    let fingers = fingers_in_palm(&setup.model, palm_frame(&setup.model, hand)?);
    let door_model = OperatorDoorModel::new(&door.kinematics, &door.template, &fingers)
        .ok_or(RunError::Tasks(DoorTaskError::EmptyTemplate))?;
    let mut operator = SyntheticOperator::new(
        spec.operator,
        door_model,
        spec.method,
        derive_seed(spec.seed, &[start_index as u64, 2]),
    );
    let trial = TrialSpec {
        record: Recording {
            history: spec.record_history,
            scene: spec.record_scene,
            wbc_tick_times: spec.record_tick_times,
        },
        ..TrialSpec::new(&spec.start_pose, time_limit_s, spec.seed)
    };
    let outcome = run_trial_observed(setup, &trial, &mut operator, observer)?;
    Ok(OperatorTrial {
        method: spec.method,
        fell_back_to_dc: spec.method == Method::Assisted && operator.in_direct_control(),
        operator_log: operator.log().to_vec(),
        outcome,
    })
}

impl OperatorTrial {
    /// The outcome as aligned text lines (the CLI's `trial` output).
    pub fn render(&self) -> String {
        let mut s = String::new();
        s += &format!(
            "trial                       start `{}`, {}, seed {}\n",
            self.outcome.start_pose,
            self.method.name(),
            self.outcome.seed
        );
        s += &format!(
            "completed                   {} in {:.3} s (limit {:.0} s){}\n",
            self.outcome.completed,
            self.outcome.time_on_task_s,
            self.outcome.time_limit_s,
            if self.outcome.fell {
                ", robot fell"
            } else {
                ""
            }
        );
        if let Some(fault) = &self.outcome.fault {
            s += &format!(
                "fault                       {} at {:.3} s: {}\n",
                fault.kind.name(),
                fault.at_s,
                fault.detail
            );
        }
        s += &format!(
            "attempts / failed           {} / {}{}\n",
            self.outcome.attempts.len(),
            self.outcome.failed_attempts(),
            if self.fell_back_to_dc {
                " (fell back to DC)"
            } else {
                ""
            }
        );
        for (i, a) in self.outcome.attempts.iter().enumerate() {
            s += &format!(
                "  attempt {:<2}                closed {:.2} s, opened {}, grasped {} (off {}), lever max {:.3} rad, unlatched {}, pushed {} → {}\n",
                i + 1,
                a.closed_at_s,
                a.opened_at_s
                    .map_or("never".to_string(), |t| format!("{t:.2} s")),
                a.grasped,
                a.grasp_offset.map_or("-".to_string(), |(d, r)| format!(
                    "{:.1} mm, {r:.2} rad",
                    d * 1e3
                )),
                a.max_lever_rad,
                a.unlatched,
                a.pushed,
                match (a.failure, a.opened_door) {
                    (Some(k), _) => k.name(),
                    (None, true) => "opened the door",
                    (None, false) => "under way at the end",
                }
            );
        }
        s += &format!(
            "max opening                 {:.3} rad\n",
            self.outcome.max_opening_rad()
        );
        s += "operator log               ";
        for e in &self.operator_log {
            s += &format!(" {:.2} {:?};", e.time_s, e.action);
        }
        let (events, log) = self
            .outcome
            .assistance
            .as_ref()
            .map_or((&[][..], &[][..]), |a| (&a.events[..], &a.log[..]));
        s += "\nassistance events          ";
        for e in events {
            s += &format!(" {:.2} {:?};", e.tick as f64 * 1e-3, e.to);
        }
        s += "\nassistance log             ";
        for e in log {
            s += &format!(" {};", log_entry_summary(e));
        }
        s += "\n";
        s += &self.outcome.figures.render();
        s
    }
}

/// One line of the assistance's log.
fn log_entry_summary(entry: &LogEntry) -> String {
    match entry {
        LogEntry::Recognized(r) => format!(
            "{:.2} recognized task {} from {} samples (lead {:.1})",
            r.tick as f64 * 1e-3,
            r.task,
            r.observed_samples,
            r.log_likelihood_gap
        ),
        other => format!("{other:?}"),
    }
}
