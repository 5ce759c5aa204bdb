//! The punch RMS study (paper §IV-B, Table I and Fig. 6): `teleassist punch SCENARIO`.
//!
//! One ProMP per body part (left hand pose, left forearm and chest orientations) learned over
//! all 27 training punches, each part at the basis count and `κ` leave-one-out over those
//! punches chooses ([`super::punch_choice`]); each of the 10 test punches is observed over its
//! first third ([`crate::promp::phase::DEFAULT_OBSERVATION_FRACTION`] of its own samples) and
//! every part is conditioned on its own observed prefix (the paper's demonstrator wore trackers
//! on the forearm and chest, so they are observed too). No goal is conditioned on: the paper's
//! punch has no affordance template and the table measures adaptation to the user's motion
//! alone.
//!
//! Timing, three ways, all measured at the test's own samples:
//! - **estimated speed** (the table's main column, what an online system can do): the pace
//!   `s` that explains the hand's prefix best ([`estimate_speed`]); observation `j` at phase
//!   `s · j Δt / D` (`D` the model's mean duration), the prediction compared at `s · t / D`
//!   (clamped to 1: a test longer than predicted is compared with the predicted end);
//! - **own timing** (an oracle): the test's own phases `j / (T − 1)`, its duration known;
//! - **prior**: the learned mean at the test's own phases, nothing observed.
//!
//! RMS per test over all its samples (position in cm, orientation as the geodesic angle in
//! rad, [`trajectory_error`]); the table gives mean (SD) over the tests, the SD with `n − 1`.
//!
//! The models and demonstrations come from `MODELS/<scenario stem>/` when `train-tasks` cached
//! them there; otherwise they are trained (and cached) first, as `train-tasks` does.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

use super::punch_choice::{PunchChoice, choose_default, render_choice};
use super::punch_data::{
    PARTS, PunchData, PunchRecord, PunchStudyError, PunchStudyOptions, condition_on_prefix,
    learn_part, load_or_train_punches, observed_prefix, observed_samples, paced_phases, part_of,
    part_rows, prefix_speed,
};
use super::statistics::mean_sd;
use crate::files::{WriteError, write_atomically};
use crate::plot::{Band, Figure, Line, Panel, Rgb, palette};
use crate::promp::evaluation::{TrajectoryError, trajectory_error};
use crate::promp::model::linspace_phases;
use crate::promp::phase::ObservedPrefix;
use crate::promp::recognize::{Decision, RecognitionOptions, recognize_each_at_speeds};
use crate::promp::speed::estimate_speed;
use crate::promp::{BodyPartSet, PoseProMP, ProMP, PrompError};
use crate::training::{
    CHEST_PART, LEFT_FOREARM_PART, LEFT_HAND_PART, PUNCH_SAMPLE_PERIOD, PunchTechnique,
};

/// The paper's Table I: (row, mean, SD), units as in the row name.
pub const PAPER_TABLE_I: [(&str, f64, f64); 4] = [
    ("left hand position [cm]", 2.35, 0.87),
    ("left hand orientation [rad]", 0.03, 0.01),
    ("left forearm orientation [rad]", 0.05, 0.02),
    ("chest orientation [rad]", 0.04, 0.01),
];

/// One part of one test.
#[derive(Debug, Clone, PartialEq)]
pub struct PartResult {
    pub prior: TrajectoryError,
    pub estimated_speed: TrajectoryError,
    pub own_timing: TrajectoryError,
    /// The model conditioned at the estimated speed (Fig. 6).
    pub conditioned: PoseProMP,
}

/// One test punch.
#[derive(Debug, Clone, PartialEq)]
pub struct TestResult {
    pub technique: PunchTechnique,
    pub index: usize,
    pub samples: usize,
    pub observed: usize,
    /// Pace estimated from the hand's prefix (1 = the demonstrations' mean).
    pub speed: f64,
    /// The model's mean duration over the test's (the pace an oracle would use).
    pub true_speed: f64,
    /// By part name.
    pub parts: BTreeMap<String, PartResult>,
    /// The technique recognized from the hand's prefix among per-technique models.
    pub recognized: PunchTechnique,
    /// By part name: the recognized technique's models conditioned at their estimated
    /// speed.
    pub mixture: BTreeMap<String, TrajectoryError>,
}

impl TestResult {
    pub fn name(&self) -> String {
        format!("{}-{}", self.technique.name(), self.index)
    }
}

