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
//! `j mod n = k − 1` and writes their rows with the plan as a CSV header ([`trials_csv`]);
//! [`merge_shards`] checks that the shards are one plan's `1/n … n/n` and each holds exactly its
//! trials, and [`StudyReport`] renders the merged rows into the same bytes as one run. One run
//! goes through the same rows (times kept in whole milliseconds), so the two cannot drift.
//!
//! **Statistics** ([`super::statistics`]): per population and method, the mean (SD) over
//! operators of each operator's completion rate, mean time on task over its completed trials,
//! and mean failed attempts, as the paper reports them; a 95 % percentile bootstrap interval of
//! each mean over operators; and a paired sign-flip permutation test of DC against DC-AA on the
//! per-operator means. Everything is seeded from the plan: same plan, same bytes.

use std::fmt::Write as _;
use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::assisted_door::{AssistedDoorSetup, AssistedRunError};
use super::statistics::{
    BOOTSTRAP_RESAMPLES, SIGN_FLIP_DRAWS, bootstrap_mean_ci, mean_sd, paired_sign_flip_p,
};
use super::trial::{FailureKind, TrialOutcome, TrialSpec};
use crate::operator::{Method, OperatorProfile};
use crate::plot::{Figure, Line, Panel, PlotError, Rgb};
use crate::random::derive_seed;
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
    pub fn trial_spec(&self, profiles: &[OperatorProfile], key: TrialKey) -> TrialSpec {
        let profile = &profiles[key.population];
        let h = population_key(&profile.name);
        TrialSpec {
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

/// A stable 64-bit hash of a population's name (FNV-1a).
pub fn population_key(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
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
    pub fn from_outcome(key: TrialKey, outcome: &TrialOutcome) -> TrialRecord {
        TrialRecord {
            key,
            seed: outcome.seed,
            completed: outcome.completed,
            time_on_task_ms: (outcome.time_on_task_s * 1e3).round() as u64,
            attempts: outcome.attempts.len(),
            failures: FailureKind::ALL.map(|k| outcome.failures_of(k)),
            fell_back_to_dc: outcome.fell_back_to_dc,
            fell: outcome.fell,
            max_opening: format!("{:.6}", outcome.max_opening_rad),
        }
    }

    pub fn time_on_task_s(&self) -> f64 {
        self.time_on_task_ms as f64 / 1e3
    }

    pub fn failed(&self) -> usize {
        self.failures.iter().sum()
    }
}

/// A trial run of a study: its row and its outcome (whose wall-clock split, `outcome.wall`, is
/// not part of any results file).
#[derive(Debug, Clone)]
pub struct StudyTrial {
    pub record: TrialRecord,
    pub outcome: TrialOutcome,
}

/// Runs the shard's trials in parallel on the current rayon pool; results in plan order
/// whatever the thread count. With `record_scene` each trial keeps what an MCAP recording
/// needs; `on_trial` sees each outcome as it finishes (to record it, count progress), after
/// which the history and scene are dropped.
pub fn run_study<E>(
    setup: &AssistedDoorSetup,
    plan: &StudyPlan,
    profiles: &[OperatorProfile],
    shard: Shard,
    record_scene: bool,
    on_trial: &(dyn Fn(TrialKey, &TrialOutcome) -> Result<(), E> + Sync),
) -> Result<Vec<StudyTrial>, E>
where
    E: From<AssistedRunError> + Send,
{
    use rayon::prelude::*;
    plan.shard_keys(shard)
        .par_iter()
        .map(|&key| {
            let spec = TrialSpec {
                record_scene,
                ..plan.trial_spec(profiles, key)
            };
            let mut outcome = setup.run_trial(&spec)?;
            on_trial(key, &outcome)?;
            outcome.history = Vec::new();
            outcome.scene = None;
            Ok(StudyTrial {
                record: TrialRecord::from_outcome(key, &outcome),
                outcome,
            })
        })
        .collect()
}

const CSV_MAGIC: &str = "# teleassist feasibility study trials";
const CSV_COLUMNS: &str = "population,operator,start,method,seed,completed,time_on_task_s,attempts,failed_attempts,missed_grasp,turned_but_latched,both,not_pushed_open,fell_back_to_dc,fell,max_opening_rad";

/// The rows of `records` (plan order) as CSV, the plan and the shard in `#` lines before.
pub fn trials_csv(plan: &StudyPlan, shard: Shard, records: &[TrialRecord]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_MAGIC}");
    let _ = writeln!(s, "# scenario = {}", plan.scenario);
    let _ = writeln!(s, "# profiles = {}", plan.profiles.join(" "));
    let _ = writeln!(s, "# populations = {}", plan.populations.join(" "));
    let _ = writeln!(s, "# operators = {}", plan.operators);
    let _ = writeln!(s, "# seed = {}", plan.seed);
    let _ = writeln!(s, "# starts = {}", plan.starts.join(" "));
    let _ = writeln!(s, "# time_limit_s = {}", plan.time_limit_s);
    let _ = writeln!(s, "# plant = {}", plan.plant);
    let _ = writeln!(s, "# shard = {shard}");
    let _ = writeln!(s, "{CSV_COLUMNS}");
    let flag = |b: bool| if b { "yes" } else { "no" };
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}.{:03},{},{},{},{},{},{},{},{},{}",
            plan.populations[r.key.population],
            r.key.operator,
            plan.starts[r.key.start],
            r.key.method.name(),
            r.seed,
            flag(r.completed),
            r.time_on_task_ms / 1000,
            r.time_on_task_ms % 1000,
            r.attempts,
            r.failed(),
            r.failures[0],
            r.failures[1],
            r.failures[2],
            r.failures[3],
            flag(r.fell_back_to_dc),
            flag(r.fell),
            r.max_opening
        );
    }
    s
}

