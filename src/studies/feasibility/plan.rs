//! The feasibility study's plan: its trials in order, their operators and seeds, the slices
//! of a sharded run, and the row each trial becomes; [`run_study`] runs a slice in parallel.

use serde::Serialize;

use crate::operator::{Method, OperatorProfile};
use crate::random::derive_seed;
use crate::runtime::{FailureKind, FaultKind, RunError, TrialSetup};
use crate::sim::PlantBackend;
use crate::studies::operator_trial::{
    OperatorTrial, OperatorTrialSpec, population_key, run_operator_trial,
};

/// The paper's Table II: (population, method, completion % mean and SD, time on task s mean and
/// SD, failed attempts mean and SD).
pub const PAPER_TABLE_II: [(&str, Method, [f64; 6]); 4] = [
    ("expert", Method::Direct, [75.0, 16.7, 81.1, 7.1, 1.9, 0.5]),
    (
        "expert",
        Method::Assisted,
        [100.0, 0.0, 40.2, 11.7, 0.0, 0.0],
    ),
    ("novice", Method::Direct, [58.3, 31.9, 86.6, 22.6, 2.0, 0.7]),
    (
        "novice",
        Method::Assisted,
        [100.0, 0.0, 43.3, 15.8, 0.0, 0.0],
    ),
];

/// The paper's protocol: 4 operators per population.
pub const PAPER_OPERATORS: u64 = 4;

/// The most operators per population a study takes (12 million trials with two populations of
/// the feasibility scenario: far beyond any machine, and a bound on what a file can ask for).
pub const MAX_OPERATORS: u64 = 1_000_000;

/// What a study runs (module documentation).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyPlan {
    /// The scenario file as given.
    pub scenario: String,
    /// The profile files as given, one population each.
    pub profiles: Vec<String>,
    /// Their populations' names.
    pub populations: Vec<String>,
    /// Operators per population.
    pub operators: u64,
    pub seed: u64,
    /// Start pose names, in the scenario's order.
    pub starts: Vec<String>,
    pub time_limit_s: f64,
    /// The physics engine the trials ran on.
    pub plant: PlantBackend,
}

/// A slice `index` (1-based) of `count` of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// From `k/n` with 1 ≤ k ≤ n.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| "expected k/n, e.g. 1/4".to_string())?;
        let parse = |s: &str| s.trim().parse::<u64>().map_err(|e| format!("{s:?}: {e}"));
        let (index, count) = (parse(k)?, parse(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(format!("expected 1 ≤ k ≤ n, got {index}/{count}"));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Which trial: its place in the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct TrialKey {
    pub population: usize,
    /// 1-based.
    pub operator: u64,
    pub start: usize,
    pub method: Method,
}

/// A trial named by its population, start and method that the plan does not have: which part
/// (`population`, `operator`, `start`) and what the plan has instead.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownTrial {
    pub part: &'static str,
    pub expected: String,
}

impl StudyPlan {
    /// The key of the trial named by `population`, `operator` (1-based), `start` and `method`.
    pub fn trial_key(
        &self,
        population: &str,
        operator: u64,
        start: &str,
        method: Method,
    ) -> Result<TrialKey, UnknownTrial> {
        let unknown = |part, expected| UnknownTrial { part, expected };
        let population = self
            .populations
            .iter()
            .position(|p| p == population)
            .ok_or_else(|| unknown("population", self.populations.join(", ")))?;
        if !(1..=self.operators).contains(&operator) {
            return Err(unknown("operator", format!("1..={}", self.operators)));
        }
        let start = self
            .starts
            .iter()
            .position(|s| s == start)
            .ok_or_else(|| unknown("start", self.starts.join(", ")))?;
        Ok(TrialKey {
            population,
            operator,
            start,
            method,
        })
    }

    /// How many trials the plan has.
    pub fn trial_count(&self) -> u64 {
        (self.populations.len() as u64)
            .saturating_mul(self.operators)
            .saturating_mul(self.starts.len() as u64)
            .saturating_mul(Method::ALL.len() as u64)
    }

    /// Trial `j` (0-based) in plan order: population, then operator, start pose, method.
    pub fn key_at(&self, j: u64) -> TrialKey {
        let methods = Method::ALL.len() as u64;
        let starts = self.starts.len().max(1) as u64;
        let operators = self.operators.max(1);
        TrialKey {
            method: Method::ALL[(j % methods) as usize],
            start: ((j / methods) % starts) as usize,
            operator: (j / methods / starts) % operators + 1,
            population: (j / methods / starts / operators) as usize,
        }
    }

    /// The place (0-based) of trial `key` in plan order, the inverse of [`StudyPlan::key_at`];
    /// `None` for a key outside the plan.
    pub fn index_of(&self, key: TrialKey) -> Option<u64> {
        let method = Method::ALL.iter().position(|&m| m == key.method)? as u64;
        let inside = key.population < self.populations.len()
            && (1..=self.operators).contains(&key.operator)
            && key.start < self.starts.len();
        inside.then(|| {
            let operators = key.population as u64 * self.operators + key.operator - 1;
            (operators * self.starts.len() as u64 + key.start as u64) * Method::ALL.len() as u64
                + method
        })
    }

    /// Every trial of the plan, in order.
    pub fn keys(&self) -> Vec<TrialKey> {
        self.shard_keys(Shard::WHOLE)
    }

    /// How many trials one shard holds.
    pub fn shard_len(&self, shard: Shard) -> u64 {
        let total = self.trial_count();
        let first = shard.index - 1;
        if total <= first {
            0
        } else {
            (total - first).div_ceil(shard.count)
        }
    }

    /// The trials of one shard: `j = k − 1, k − 1 + n, …`.
    pub fn shard_keys(&self, shard: Shard) -> Vec<TrialKey> {
        (0..self.shard_len(shard))
            .map(|i| self.key_at(shard.index - 1 + i * shard.count))
            .collect()
    }

    /// The seed of trial `key`'s perception noise and operator draws (module docs): a row of
    /// `trials.csv` carries it, so a row edited or moved to another trial is caught.
    pub fn trial_seed(&self, key: TrialKey) -> u64 {
        let h = population_key(&self.populations[key.population]);
        derive_seed(self.seed, &[h, key.operator, key.start as u64 + 1])
    }

    /// The trial to run for `key`; `profiles` are the plan's, in order (their names are its
    /// populations: both draws hash the plan's name, as [`StudyPlan::trial_seed`] does).
    pub fn trial_spec(&self, profiles: &[OperatorProfile], key: TrialKey) -> OperatorTrialSpec {
        let profile = &profiles[key.population];
        let h = population_key(&self.populations[key.population]);
        OperatorTrialSpec {
            start_pose: self.starts[key.start].clone(),
            method: key.method,
            operator: profile.sample(derive_seed(self.seed, &[h, key.operator])),
            seed: self.trial_seed(key),
            time_limit_s: Some(self.time_limit_s),
            record_history: false,
            record_scene: false,
            record_tick_times: false,
        }
    }
}

/// One trial's measured outcome, as a row of `trials.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    pub key: TrialKey,
    pub seed: u64,
    pub completed: bool,
    /// Time on task in whole milliseconds (the time the trial ended when not completed).
    pub time_on_task_ms: u64,
    pub attempts: usize,
    /// Failed attempts by [`FailureKind::ALL`].
    pub failures: [usize; 4],
    pub fell_back_to_dc: bool,
    pub fell: bool,
    /// Largest door opening, rad, to 6 decimals.
    pub max_opening: String,
    /// What broke down, when the simulation could not carry the trial on.
    pub fault: Option<FaultKind>,
}