/// Runs the study on every test punch (module documentation).
pub fn run_punch_study(
    data: &PunchData,
    options: &PunchStudyOptions,
) -> Result<Vec<TestResult>, PunchStudyError> {
    let per_technique = technique_models(data)?;
    let mut results = Vec::new();
    for test in data.tests() {
        let name = format!("{}-{}", test.technique.name(), test.index);
        let promp_error = |source| PunchStudyError::Promp {
            test: name.clone(),
            source,
        };
        let samples = test.samples();
        if samples < 3 {
            return Err(promp_error(PrompError::InvalidArgument {
                what: "test punch".into(),
                reason: format!("{samples} samples; at least 3 are needed"),
            }));
        }
        let observed = observed_samples(samples, options.observation_fraction);
        let hand_rows = part_rows(test, LEFT_HAND_PART)?;
        let hand = data.model(LEFT_HAND_PART)?;
        let speed =
            prefix_speed(hand, hand_rows, observed, &options.speed_search).map_err(promp_error)?;
        let single = condition_test(&data.models, test, observed, speed, options)?;
        // The mixture: the technique whose hand model explains the prefix best (each at the
        // pace it estimates), then its own models conditioned as the single one is.
        let mut candidates = Vec::with_capacity(per_technique.len());
        for (technique, set) in &per_technique {
            let hand = part_of(set, LEFT_HAND_PART)?;
            let prefix = observed_prefix(hand, hand_rows, observed).map_err(promp_error)?;
            let speed = estimate_speed(hand.promp(), &prefix, &options.speed_search)
                .map_err(promp_error)?
                .speed;
            candidates.push((*technique, set, hand.promp(), prefix, speed));
        }
        let timed: Vec<(&ProMP, &ObservedPrefix, f64)> = candidates
            .iter()
            .map(|(_, _, promp, prefix, speed)| (*promp, prefix, *speed))
            .collect();
        let recognition = recognize_each_at_speeds(&timed, &RecognitionOptions::default())
            .map_err(promp_error)?;
        let best = match recognition.decision {
            Decision::Task(k) | Decision::Ambiguous { best: k, .. } => k,
        };
        let (recognized, set, _, _, speed_of_best) = &candidates[best];
        let mixture = condition_test(set, test, observed, *speed_of_best, options)?;
        let period = hand.promp().sample_period();
        results.push(TestResult {
            technique: test.technique,
            index: test.index,
            samples,
            observed,
            speed,
            true_speed: hand.promp().mean_duration() / ((samples - 1) as f64 * period),
            recognized: *recognized,
            mixture: mixture
                .into_iter()
                .map(|(part, r)| (part, r.estimated_speed))
                .collect(),
            parts: single,
        });
    }
    Ok(results)
}

/// Every part of `set` conditioned on the first `observed` samples of `test` at `speed` (the
/// pace `set`'s hand model estimates from the prefix) and at the test's own timing; scored
/// against the whole test, by part name.
fn condition_test(
    set: &BodyPartSet,
    test: &PunchRecord,
    observed: usize,
    speed: f64,
    options: &PunchStudyOptions,
) -> Result<BTreeMap<String, PartResult>, PunchStudyError> {
    let promp_error = |source| PunchStudyError::Promp {
        test: format!("{}-{}", test.technique.name(), test.index),
        source,
    };
    let samples = test.samples();
    let hand = part_of(set, LEFT_HAND_PART)?;
    let timed = paced_phases(hand, samples, speed);
    let own = linspace_phases(samples);
    let mut parts = BTreeMap::new();
    for part in PARTS {
        let model = part_of(set, part)?;
        let rows = part_rows(test, part)?;
        let run = || -> Result<PartResult, PrompError> {
            let conditioned =
                condition_on_prefix(model, rows, &timed[..observed], options.via_variance)?;
            let oracle = condition_on_prefix(model, rows, &own[..observed], options.via_variance)?;
            Ok(PartResult {
                prior: trajectory_error(model, rows, &own)?,
                estimated_speed: trajectory_error(&conditioned, rows, &timed)?,
                own_timing: trajectory_error(&oracle, rows, &own)?,
                conditioned,
            })
        };
        parts.insert(part.to_string(), run().map_err(promp_error)?);
    }
    Ok(parts)
}