/// A problem with a shard file, at a line (1-based; 0: the file as a whole).
#[derive(Debug, thiserror::Error)]
#[error("{path}{}: {message}", if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct ShardError {
    pub path: String,
    pub line: usize,
    pub message: String,
}

/// Reads a `trials.csv` (whole or shard): its plan, shard and rows.
pub fn parse_trials_csv(
    path: &str,
    text: &str,
) -> Result<(StudyPlan, Shard, Vec<TrialRecord>), ShardError> {
    let error = |line: usize, message: String| ShardError {
        path: path.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut next = |what: &str| {
        lines
            .next()
            .ok_or_else(|| error(0, format!("ends before {what}")))
    };
    let (n, magic) = next("its first line")?;
    if magic != CSV_MAGIC {
        return Err(error(
            n,
            format!("expected {CSV_MAGIC:?}: not a file written by `teleassist study`"),
        ));
    }
    let mut header = |name: &str| -> Result<(usize, String), ShardError> {
        let (n, line) = next(&format!("`# {name} = …`"))?;
        line.strip_prefix("# ")
            .and_then(|l| l.split_once(" = "))
            .filter(|(k, _)| *k == name)
            .map(|(_, v)| (n, v.to_string()))
            .ok_or_else(|| error(n, format!("expected `# {name} = …`, found {line:?}")))
    };
    let words = |v: &str| v.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    let scenario = header("scenario")?.1;
    let profiles = words(&header("profiles")?.1);
    let populations = words(&header("populations")?.1);
    let (n, v) = header("operators")?;
    let operators = v
        .parse()
        .map_err(|e| error(n, format!("operators {v:?}: {e}")))?;
    let (n, v) = header("seed")?;
    let seed = v
        .parse()
        .map_err(|e| error(n, format!("seed {v:?}: {e}")))?;
    let starts = words(&header("starts")?.1);
    let (n, v) = header("time_limit_s")?;
    let time_limit_s: f64 = v
        .parse()
        .map_err(|e| error(n, format!("time_limit_s {v:?}: {e}")))?;
    let (n, v) = header("plant")?;
    let plant = PlantBackend::from_name(&v)
        .ok_or_else(|| error(n, format!("plant {v:?}: expected rapier or mujoco")))?;
    let (n, v) = header("shard")?;
    let shard = Shard::parse(&v).map_err(|e| error(n, format!("shard {v:?}: {e}")))?;
    if populations.is_empty() || populations.len() != profiles.len() {
        return Err(error(
            0,
            format!(
                "{} populations for {} profiles: expected one population per profile",
                populations.len(),
                profiles.len()
            ),
        ));
    }
    if starts.is_empty()
        || !(time_limit_s.is_finite() && time_limit_s > 0.0)
        || !(1..=MAX_OPERATORS).contains(&operators)
    {
        return Err(error(
            0,
            format!(
                "expected at least one start, 1..={MAX_OPERATORS} operators and a positive time limit"
            ),
        ));
    }
    let plan = StudyPlan {
        scenario,
        profiles,
        populations,
        operators,
        seed,
        starts,
        time_limit_s,
        plant,
    };
    let (n, columns) = next("the column names")?;
    if columns != CSV_COLUMNS {
        return Err(error(n, format!("expected the columns {CSV_COLUMNS:?}")));
    }
    let mut records = Vec::new();
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 16 {
            return Err(error(
                n,
                format!("expected 16 fields, found {}", fields.len()),
            ));
        }
        let field = |i: usize| fields[i];
        let bad = |i: usize, expected: &str| {
            let name = CSV_COLUMNS.split(',').nth(i).unwrap_or("?");
            error(n, format!("{name} {:?}: expected {expected}", fields[i]))
        };
        let index = |i: usize, names: &[String]| {
            names
                .iter()
                .position(|x| x == field(i))
                .ok_or_else(|| bad(i, &format!("one of {}", names.join(", "))))
        };
        let number = |i: usize| field(i).parse::<usize>().map_err(|_| bad(i, "a count"));
        let flag = |i: usize| match field(i) {
            "yes" => Ok(true),
            "no" => Ok(false),
            _ => Err(bad(i, "yes or no")),
        };
        let time_on_task_ms = field(6)
            .split_once('.')
            .filter(|(_, ms)| ms.len() == 3)
            .and_then(|(s, ms)| Some(s.parse::<u64>().ok()? * 1000 + ms.parse::<u64>().ok()?))
            .ok_or_else(|| bad(6, "seconds with 3 decimals"))?;
        let operator = field(1)
            .parse::<u64>()
            .ok()
            .filter(|&i| (1..=plan.operators).contains(&i))
            .ok_or_else(|| bad(1, &format!("an operator 1..={}", plan.operators)))?;
        let max_opening = field(15);
        if max_opening.parse::<f64>().is_err() {
            return Err(bad(15, "a number"));
        }
        let failures = [number(9)?, number(10)?, number(11)?, number(12)?];
        if number(8)? != failures.iter().sum::<usize>() {
            return Err(bad(8, "the sum of the four kinds"));
        }
        records.push(TrialRecord {
            key: TrialKey {
                population: index(0, &plan.populations)?,
                operator,
                start: index(2, &plan.starts)?,
                method: Method::parse(field(3)).ok_or_else(|| bad(3, "DC or DC-AA"))?,
            },
            seed: field(4).parse().map_err(|_| bad(4, "a seed"))?,
            completed: flag(5)?,
            time_on_task_ms,
            attempts: number(7)?,
            failures,
            fell_back_to_dc: flag(13)?,
            fell: flag(14)?,
            max_opening: max_opening.to_string(),
        });
    }
    let expected = plan.shard_len(shard);
    let in_order = records
        .iter()
        .enumerate()
        .all(|(i, r)| r.key == plan.key_at(shard.index - 1 + i as u64 * shard.count));
    if records.len() as u64 != expected || !in_order {
        return Err(error(
            0,
            format!(
                "holds {} trials; shard {shard} of its plan holds {expected} (in plan order): the file is incomplete or edited",
                records.len(),
            ),
        ));
    }
    Ok((plan, shard, records))
}

