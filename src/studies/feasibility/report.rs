//! The feasibility study's report: per population and method the paper's statistics over
//! operators with bootstrap intervals and paired tests ([`StudyReport`]), rendered as the table,
//! `summary.json`, `trials.csv` and the figure, and written atomically ([`write_report`]).

use std::fmt::Write as _;
use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::plan::{PAPER_TABLE_II, Shard, StudyPlan, TrialRecord};
use super::shards::trials_csv;
use crate::files::{WriteError, write_all_atomically};
use crate::operator::Method;
use crate::plot::{Figure, Line, Panel, PlotError, Rgb};
use crate::random::derive_seed;
use crate::studies::operator_trial::population_key;
use crate::studies::statistics::{
    BOOTSTRAP_RESAMPLES, SIGN_FLIP_DRAWS, bootstrap_mean_ci, mean_sd, paired_sign_flip_p,
};

/// How a trial that did not open the door counts in the time on task. The paper does not say
/// which it used; a study chooses (`--time-on-task`) and every table says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeOnTask {
    /// Each operator's mean over its completed trials; one that completed none has no time.
    #[default]
    Completed,
    /// Each operator's mean over all its trials, one not completed (time out, fall, fault)
    /// counted as the time limit.
    Limit,
}

impl TimeOnTask {
    /// From `completed` or `limit`.
    pub fn parse(text: &str) -> Option<TimeOnTask> {
        match text {
            "completed" => Some(TimeOnTask::Completed),
            "limit" => Some(TimeOnTask::Limit),
            _ => None,
        }
    }

    /// The option's value.
    pub fn name(self) -> &'static str {
        match self {
            TimeOnTask::Completed => "completed",
            TimeOnTask::Limit => "limit",
        }
    }

    /// What the time on task is, for a caption (`limit_s`: the trials' limit).
    fn describe(self, limit_s: f64) -> String {
        match self {
            TimeOnTask::Completed => "time on task over completed trials".to_string(),
            TimeOnTask::Limit => {
                format!(
                    "time on task over all trials, one not completed counted as the {limit_s} s limit"
                )
            }
        }
    }

    /// The figure's panel title.
    fn panel_title(self) -> &'static str {
        match self {
            TimeOnTask::Completed => "time on task (completed trials)",
            TimeOnTask::Limit => "time on task (not completed = limit)",
        }
    }
}

/// One population × method cell: mean (SD) over operators, 95 % bootstrap interval of the mean.
#[derive(Debug, Clone, Serialize)]
pub struct Measure {
    /// Operators with a value (time over completed trials: those who completed at least one).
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
    /// Trials the simulation could not carry on ([`crate::runtime::TrialFault`]): counted as
    /// not completed, at the time they broke down.
    pub faults: usize,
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
    /// How the time on task counts a trial not completed.
    pub time_on_task: TimeOnTask,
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
    /// The report of a whole plan's rows (plan order), the time on task over completed trials.
    pub fn new(plan: StudyPlan, records: Vec<TrialRecord>) -> StudyReport {
        StudyReport::counting(plan, records, TimeOnTask::Completed)
    }

    /// [`StudyReport::new`], the time on task as `time_on_task` says.
    pub fn counting(
        plan: StudyPlan,
        records: Vec<TrialRecord>,
        time_on_task: TimeOnTask,
    ) -> StudyReport {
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
                    let done = rows.iter().filter(|r| r.completed).count();
                    let times: Vec<f64> = match time_on_task {
                        TimeOnTask::Completed => rows
                            .iter()
                            .filter(|r| r.completed)
                            .map(|r| r.time_on_task_s())
                            .collect(),
                        TimeOnTask::Limit => rows
                            .iter()
                            .map(|r| {
                                if r.completed {
                                    r.time_on_task_s()
                                } else {
                                    plan.time_limit_s
                                }
                            })
                            .collect(),
                    };
                    OperatorScores {
                        completion: 100.0 * done as f64 / n,
                        time: (!times.is_empty())
                            .then(|| times.iter().sum::<f64>() / times.len() as f64),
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
                    faults: rows.iter().filter(|r| r.fault.is_some()).count(),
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
            time_on_task,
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
        let counting = match self.time_on_task {
            TimeOnTask::Completed => String::new(),
            other => format!(" --time-on-task {}", other.name()),
        };
        format!(
            "teleassist study {} --profiles {} --operators {} --seed {} --plant {}{counting}",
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
             the {} plant (src/runtime/run.rs). Mean (SD) are over operators of each operator's own \
             means, as in the paper ({}). **Nothing is fitted to \
             the paper:** every operator parameter comes from the literature or is a stated \
             choice (operators/*.toml).\n\n",
            self.command(),
            p.operators,
            p.populations.join(", "),
            p.scenario,
            p.starts.join(", "),
            p.time_limit_s,
            self.records.len(),
            p.plant,
            self.time_on_task.describe(p.time_limit_s)
        );
        s += &self.table();
        s += "\nPaper: Penco et al. 2024, Table II (4 experts, 4 novices, 3 trials each by each method).\n\n";
        s += "## Statistics\n\n";
        s += "95 % percentile bootstrap intervals of the mean over operators (4000 resamples); p: two-sided paired sign-flip permutation test of DC-AA − DC over operators (exact up to 16 operators, so with 4 operators p ≥ 0.125 whatever the effect).\n\n";
        s += "| population | method | completion [%] (95 % CI) | time on task [s] (95 % CI) | failed attempts (95 % CI) | failures by kind | fell back to DC | robot fell | faults |\n";
        s += "|---|---|---|---|---|---|---|---|---|\n";
        let ci = |m: &Measure, digits: usize| match (m.mean, m.ci95) {
            (Some(mean), Some([lo, hi])) => {
                format!("{mean:.digits$} [{lo:.digits$}, {hi:.digits$}]")
            }
            _ => "–".to_string(),
        };
        for c in &self.cells {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {}/{} | {}/{} | {}/{} |",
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
                c.faults,
                c.trials,
            );
        }
        s += "\nFailures by kind: missed grasp / turned but latched / both / not pushed open. Faults: trials the simulation could not carry on (the plant's state diverged, or the controller failed; the `fault` column of trials.csv), counted as not completed.\n\n";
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
            (self.time_on_task.panel_title(), "s"),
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
    std::fs::create_dir_all(dir).map_err(|source| WriteError {
        path: dir.to_owned(),
        source,
    })?;
    let paths = files.map(|(name, _)| dir.join(name));
    let files: Vec<(&Path, &[u8])> = paths
        .iter()
        .zip(files)
        .map(|(path, (_, contents))| (path.as_path(), contents))
        .collect();
    Ok(write_all_atomically(&files)?)
}