/// One set of part models per technique, each learned from that technique's training
/// punches as the single set is from all of them (with its settings).
fn technique_models(
    data: &PunchData,
) -> Result<BTreeMap<PunchTechnique, BodyPartSet>, PunchStudyError> {
    let mut sets = BTreeMap::new();
    for technique in PunchTechnique::ALL {
        let mut set = BodyPartSet::default();
        for (part, setting) in PARTS.iter().zip(data.settings) {
            let layout = data.model(part)?.layout();
            let rows: Vec<DMatrix<f64>> = data
                .training()
                .filter(|r| r.technique == technique)
                .map(|r| part_rows(r, part).cloned())
                .collect::<Result<_, _>>()?;
            let model =
                learn_part(layout, &rows, setting).map_err(|source| PunchStudyError::Promp {
                    test: format!("the {} models", technique.name()),
                    source,
                })?;
            set.parts.insert(part.to_string(), model);
        }
        sets.insert(technique, set);
    }
    Ok(sets)
}

/// The four rows of Table I for a choice of error: (paper row, per-test values in its unit).
pub(crate) fn table_rows(
    results: &[TestResult],
    pick: fn(&PartResult) -> TrajectoryError,
) -> [(usize, Vec<f64>); 4] {
    table_rows_of(results, |r, part| pick(&r.parts[part]))
}

/// [`table_rows`] of any per-test, per-part error.
fn table_rows_of(
    results: &[TestResult],
    pick: impl Fn(&TestResult, &str) -> TrajectoryError,
) -> [(usize, Vec<f64>); 4] {
    let of = |part: &str, f: fn(TrajectoryError) -> f64| -> Vec<f64> {
        results.iter().map(|r| f(pick(r, part))).collect()
    };
    [
        (0, of(LEFT_HAND_PART, |e| 100.0 * e.position_rms)),
        (1, of(LEFT_HAND_PART, |e| e.orientation_rms)),
        (2, of(LEFT_FOREARM_PART, |e| e.orientation_rms)),
        (3, of(CHEST_PART, |e| e.orientation_rms)),
    ]
}