/// Merges the shards `1/n … n/n` of one plan (any order) into the plan's rows.
pub fn merge_shards(
    shards: &[(String, String)],
) -> Result<(StudyPlan, Vec<TrialRecord>), ShardError> {
    let whole = |message: String| ShardError {
        path: shards.first().map_or_else(String::new, |(p, _)| p.clone()),
        line: 0,
        message,
    };
    let mut parsed = Vec::new();
    for (path, text) in shards {
        parsed.push((path, parse_trials_csv(path, text)?));
    }
    let Some((_, (plan, first, _))) = parsed.first() else {
        return Err(whole("no shard files given".into()));
    };
    let (plan, count) = (plan.clone(), first.count);
    for (path, (other, shard, _)) in &parsed {
        if *other != plan {
            return Err(ShardError {
                path: path.to_string(),
                line: 0,
                message: "its plan (scenario, profiles, operators, seed, starts or time limit) differs from the first shard's".into(),
            });
        }
        if shard.count != count {
            return Err(ShardError {
                path: path.to_string(),
                line: 0,
                message: format!("shard {shard} of a study split {count} ways"),
            });
        }
    }
    let mut indices: Vec<u64> = parsed.iter().map(|(_, (_, s, _))| s.index).collect();
    indices.sort_unstable();
    if indices != (1..=count).collect::<Vec<_>>() {
        return Err(whole(format!(
            "expected shards 1/{count} … {count}/{count} once each, found {}",
            indices
                .iter()
                .map(|i| format!("{i}/{count}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let mut records: Vec<TrialRecord> = parsed.into_iter().flat_map(|(_, (_, _, r))| r).collect();
    records.sort_by_key(|r| r.key);
    Ok((plan, records))
}

/// One population × method cell: mean (SD) over operators, 95 % bootstrap interval of the mean.
#[derive(Debug, Clone, Serialize)]
pub struct Measure {
    /// Operators with a value (time: those who completed at least one trial).
    pub operators: usize,
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    pub ci95: Option<[f64; 2]>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub population: String,
    pub method: &'static str,
    pub trials: usize,
    pub completed_trials: usize,
    /// Completion rate, %.
    pub completion_percent: Measure,
    pub time_on_task_s: Measure,
    pub failed_attempts: Measure,
    /// Failed attempts by kind, summed over trials (missed grasp, turned but latched, both,
    /// not pushed open).
    pub failures_by_kind: [usize; 4],
    pub fell_back_to_dc: usize,
    pub fell: usize,
    /// The paper's mean and SD, when it reports this cell.
    pub paper: Option<PaperCell>,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct PaperCell {
    pub completion_percent: [f64; 2],
    pub time_on_task_s: [f64; 2],
    pub failed_attempts: [f64; 2],
}

/// DC against DC-AA in one population, on one measure.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub population: String,
    pub measure: &'static str,
    /// Operators with both values.
    pub pairs: usize,
    /// Mean of DC-AA − DC over those operators.
    pub mean_difference: Option<f64>,
    /// Two-sided paired sign-flip permutation p-value.
    pub p_value: Option<f64>,
    /// Whether DC-AA is better than DC in the cell means (completion ≥, time <, failed <).
    pub dcaa_better: bool,
}

/// The study's results (summary.json).
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    pub plan: StudyPlan,
    pub cells: Vec<Cell>,
    pub comparisons: Vec<Comparison>,
    #[serde(skip)]
    pub records: Vec<TrialRecord>,
    /// Per population, per method ([`Method::ALL`] order), each operator's means.
    #[serde(skip)]
    operator_scores: Vec<[Vec<OperatorScores>; 2]>,
}

/// One operator's means over its trials by one method.
#[derive(Debug, Clone)]
struct OperatorScores {
    completion: f64,
    time: Option<f64>,
    failed: f64,
}

impl OperatorScores {
    /// Measure `m` of [`MEASURES`].
    fn value(&self, m: usize) -> Option<f64> {
        match m {
            0 => Some(self.completion),
            1 => self.time,
            _ => Some(self.failed),
        }
    }
}

const MEASURES: [&str; 3] = ["completion_percent", "time_on_task_s", "failed_attempts"];

impl StudyReport {
    /// The report of a whole plan's rows (plan order).
    pub fn new(plan: StudyPlan, records: Vec<TrialRecord>) -> StudyReport {
        // Each operator's trials by each method, in one pass.
        let mut by_operator: std::collections::BTreeMap<(usize, u64, Method), Vec<&TrialRecord>> =
            std::collections::BTreeMap::new();
        for r in &records {
            by_operator
                .entry((r.key.population, r.key.operator, r.key.method))
                .or_default()
                .push(r);
        }
        let scores = |p: usize, method: Method| -> Vec<OperatorScores> {
            (1..=plan.operators)
                .map(|i| {
                    let rows = by_operator
                        .get(&(p, i, method))
                        .map_or(&[][..], Vec::as_slice);
                    let n = rows.len().max(1) as f64;
                    let done: Vec<f64> = rows
                        .iter()
                        .filter(|r| r.completed)
                        .map(|r| r.time_on_task_s())
                        .collect();
                    OperatorScores {
                        completion: 100.0 * done.len() as f64 / n,
                        time: (!done.is_empty())
                            .then(|| done.iter().sum::<f64>() / done.len() as f64),
                        failed: rows.iter().map(|r| r.failed() as f64).sum::<f64>() / n,
                    }
                })
                .collect()
        };
        let values = |s: &[OperatorScores], m: usize| -> Vec<Option<f64>> {
            s.iter().map(|o| o.value(m)).collect()
        };
        let mut operator_scores = Vec::new();
        let mut cells = Vec::new();
        let mut comparisons = Vec::new();
        for (p, population) in plan.populations.iter().enumerate() {
            let h = population_key(population);
            let by_method = Method::ALL.map(|m| scores(p, m));
            operator_scores.push(by_method.clone());
            for (mi, method) in Method::ALL.into_iter().enumerate() {
                let rows: Vec<&TrialRecord> = records
                    .iter()
                    .filter(|r| r.key.population == p && r.key.method == method)
                    .collect();
                let measure = |m: usize| {
                    let v: Vec<f64> = values(&by_method[mi], m).into_iter().flatten().collect();
                    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(
                        plan.seed,
                        &[h, 10 + mi as u64, m as u64],
                    ));
                    let (mean, sd) = mean_sd(&v);
                    Measure {
                        operators: v.len(),
                        mean: mean.is_finite().then_some(mean),
                        sd: sd.is_finite().then_some(sd),
                        ci95: (!v.is_empty()).then(|| {
                            let (lo, hi) = bootstrap_mean_ci(&v, BOOTSTRAP_RESAMPLES, &mut rng);
                            [lo, hi]
                        }),
                    }
                };
                let paper = PAPER_TABLE_II
                    .iter()
                    .find(|(pop, m, _)| pop == population && *m == method)
                    .map(|(_, _, v)| PaperCell {
                        completion_percent: [v[0], v[1]],
                        time_on_task_s: [v[2], v[3]],
                        failed_attempts: [v[4], v[5]],
                    });
                cells.push(Cell {
                    population: population.clone(),
                    method: method.name(),
                    trials: rows.len(),
                    completed_trials: rows.iter().filter(|r| r.completed).count(),
                    completion_percent: measure(0),
                    time_on_task_s: measure(1),
                    failed_attempts: measure(2),
                    failures_by_kind: std::array::from_fn(|k| {
                        rows.iter().map(|r| r.failures[k]).sum()
                    }),
                    fell_back_to_dc: rows.iter().filter(|r| r.fell_back_to_dc).count(),
                    fell: rows.iter().filter(|r| r.fell).count(),
                    paper,
                });
            }
            for (m, name) in MEASURES.into_iter().enumerate() {
                let dc = values(&by_method[0], m);
                let aa = values(&by_method[1], m);
                let differences: Vec<f64> = dc
                    .iter()
                    .zip(&aa)
                    .filter_map(|(d, a)| Some((*a)? - (*d)?))
                    .collect();
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(plan.seed, &[h, 20, m as u64]));
                let means = [0, 1].map(|mi| {
                    let v: Vec<f64> = values(&by_method[mi], m).into_iter().flatten().collect();
                    mean_sd(&v).0
                });
                let dcaa_better = match m {
                    0 => means[1] >= means[0],
                    _ => means[1] < means[0],
                };
                comparisons.push(Comparison {
                    population: population.clone(),
                    measure: name,
                    pairs: differences.len(),
                    mean_difference: (!differences.is_empty()).then(|| mean_sd(&differences).0),
                    p_value: paired_sign_flip_p(&differences, SIGN_FLIP_DRAWS, &mut rng),
                    dcaa_better,
                });
            }
        }
        StudyReport {
            plan,
            cells,
            comparisons,
            records,
            operator_scores,
        }
    }

    /// `summary.json`.
    pub fn summary_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }

    /// `trials.csv` of the whole plan.
    pub fn trials_csv(&self) -> String {
        trials_csv(&self.plan, Shard::WHOLE, &self.records)
    }

    /// The command that reproduces the study.
    pub fn command(&self) -> String {
        let p = &self.plan;
        format!(
            "teleassist study {} --profiles {} --operators {} --seed {} --plant {}",
            p.scenario,
            p.profiles.join(" "),
            p.operators,
            p.seed,
            p.plant
        )
    }

    /// The paper-layout table (what the CLI prints).
    pub fn table(&self) -> String {
        let mut s = String::new();
        s += "| population | method | completion rate [%] | paper | time on task [s] | paper | failed attempts # | paper |\n";
        s += "|---|---|---|---|---|---|---|---|\n";
        let ms = |m: &Measure, digits: usize| match (m.mean, m.sd) {
            (Some(mean), Some(sd)) => format!("{mean:.digits$} ({sd:.digits$})"),
            _ => "–".to_string(),
        };
        let paper = |v: Option<[f64; 2]>| {
            v.map_or("–".to_string(), |[m, sd]| format!("{m:.1} ({sd:.1})"))
        };
        for c in &self.cells {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                c.population,
                c.method,
                ms(&c.completion_percent, 1),
                paper(c.paper.map(|p| p.completion_percent)),
                ms(&c.time_on_task_s, 1),
                paper(c.paper.map(|p| p.time_on_task_s)),
                ms(&c.failed_attempts, 2),
                paper(c.paper.map(|p| p.failed_attempts)),
            );
        }
        s
    }

    /// Whether DC-AA beat DC on all three measures in every population.
    pub fn dcaa_better_everywhere(&self) -> bool {
        self.comparisons.iter().all(|c| c.dcaa_better)
    }

    /// `table.md`.
    pub fn markdown(&self) -> String {
        let p = &self.plan;
        let mut s = String::new();
        s += "# Feasibility study: DC and DC-AA (paper Table II)\n\n";
        let _ = write!(
            s,
            "Generated by `{}`. {} operators per population ({}), each opening the door of `{}` \
             by direct control (DC) and with the assistive autonomy (DC-AA) from each start pose \
             ({}), {} s limit: {} trials. Operators are seeded draws of their population's \
             profile; they see the scene only through their awareness model and act by the \
             policy of src/operator/policy.rs; the trial runner measures from the ground truth of \
             the {} plant (src/study/trial.rs). Mean (SD) are over operators of each operator's own \
             means, as in the paper (time on task over completed trials). **Nothing is fitted to \
             the paper:** every operator parameter comes from the literature or is a stated \
             choice (operators/*.toml).\n\n",
            self.command(),
            p.operators,
            p.populations.join(", "),
            p.scenario,
            p.starts.join(", "),
            p.time_limit_s,
            self.records.len(),
            p.plant
        );
        s += &self.table();
        s += "\nPaper: Penco et al. 2024, Table II (4 experts, 4 novices, 3 trials each by each method).\n\n";
        s += "## Statistics\n\n";
        s += "95 % percentile bootstrap intervals of the mean over operators (4000 resamples); p: two-sided paired sign-flip permutation test of DC-AA − DC over operators (exact up to 16 operators, so with 4 operators p ≥ 0.125 whatever the effect).\n\n";
        s += "| population | method | completion [%] (95 % CI) | time on task [s] (95 % CI) | failed attempts (95 % CI) | failures by kind | fell back to DC | robot fell |\n";
        s += "|---|---|---|---|---|---|---|---|\n";
        let ci = |m: &Measure, digits: usize| match (m.mean, m.ci95) {
            (Some(mean), Some([lo, hi])) => {
                format!("{mean:.digits$} [{lo:.digits$}, {hi:.digits$}]")
            }
            _ => "–".to_string(),
        };
        for c in &self.cells {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {}/{} | {}/{} |",
                c.population,
                c.method,
                ci(&c.completion_percent, 1),
                ci(&c.time_on_task_s, 1),
                ci(&c.failed_attempts, 2),
                c.failures_by_kind
                    .iter()
                    .map(|k| k.to_string())
                    .collect::<Vec<_>>()
                    .join(" / "),
                c.fell_back_to_dc,
                c.trials,
                c.fell,
                c.trials,
            );
        }
        s += "\nFailures by kind: missed grasp / turned but latched / both / not pushed open.\n\n";
        s += "| population | measure | operators | DC-AA − DC | p | DC-AA better |\n";
        s += "|---|---|---|---|---|---|\n";
        for c in &self.comparisons {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                c.population,
                c.measure,
                c.pairs,
                c.mean_difference
                    .map_or("–".to_string(), |d| format!("{d:+.2}")),
                c.p_value.map_or("–".to_string(), |p| format!("{p:.4}")),
                if c.dcaa_better { "yes" } else { "no" }
            );
        }
        let _ = writeln!(
            s,
            "\nDC-AA completes at least as often, faster and with fewer failed attempts than DC in every population: **{}**.",
            if self.dcaa_better_everywhere() {
                "yes"
            } else {
                "no"
            }
        );
        s
    }
}

