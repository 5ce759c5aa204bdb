//! The feasibility study (paper §IV-C, Table II; DESIGN §8): operators of each population do
//! the door by direct control (DC) and with the assistive autonomy (DC-AA) from every start
//! pose of the scenario, within its time limit (`teleassist study`).
//!
//! **Trials and seeds.** A study is its [`StudyPlan`]. Its trials are every (population,
//! operator 1..=N, start pose, method), in that order. Operator `i` of a population is the
//! profile's draw with seed `derive_seed(seed, [h, i])`, `h` a hash of the population's name:
//! the same person in all of its trials. A trial's seed (perception noise, the operator's
//! misjudgement, motor noise and times) is `derive_seed(seed, [h, i, start + 1])`, the same for
//! both methods: the comparison of DC with DC-AA is paired, trial for trial, with common random
//! numbers (DESIGN §4 lists the method among the seed's labels; leaving it out removes noise
//! from the comparison and nothing else). Each trial starts from a fresh operator state: the
//! paper's people carried practice from trial to trial, ours do not.
//!
//! **Scale-out.** `--shard k/n` runs the trials whose index `j` (0-based, in plan order) has
//! `j mod n = k − 1` and writes their rows with the plan as a CSV header ([`trials_csv`],
//! `shards.rs`); [`merge_shards`] checks that the shards are one plan's `1/n … n/n` and each holds exactly its
//! trials, and [`StudyReport`] (`report.rs`) renders the merged rows into the same bytes as one run. One run
//! goes through the same rows (times kept in whole milliseconds), so the two cannot drift.
//!
//! **Statistics** ([`crate::studies::statistics`]): per population and method, the mean (SD) over
//! operators of each operator's completion rate, mean time on task over its completed trials,
//! and mean failed attempts, as the paper reports them; a 95 % percentile bootstrap interval of
//! each mean over operators; and a paired sign-flip permutation test of DC against DC-AA on the
//! per-operator means. Everything is seeded from the plan: same plan, same bytes.

mod report;
mod shards;

pub use report::{Cell, Comparison, Measure, PaperCell, StudyReport, write_report};
pub use shards::{
    ShardError, index_ranges, merge_shards, parse_trials_csv, plan_differences, shard_file_name,
    shard_of_file_name, shards_in_dir, trials_csv,
};

use super::operator_trial::{OperatorTrial, OperatorTrialSpec, population_key, run_operator_trial};
use crate::operator::{Method, OperatorProfile};
use crate::random::derive_seed;
use crate::runtime::{FailureKind, RunError, TrialSetup};
use serde::Serialize;

use crate::sim::PlantBackend;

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

impl StudyPlan {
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