/// `table.md`: Table I, ours beside the paper's (fixed formatting, deterministic).
/// `ihmc`: the same tests with IHMC's settings for every part (its estimated-speed column).
pub fn render_table(
    results: &[TestResult],
    ihmc: &[TestResult],
    in_sample: &[TestResult],
    choice: &PunchChoice,
    scenario: &str,
    cached: bool,
) -> String {
    let mut s = format!(
        "# Punch RMS study (paper Table I)\n\n\
         Generated by `teleassist punch {scenario}` from {}. One ProMP per body part over the \
         27 training punches (9 jabs, 9 hooks, 9 uppercuts, target frame); each of the {} test \
         punches conditioned on its first third (every part on its own observed samples, no \
         goal). RMS per test over all its samples, then mean (SD) over the tests. Orientation \
         errors are geodesic angles. Each part's basis count and κ chosen by leave-one-out over \
         the training punches alone (below).\n\n",
        if cached {
            "the punches cached by `train-tasks`"
        } else {
            "punches recorded by this run"
        },
        results.len()
    );
    s.push_str(
        "| | ours: estimated speed | paper | ours: own timing (oracle) | ours: prior (no observation) | ours: technique recognized first | ours: IHMC's settings, estimated speed | ours: IHMC's settings, the training punches as tests (in-sample) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let with_ihmc = table_rows(ihmc, |p| p.estimated_speed);
    let in_sample_rows = table_rows(in_sample, |p| p.estimated_speed);
    let mixture = table_rows_of(results, |r, part| r.mixture[part]);
    let est = table_rows(results, |p| p.estimated_speed);
    let own = table_rows(results, |p| p.own_timing);
    let prior = table_rows(results, |p| p.prior);
    for k in 0..4 {
        let (name, pm, psd) = PAPER_TABLE_I[k];
        let cell = |v: &[f64]| {
            let (m, sd) = mean_sd(v);
            if k == 0 {
                format!("{m:.2} ({sd:.2})")
            } else {
                format!("{m:.3} ({sd:.3})")
            }
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {pm:.2} ({psd:.2}) | {} | {} | {} | {} | {} |",
            cell(&est[k].1),
            cell(&own[k].1),
            cell(&prior[k].1),
            cell(&mixture[k].1),
            cell(&with_ihmc[k].1),
            cell(&in_sample_rows[k].1)
        );
    }
    let recognized = results
        .iter()
        .filter(|r| r.recognized == r.technique)
        .count();
    let _ = write!(
        s,
        "\n*Estimated speed*: observations at phase s·t/D, s the pace that explains the hand's \
         prefix best (maximum likelihood), D the model's mean duration; the prediction compared \
         at the same phases (what the assistance can do online). *Own timing*: the test's own \
         phases j/(T−1), its duration known. *Prior*: the learned mean at the test's own \
         phases. *Technique recognized first* (not the paper's protocol, which has one ProMP \
         over all techniques): one set of models per technique, learned from its 9 training \
         punches with the settings chosen below (on all 27); the set whose hand model gives the \
         prefix the highest likelihood (each at the pace it estimates) is conditioned as above, at its estimated speed. *IHMC's settings*: \
         every part with IHMC's 20 basis functions and the learned Σ_w as it is (κ = 0), the \
         models `train-tasks` caches. *In-sample*: the same models conditioned, at their \
         estimated speed, on each of the {} training punches they were learned from, in place of \
         the test punches; the paper does not say whether its 10 tests were among its 27 \
         demonstrations, and this column is what Table I would read if they were. Per-test \
         values: `tests.csv`.\n",
        in_sample.len()
    );
    let worse = results
        .iter()
        .filter(|r| {
            r.parts.iter().any(|(part, p)| {
                p.estimated_speed.orientation_rms > p.prior.orientation_rms
                    || (part == LEFT_HAND_PART
                        && p.estimated_speed.position_rms > p.prior.position_rms)
            })
        })
        .count();
    let _ = writeln!(
        s,
        "\nTests where conditioning (estimated speed) is worse than the prior in some row: \
         {worse} of {n}. The technique was recognized for {recognized} of the {n} tests.",
        n = results.len()
    );
    s.push_str(
        "\n## The models' settings, chosen on the training punches\n\n\
         Each training punch held out in turn (27 folds), the part learned on the other 26 \
         with each of 42 settings (basis functions 5, 7, 10, 15, 20, 25 × κ 0, 1e-6 … 1e-1, the \
         real-data evaluation's grid), its first third observed at the pace the hand's prefix \
         gives and the whole punch scored (position RMS / 3 cm + orientation RMS / 0.06 rad, \
         mean over the folds); the hand chosen first, its chosen model's pace then timing the \
         forearm and chest. No test punch enters the choice.\n\n",
    );
    s.push_str(&render_choice(choice));
    s
}

/// `tests.csv`: one row per test and part (Rust's shortest round-trip floats).
/// `ihmc`: the same tests with IHMC's settings (their estimated-speed errors).
pub fn tests_csv(results: &[TestResult], ihmc: &[TestResult]) -> String {
    let mut s = String::from(
        "test,technique,samples,observed,speed,true_speed,part,prior_position_cm,\
         prior_orientation_rad,estimated_position_cm,estimated_orientation_rad,\
         own_timing_position_cm,own_timing_orientation_rad,recognized,mixture_position_cm,\
         mixture_orientation_rad,ihmc_settings_position_cm,ihmc_settings_orientation_rad\n",
    );
    for (r, i) in results.iter().zip(ihmc) {
        for part in PARTS {
            let p = &r.parts[part];
            let m = r.mixture[part];
            let q = i.parts[part].estimated_speed;
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{part},{},{},{},{},{},{},{},{},{},{},{}",
                r.name(),
                r.technique.name(),
                r.samples,
                r.observed,
                r.speed,
                r.true_speed,
                100.0 * p.prior.position_rms,
                p.prior.orientation_rms,
                100.0 * p.estimated_speed.position_rms,
                p.estimated_speed.orientation_rms,
                100.0 * p.own_timing.position_rms,
                p.own_timing.orientation_rms,
                r.recognized.name(),
                100.0 * m.position_rms,
                m.orientation_rms,
                100.0 * q.position_rms,
                q.orientation_rms,
            );
        }
    }
    s
}

/// Colour of a technique's demonstrations.
fn technique_color(t: PunchTechnique) -> Rgb {
    match t {
        PunchTechnique::Jab => palette::BLUE,
        PunchTechnique::Hook => palette::VERMILION,
        PunchTechnique::Uppercut => palette::GREEN,
    }
}

/// Colour of the learned ProMP (light thick line and band) and of the updated one.
pub const LEARNED: Rgb = palette::SKY;
pub const UPDATED: Rgb = palette::BLACK;