impl TrialRecord {
    pub fn from_trial(key: TrialKey, trial: &OperatorTrial) -> TrialRecord {
        let outcome = &trial.outcome;
        TrialRecord {
            key,
            seed: outcome.seed,
            completed: outcome.completed,
            time_on_task_ms: (outcome.time_on_task_s * 1e3).round() as u64,
            attempts: outcome.attempts.len(),
            failures: FailureKind::ALL.map(|k| outcome.failures_of(k)),
            fell_back_to_dc: trial.fell_back_to_dc,
            fell: outcome.fell,
            max_opening: format!("{:.6}", outcome.max_opening_rad()),
            fault: outcome.fault.as_ref().map(|f| f.kind),
        }
    }

    pub fn time_on_task_s(&self) -> f64 {
        self.time_on_task_ms as f64 / 1e3
    }

    pub fn failed(&self) -> usize {
        self.failures.iter().sum()
    }
}

/// A trial run of a study: its row and its trial (whose wall-clock split, `outcome.wall`, is
/// not part of any results file).
#[derive(Debug, Clone)]
pub struct StudyTrial {
    pub record: TrialRecord,
    pub trial: OperatorTrial,
}

/// Runs the trials `keys` (a shard's, or what a resumed run has left of them) in parallel on the
/// current rayon pool; results in the order of `keys` whatever the thread count. With `record_scene` each trial keeps what an MCAP recording
/// needs; `on_trial` sees each row and outcome as it finishes (to record, journal, count it), after
/// which the history and scene are dropped.
pub fn run_study<E>(
    setup: &TrialSetup,
    plan: &StudyPlan,
    profiles: &[OperatorProfile],
    keys: &[TrialKey],
    record_scene: bool,
    on_trial: &(dyn Fn(&TrialRecord, &OperatorTrial) -> Result<(), E> + Sync),
) -> Result<Vec<StudyTrial>, E>
where
    E: From<RunError> + Send,
{
    use rayon::prelude::*;
    keys.par_iter()
        .map(|&key| {
            let spec = OperatorTrialSpec {
                record_scene,
                ..plan.trial_spec(profiles, key)
            };
            let mut trial = run_operator_trial(setup, &spec)?;
            let record = TrialRecord::from_trial(key, &trial);
            on_trial(&record, &trial)?;
            trial.outcome.history = Vec::new();
            trial.outcome.scene = None;
            Ok(StudyTrial { record, trial })
        })
        .collect()
}