    /// The trial to run for `key`; `profiles` are the plan's, in order.
    pub fn trial_spec(&self, profiles: &[OperatorProfile], key: TrialKey) -> OperatorTrialSpec {
        let profile = &profiles[key.population];
        let h = population_key(&profile.name);
        OperatorTrialSpec {
            start_pose: self.starts[key.start].clone(),
            method: key.method,
            operator: profile.sample(derive_seed(self.seed, &[h, key.operator])),
            seed: derive_seed(self.seed, &[h, key.operator, key.start as u64 + 1]),
            time_limit_s: Some(self.time_limit_s),
            record_history: false,
            record_scene: false,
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

/// Runs the shard's trials in parallel on the current rayon pool; results in plan order
/// whatever the thread count. With `record_scene` each trial keeps what an MCAP recording
/// needs; `on_trial` sees each outcome as it finishes (to record it, count progress), after
/// which the history and scene are dropped.
pub fn run_study<E>(
    setup: &TrialSetup,
    plan: &StudyPlan,
    profiles: &[OperatorProfile],
    shard: Shard,
    record_scene: bool,
    on_trial: &(dyn Fn(TrialKey, &OperatorTrial) -> Result<(), E> + Sync),
) -> Result<Vec<StudyTrial>, E>
where
    E: From<RunError> + Send,
{
    use rayon::prelude::*;
    plan.shard_keys(shard)
        .par_iter()
        .map(|&key| {
            let spec = OperatorTrialSpec {
                record_scene,
                ..plan.trial_spec(profiles, key)
            };
            let mut trial = run_operator_trial(setup, &spec)?;
            on_trial(key, &trial)?;
            trial.outcome.history = Vec::new();
            trial.outcome.scene = None;
            Ok(StudyTrial {
                record: TrialRecord::from_trial(key, &trial),
                trial,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> StudyPlan {
        StudyPlan {
            scenario: "s.toml".into(),
            profiles: vec!["a.toml".into(), "b.toml".into()],
            populations: vec!["expert".into(), "novice".into()],
            operators: 2,
            seed: 7,
            starts: vec!["left".into(), "right".into()],
            time_limit_s: 120.0,
            plant: PlantBackend::Rapier,
        }
    }

    fn record(key: TrialKey, completed: bool, ms: u64, failed: usize) -> TrialRecord {
        TrialRecord {
            key,
            seed: key.operator * 10 + key.start as u64,
            completed,
            time_on_task_ms: ms,
            attempts: failed + 1,
            failures: [failed, 0, 0, 0],
            fell_back_to_dc: false,
            fell: false,
            max_opening: "0.350000".into(),
        }
    }

    fn records(plan: &StudyPlan) -> Vec<TrialRecord> {
        plan.keys()
            .into_iter()
            .enumerate()
            .map(|(j, k)| {
                let dc = k.method == Method::Direct;
                let ms = (if dc { 20_123 } else { 10_007 }) + j as u64;
                record(k, !dc || j % 3 != 0, ms, usize::from(dc) * (j % 2))
            })
            .collect()
    }

    #[test]
    fn shards_partition_the_plan() {
        let plan = plan();
        let all = plan.keys();
        assert_eq!(all.len(), 2 * 2 * 2 * 2);
        let mut nested = Vec::new();
        for population in 0..2 {
            for operator in 1..=2 {
                for start in 0..2 {
                    for method in Method::ALL {
                        nested.push(TrialKey {
                            population,
                            operator,
                            start,
                            method,
                        });
                    }
                }
            }
        }
        assert_eq!(
            all, nested,
            "plan order: population, operator, start, method"
        );
        for n in 1..=5 {
            let mut union: Vec<TrialKey> = (1..=n)
                .flat_map(|k| plan.shard_keys(Shard { index: k, count: n }))
                .collect();
            union.sort();
            assert_eq!(union, all, "{n} shards");
        }
    }

    #[test]
    fn csv_round_trips_and_shards_merge_into_the_whole() {
        let plan = plan();
        let rows = records(&plan);
        let whole = trials_csv(&plan, Shard::WHOLE, &rows);
        let (p, shard, parsed) = parse_trials_csv("t.csv", &whole).expect("parses");
        assert_eq!((p, shard, &parsed), (plan.clone(), Shard::WHOLE, &rows));
        let shards: Vec<(String, String)> = [2, 3, 1]
            .into_iter()
            .map(|k| {
                let shard = Shard { index: k, count: 3 };
                let keys = plan.shard_keys(shard);
                let part: Vec<TrialRecord> = rows
                    .iter()
                    .filter(|r| keys.contains(&r.key))
                    .cloned()
                    .collect();
                (format!("s{k}.csv"), trials_csv(&plan, shard, &part))
            })
            .collect();
        let (merged_plan, merged) = merge_shards(&shards).expect("merges");
        let a = StudyReport::new(merged_plan, merged);
        let b = StudyReport::new(plan, rows);
        assert_eq!(a.trials_csv(), whole);
        assert_eq!(a.summary_json(), b.summary_json());
        assert_eq!(a.markdown(), b.markdown());
        // A shard missing, or given twice.
        let e = merge_shards(&shards[..2]).expect_err("incomplete");
        assert!(e.to_string().contains("expected shards 1/3 … 3/3"), "{e}");
        let twice = vec![shards[0].clone(), shards[0].clone(), shards[1].clone()];
        assert!(merge_shards(&twice).is_err());
    }

    #[test]
    fn bad_rows_are_named_by_line_and_column() {
        let plan = plan();
        let good = trials_csv(&plan, Shard::WHOLE, &records(&plan));
        let edit = |from: &str, to: &str| good.replacen(from, to, 1);
        let e = parse_trials_csv("t.csv", &edit(",yes,", ",maybe,")).expect_err("flag");
        assert!(
            e.to_string().starts_with("t.csv:13: completed \"maybe\""),
            "{e}"
        );
        let e = parse_trials_csv("t.csv", &edit("expert,1,", "expert,9,")).expect_err("operator");
        assert!(e.to_string().contains("an operator 1..=2"), "{e}");
        let e = parse_trials_csv("t.csv", &edit("# seed = 7", "# seed = x")).expect_err("seed");
        assert!(e.to_string().starts_with("t.csv:6: seed"), "{e}");
        let e = parse_trials_csv("t.csv", &edit("# plant = rapier", "# plant = bullet"))
            .expect_err("plant");
        assert!(
            e.to_string()
                .starts_with("t.csv:9: plant \"bullet\": expected rapier or mujoco"),
            "{e}"
        );
        let truncated: String = good.lines().take(13).map(|l| format!("{l}\n")).collect();
        let e = parse_trials_csv("t.csv", &truncated).expect_err("truncated");
        assert!(e.to_string().contains("incomplete or edited"), "{e}");
        assert!(parse_trials_csv("t.csv", "").is_err());
        assert!(parse_trials_csv("t.csv", "population,operator\n").is_err());
    }

    #[test]
    fn cells_aggregate_over_operators_and_compare_paired() {
        let plan = plan();
        let rows = records(&plan);
        let report = StudyReport::new(plan, rows);
        assert_eq!(report.cells.len(), 4);
        let dc = &report.cells[0];
        assert_eq!((dc.population.as_str(), dc.method), ("expert", "DC"));
        assert_eq!(dc.trials, 4);
        assert_eq!(dc.completion_percent.operators, 2);
        let aa = &report.cells[1];
        assert_eq!(aa.completion_percent.mean, Some(100.0));
        assert_eq!(aa.completion_percent.sd, Some(0.0));
        assert_eq!(aa.completion_percent.ci95, Some([100.0, 100.0]));
        assert!(aa.paper.is_some());
        let time = report
            .comparisons
            .iter()
            .find(|c| c.population == "expert" && c.measure == "time_on_task_s")
            .expect("time comparison");
        assert!(time.dcaa_better && time.mean_difference.expect("pairs") < -10.0);
        // Two operators: 4 sign patterns, both differences negative ⇒ p = 2/4.
        assert_eq!(time.p_value, Some(0.5));
    }
}