/// A plotted coordinate: a part and a learned-space column, with its axis label.
#[derive(Debug, Clone)]
pub struct Coordinate {
    pub part: String,
    pub column: usize,
    pub label: String,
}

/// The band (mean ± 2σ) and mean of `model`'s learned column over time at `speed`.
pub fn learned_band(
    model: &PoseProMP,
    column: usize,
    speed: f64,
    color: Rgb,
    alpha: f64,
) -> (Band, Line) {
    let promp = model.promp();
    let phases = linspace_phases(promp.mean_length().max(2) * 2);
    let duration = promp.mean_duration() / speed;
    let mean = promp.mean_trajectory(&phases);
    let std = promp.std_trajectory(&phases);
    let x: Vec<f64> = phases.iter().map(|z| z * duration).collect();
    let band = Band {
        x: x.clone(),
        lower: (0..phases.len())
            .map(|t| mean[(t, column)] - 2.0 * std[(t, column)])
            .collect(),
        upper: (0..phases.len())
            .map(|t| mean[(t, column)] + 2.0 * std[(t, column)])
            .collect(),
        color,
        alpha,
    };
    let line = Line {
        points: x
            .iter()
            .enumerate()
            .map(|(t, &x)| (x, mean[(t, column)]))
            .collect(),
        color,
        alpha: 1.0,
        width: 3,
    };
    (band, line)
}

/// A recorded trajectory's learned column over time (one row per `period`).
pub fn trajectory_line(
    model: &PoseProMP,
    rows: &DMatrix<f64>,
    column: usize,
    period: f64,
    style: (Rgb, f64, u32),
) -> Result<Line, PrompError> {
    let learned = model.to_learned_rows(rows)?;
    Ok(Line {
        points: (0..learned.nrows())
            .map(|t| (t as f64 * period, learned[(t, column)]))
            .collect(),
        color: style.0,
        alpha: style.1,
        width: style.2,
    })
}

/// The coordinates Fig. 6 shows: the hand's x, y, z, then for each orientation (hand, forearm,
/// chest) the rotation-vector component (about the part's mean orientation) that varies most
/// over the demonstrations (largest mean σ of the learned model): the one that tells the
/// techniques apart.
pub fn fig6_coordinates(models: &BodyPartSet) -> Vec<Coordinate> {
    let mut out: Vec<Coordinate> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(c, axis)| Coordinate {
            part: LEFT_HAND_PART.to_string(),
            column: c,
            label: format!("left hand {axis} [m]"),
        })
        .collect();
    for part in PARTS {
        let Some(model) = models.parts.get(part) else {
            continue;
        };
        let offset = model.layout().quaternion_offset().unwrap_or(0);
        let std = model.std_learned(&linspace_phases(50));
        let spread = |c: usize| std.column(c).sum();
        let best = (offset..offset + 3)
            .max_by(|&a, &b| spread(a).total_cmp(&spread(b)))
            .unwrap_or(offset);
        out.push(Coordinate {
            part: part.to_string(),
            column: best,
            label: format!(
                "{} r{} [rad]",
                part.replace('_', " "),
                ["x", "y", "z"][best - offset]
            ),
        });
    }
    out
}