impl StudyReport {
    /// `feasibility.{png,svg}`: one panel per measure; per population and method the operators'
    /// own means (dots), our mean with its 95 % bootstrap interval, and the paper's mean ± SD
    /// beside it.
    pub fn figure(&self) -> Figure {
        use crate::plot::palette;
        let slot = |p: usize, mi: usize| (3 * p + mi + 1) as f64;
        let x_label = self
            .plan
            .populations
            .iter()
            .enumerate()
            .flat_map(|(p, population)| {
                Method::ALL
                    .into_iter()
                    .enumerate()
                    .map(move |(mi, m)| format!("{} {population} {}", slot(p, mi), m.name()))
            })
            .collect::<Vec<_>>()
            .join(" · ");
        let mut panels = Vec::new();
        for (m, (title, unit)) in [
            ("completion rate", "%"),
            ("time on task (completed trials)", "s"),
            ("failed attempts", "per trial"),
        ]
        .into_iter()
        .enumerate()
        {
            let mut panel = Panel {
                title: title.to_string(),
                x_label: x_label.clone(),
                y_label: format!("{title} [{unit}]"),
                x_range: Some((0.0, 3.0 * self.plan.populations.len() as f64)),
                ..Panel::default()
            };
            let segment = |points: Vec<(f64, f64)>, color: Rgb, alpha: f64, width: u32| Line {
                points,
                color,
                alpha,
                width,
            };
            for (p, population) in self.plan.populations.iter().enumerate() {
                for (mi, method) in Method::ALL.into_iter().enumerate() {
                    let x = slot(p, mi);
                    let color = [palette::ORANGE, palette::BLUE][mi];
                    let Some(cell) = self
                        .cells
                        .iter()
                        .find(|c| &c.population == population && c.method == method.name())
                    else {
                        continue;
                    };
                    let measure = [
                        &cell.completion_percent,
                        &cell.time_on_task_s,
                        &cell.failed_attempts,
                    ][m];
                    for v in self.operator_scores[p][mi]
                        .iter()
                        .filter_map(|o| o.value(m))
                    {
                        panel
                            .lines
                            .push(segment(vec![(x - 0.3, v), (x - 0.1, v)], color, 0.6, 2));
                    }
                    if let (Some(mean), Some([lo, hi])) = (measure.mean, measure.ci95) {
                        panel
                            .lines
                            .push(segment(vec![(x, lo), (x, hi)], color, 1.0, 2));
                        panel.lines.push(segment(
                            vec![(x - 0.12, mean), (x + 0.12, mean)],
                            color,
                            1.0,
                            4,
                        ));
                    }
                    if let Some(paper) = cell.paper {
                        let [mean, sd] = [
                            paper.completion_percent,
                            paper.time_on_task_s,
                            paper.failed_attempts,
                        ][m];
                        let px = x + 0.3;
                        panel.lines.push(segment(
                            vec![(px, mean - sd), (px, mean + sd)],
                            palette::BLACK,
                            1.0,
                            2,
                        ));
                        panel.lines.push(segment(
                            vec![(px - 0.1, mean), (px + 0.1, mean)],
                            palette::BLACK,
                            1.0,
                            4,
                        ));
                    }
                }
            }
            panels.push(panel);
        }
        Figure {
            title: format!(
                "Feasibility study (paper Table II): {} operators per population, {} trials",
                self.plan.operators,
                self.records.len()
            ),
            legend: vec![
                (
                    "DC: operators (left), mean and 95 % CI".into(),
                    palette::ORANGE,
                ),
                (
                    "DC-AA: operators (left), mean and 95 % CI".into(),
                    palette::BLUE,
                ),
                ("paper: mean ± SD (right)".into(), palette::BLACK),
            ],
            rows: 1,
            cols: panels.len(),
            panels,
            panel_size: (520, 420),
        }
    }
}

/// Writes `table.md`, `trials.csv`, `summary.json` and `feasibility.{png,svg}` into `dir`
/// (created if missing), each atomically, after all of them are rendered.
pub fn write_report(dir: &Path, report: &StudyReport) -> Result<(), PlotError> {
    let figure = report.figure();
    let (png, svg) = (figure.png()?, figure.svg()?);
    let (markdown, csv, json) = (
        report.markdown(),
        report.trials_csv(),
        report.summary_json(),
    );
    let files: [(&str, &[u8]); 5] = [
        ("table.md", markdown.as_bytes()),
        ("trials.csv", csv.as_bytes()),
        ("summary.json", json.as_bytes()),
        ("feasibility.png", &png),
        ("feasibility.svg", svg.as_bytes()),
    ];
    std::fs::create_dir_all(dir).map_err(|source| crate::promp::DataError::Io {
        path: dir.to_owned(),
        source,
    })?;
    for (name, contents) in files {
        crate::promp::io::write_atomically(&dir.join(name), contents)?;
    }
    Ok(())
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