/// Fig. 6 (module documentation): the learned ProMPs with the training punches, then the first
/// test jab, hook and uppercut with their observed third, a gray bar, and the updated ProMPs.
pub fn fig6(data: &PunchData, results: &[TestResult]) -> Result<Figure, PunchStudyError> {
    let shown: Vec<(&PunchRecord, &TestResult)> = PunchTechnique::ALL
        .iter()
        .filter_map(|&t| {
            data.tests()
                .zip(results)
                .find(|(record, _)| record.technique == t)
        })
        .collect();
    if shown.len() < PunchTechnique::ALL.len() {
        return Err(PunchStudyError::TooFewTests(results.len()));
    }
    let coordinates = fig6_coordinates(&data.models);
    let period = PUNCH_SAMPLE_PERIOD;
    let mut panels = Vec::new();
    for c in &coordinates {
        let model = data.model(&c.part)?;
        let fail = |source| PunchStudyError::Promp {
            test: "figure".into(),
            source,
        };
        let (band, mean) = learned_band(model, c.column, 1.0, LEARNED, 0.35);
        let mut lines = Vec::new();
        for record in data.training() {
            let style = (technique_color(record.technique), 0.8, 1);
            lines.push(
                trajectory_line(model, &record.parts[&c.part], c.column, period, style)
                    .map_err(fail)?,
            );
        }
        lines.push(mean.clone());
        panels.push(Panel {
            title: format!("learned: {}", c.label),
            x_label: "time [s]".into(),
            y_label: c.label.clone(),
            bands: vec![band.clone()],
            lines,
            ..Panel::default()
        });
        for (record, result) in &shown {
            let rows = &record.parts[&c.part];
            let observed = result.observed;
            let test = trajectory_line(model, rows, c.column, period, (palette::GRAY, 0.6, 1))
                .map_err(fail)?;
            let observed_part = Line {
                points: test.points[..observed].to_vec(),
                color: palette::ORANGE,
                alpha: 1.0,
                width: 2,
            };
            let updated = &result.parts[&c.part].conditioned;
            let (updated_band, updated_mean) =
                learned_band(updated, c.column, result.speed, UPDATED, 0.15);
            panels.push(Panel {
                title: format!("test {}: {}", result.name(), c.label),
                x_label: "time [s]".into(),
                y_label: c.label.clone(),
                bands: vec![band.clone(), updated_band],
                lines: vec![mean.clone(), test, updated_mean, observed_part],
                bars: vec![(observed - 1) as f64 * period],
                ..Panel::default()
            });
        }
    }
    Ok(Figure {
        title: "Fig. 6: punch ProMPs (target frame; orientations as rotation vectors about each \
                part's mean) learned, then updated after the first third of a test"
            .into(),
        legend: vec![
            ("learned ProMP (mean, ±2σ)".into(), LEARNED),
            ("jab demos".into(), technique_color(PunchTechnique::Jab)),
            ("hook demos".into(), technique_color(PunchTechnique::Hook)),
            (
                "uppercut demos".into(),
                technique_color(PunchTechnique::Uppercut),
            ),
            ("test punch".into(), palette::GRAY),
            ("observed third".into(), palette::ORANGE),
            ("updated ProMP (estimated speed)".into(), UPDATED),
        ],
        rows: coordinates.len(),
        cols: 1 + shown.len(),
        panels,
        panel_size: (420, 230),
    })
}

/// What [`run_punch`] did.
#[derive(Debug, Clone)]
pub struct PunchOutcome {
    pub results: Vec<TestResult>,
    pub table: String,
    pub files: Vec<PathBuf>,
    pub cached: bool,
}

/// `teleassist punch`: the study, `table.md`, `tests.csv` and Fig. 6 in `out_dir`.
pub fn run_punch(
    scenario: &Path,
    models_root: &Path,
    out_dir: &Path,
) -> Result<PunchOutcome, PunchStudyError> {
    let cached = load_or_train_punches(scenario, models_root)?;
    let options = PunchStudyOptions::default();
    let choice = choose_default(&cached, &options)?;
    let data = cached.with_settings(choice.settings())?;
    let results = run_punch_study(&data, &options)?;
    let ihmc = run_punch_study(&cached, &options)?;
    let in_sample = run_punch_study(&cached.training_as_tests(), &options)?;
    let table = render_table(
        &results,
        &ihmc,
        &in_sample,
        &choice,
        &scenario.display().to_string(),
        data.cached_from.is_some(),
    );
    let csv = tests_csv(&results, &ihmc);
    let figure = fig6(&data, &results)?;
    // Rendered before anything is written, so a missing font writes nothing.
    let png = figure.png()?;
    let svg = figure.svg()?;
    std::fs::create_dir_all(out_dir).map_err(|source| WriteError {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let files = vec![
        out_dir.join("table.md"),
        out_dir.join("tests.csv"),
        out_dir.join("fig6-punch.png"),
        out_dir.join("fig6-punch.svg"),
    ];
    write_atomically(&files[0], table.as_bytes())?;
    write_atomically(&files[1], csv.as_bytes())?;
    write_atomically(&files[2], &png)?;
    write_atomically(&files[3], svg.as_bytes())?;
    Ok(PunchOutcome {
        results,
        table,
        files,
        cached: data.cached_from.is_some(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_the_papers_values() {
        let choice = PunchChoice { parts: Vec::new() };
        let table = render_table(&[], &[], &[], &choice, "x.toml", true);
        for (name, m, sd) in PAPER_TABLE_I {
            assert!(
                table.contains(&format!("| {name} |"))
                    && table.contains(&format!("{m:.2} ({sd:.2})")),
                "{name}"
            );
        }
    }
}
