//! The punch demonstrator fitted to IHMC's real punches: `teleassist fit-punch`.
//!
//! IHMC publishes the ProMPs its `promp` library learned from LeftPunch demonstrations on
//! Nadia (chest and left forearm orientation; the demonstrations themselves are not public).
//! Three numbers of those models set the three free parameters of our demonstrator
//! ([`PunchFit`]), each the statistic it governs most:
//! - the **pace** (every submovement's Fitts time stretched): the models' mean duration;
//! - the **heading spread** (where the robot faces before each punch): the chest's spread at
//!   the start of the punch, before it turns;
//! - the **chest turn gain**: the chest's mean turn over the punch.
//!
//! The fit is a fixed-point iteration, every parameter scaled by its target over its
//! statistic, run on the 27 training punches alone (never on the test punches or Table I),
//! until each statistic is within [`FIT_TOLERANCE`] of its target. The rest of the models'
//! shape (the spread and the turn spread of chest and forearm through the punch, the
//! forearm's mean turn) is not fitted and is reported beside ours as the fit's residuals
//! ([`crate::promp::spread`] computes them the same way for both kinds of model).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::files::{WriteError, write_atomically};
use crate::promp::DataError;
use crate::promp::condition::DEFAULT_VIA_POINT_VARIANCE;
use crate::promp::ihmc::read_ihmc_promp;
use crate::promp::phase::{DEFAULT_OBSERVATION_FRACTION, observation_count};
use crate::promp::spread::{
    OrientationSpread, quaternion_prediction_rms, quaternion_spread,
    rotation_vector_prediction_rms, rotation_vector_spread,
};
use crate::promp::{ProMP, PrompError};
use crate::training::{
    CHEST_PART, FITTED_PUNCH, LEFT_FOREARM_PART, PUNCH_SAMPLE_PERIOD, PunchFit, PunchLibrary,
    PunchSpec, TrainingError, learn_scenario_punches,
};

/// Seconds between the samples of IHMC's models. Their files carry no timestamps; 10 Hz is
/// assumed, as for the ReachHandle demonstrations of `results/promp-real-data.md`.
pub const IHMC_SAMPLE_PERIOD_S: f64 = 0.1;

/// Relative distance of each fitted statistic from its target at which the fit stops.
/// 1 %: the punches are sampled at 10 Hz, so their mean duration moves in steps of about
/// 0.1 s / 27 whenever the pace moves one of them across a sample.
pub const FIT_TOLERANCE: f64 = 0.01;

/// Iterations after which the fit gives up.
pub const FIT_MAX_ITERATIONS: usize = 20;

/// Phases at which the report compares the models.
const REPORT_PHASES: [f64; 11] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

/// Where the fit starts: the free punch (paced 1), a small heading spread (the update is
/// multiplicative, so not 0), the nominal chest turn.
const FIT_START: PunchFit = PunchFit {
    pace: 1.0,
    heading_sd_rad: 0.1,
    chest_turn_gain: 1.0,
};

/// IHMC's LeftPunch models: `chest.json` and `leftForeArm.json` of a directory.
#[derive(Debug, Clone)]
pub struct PunchReference {
    pub dir: PathBuf,
    pub chest: ProMP,
    pub forearm: ProMP,
}

impl PunchReference {
    pub fn read(dir: &Path) -> Result<PunchReference, DataError> {
        Ok(PunchReference {
            dir: dir.to_path_buf(),
            chest: read_ihmc_promp(&dir.join("chest.json"), IHMC_SAMPLE_PERIOD_S)?,
            forearm: read_ihmc_promp(&dir.join("leftForeArm.json"), IHMC_SAMPLE_PERIOD_S)?,
        })
    }

    /// The mean duration of the two models, s.
    pub fn duration_s(&self) -> f64 {
        0.5 * (self.chest.mean_duration() + self.forearm.mean_duration())
    }
}

/// The statistics a fit compares, of one kind of model.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchStatistics {
    /// Mean duration of the punches, s.
    pub duration_s: f64,
    pub chest: OrientationSpread,
    pub forearm: OrientationSpread,
    /// The RMS angle by which Table I's protocol (the first third observed, the paper's
    /// via-point variance) misses a punch with the model's first two moments
    /// ([`quaternion_prediction_rms`]): what the model lets Table I reach, chest and forearm.
    pub chest_prediction_rad: f64,
    pub forearm_prediction_rad: f64,
}

impl PunchStatistics {
    /// (duration, chest spread at the start, chest mean turn at the end): what the fit matches.
    fn fitted(&self) -> [f64; 3] {
        [
            self.duration_s,
            self.chest.spread_rad[0],
            *self.chest.mean_turn_rad.last().unwrap_or(&0.0),
        ]
    }
}

/// One step of the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitStep {
    pub fit: PunchFit,
    pub statistics: PunchStatistics,
}

/// The whole fit.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchFitOutcome {
    pub scenario: PathBuf,
    pub reference_dir: PathBuf,
    pub reference: PunchStatistics,
    pub steps: Vec<FitStep>,
    pub converged: bool,
}

impl PunchFitOutcome {
    /// The last step's parameters.
    pub fn fit(&self) -> PunchFit {
        self.steps.last().map_or(FIT_START, |s| s.fit)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PunchFitError {
    #[error(transparent)]
    Reference(#[from] DataError),
    #[error(transparent)]
    Training(#[from] TrainingError),
    #[error("spread of the {part} model: {source}")]
    Spread {
        part: &'static str,
        #[source]
        source: PrompError,
    },
    #[error("the learned punches have no `{0}` model")]
    MissingPart(&'static str),
    #[error(
        "{whose} {what} is {value}; the fit needs it finite and positive (it scales each \
         parameter by IHMC's statistic over ours)"
    )]
    Degenerate {
        whose: &'static str,
        what: &'static str,
        value: f64,
    },
    #[error(transparent)]
    Write(#[from] WriteError),
}

fn statistics_of_reference(reference: &PunchReference) -> Result<PunchStatistics, PunchFitError> {
    let spread = |part, promp: &ProMP| {
        quaternion_spread(promp, &REPORT_PHASES)
            .map_err(|source| PunchFitError::Spread { part, source })
    };
    let prediction = |part, promp: &ProMP| {
        let observed = observation_count(promp.mean_length(), DEFAULT_OBSERVATION_FRACTION);
        quaternion_prediction_rms(promp, observed, DEFAULT_VIA_POINT_VARIANCE)
            .map_err(|source| PunchFitError::Spread { part, source })
    };
    Ok(PunchStatistics {
        duration_s: reference.duration_s(),
        chest: spread("IHMC chest", &reference.chest)?,
        forearm: spread("IHMC forearm", &reference.forearm)?,
        chest_prediction_rad: prediction("IHMC chest", &reference.chest)?,
        forearm_prediction_rad: prediction("IHMC forearm", &reference.forearm)?,
    })
}

/// The statistics of a library's training punches.
pub fn statistics_of_library(library: &PunchLibrary) -> Result<PunchStatistics, PunchFitError> {
    let part = |name: &'static str| {
        library
            .models
            .parts
            .get(name)
            .ok_or(PunchFitError::MissingPart(name))
    };
    let spread = |name: &'static str| {
        rotation_vector_spread(part(name)?, &REPORT_PHASES)
            .map_err(|source| PunchFitError::Spread { part: name, source })
    };
    let prediction = |name: &'static str| {
        let model = part(name)?;
        let observed = observation_count(model.promp().mean_length(), DEFAULT_OBSERVATION_FRACTION);
        rotation_vector_prediction_rms(model, observed, DEFAULT_VIA_POINT_VARIANCE)
            .map_err(|source| PunchFitError::Spread { part: name, source })
    };
    // From the punches' own lengths: the model's mean length is rounded to a sample.
    let training: Vec<usize> = library.training().map(|d| d.left_palm.len()).collect();
    let duration_s = training
        .iter()
        .map(|&n| n.saturating_sub(1) as f64 * PUNCH_SAMPLE_PERIOD)
        .sum::<f64>()
        / training.len().max(1) as f64;
    Ok(PunchStatistics {
        duration_s,
        chest: spread(CHEST_PART)?,
        forearm: spread(LEFT_FOREARM_PART)?,
        chest_prediction_rad: prediction(CHEST_PART)?,
        forearm_prediction_rad: prediction(LEFT_FOREARM_PART)?,
    })
}

/// Fits the demonstrator of `scenario` (module documentation); `on_step` after each
/// iteration with its index.
pub fn fit_punch_demonstrator(
    scenario: &Path,
    reference_dir: &Path,
    demonstrator: &Path,
    mut on_step: impl FnMut(usize),
) -> Result<PunchFitOutcome, PunchFitError> {
    let reference = statistics_of_reference(&PunchReference::read(reference_dir)?)?;
    let targets = reference.fitted();
    // A reference that cannot be a target (a zero spread, a mean of zero norm) is refused
    // before any punch is recorded.
    degenerate(&targets, "IHMC's")?;
    // The training punches only: the fit never sees a test punch.
    let base = PunchSpec {
        tests: 0,
        ..PunchSpec::default()
    };
    let mut fit = FIT_START;
    let mut steps = Vec::new();
    let mut converged = false;
    for iteration in 0..FIT_MAX_ITERATIONS {
        let library = learn_scenario_punches(scenario, demonstrator, &base.with_fit(&fit))?;
        let statistics = statistics_of_library(&library)?;
        let got = statistics.fitted();
        steps.push(FitStep { fit, statistics });
        on_step(iteration);
        if got
            .iter()
            .zip(&targets)
            .all(|(g, t)| (g / t - 1.0).abs() < FIT_TOLERANCE)
        {
            converged = true;
            break;
        }
        degenerate(&got, "our")?;
        fit = PunchFit {
            pace: fit.pace * targets[0] / got[0],
            heading_sd_rad: fit.heading_sd_rad * targets[1] / got[1],
            chest_turn_gain: fit.chest_turn_gain * targets[2] / got[2],
        };
    }
    Ok(PunchFitOutcome {
        scenario: scenario.to_path_buf(),
        reference_dir: reference_dir.to_path_buf(),
        reference,
        steps,
        converged,
    })
}

/// An error unless every fitted statistic (`whose`: IHMC's or ours) is finite and positive.
fn degenerate(statistics: &[f64; 3], whose: &'static str) -> Result<(), PunchFitError> {
    let names = ["duration", "chest spread at the start", "chest mean turn"];
    match statistics
        .iter()
        .zip(names)
        .find(|(value, _)| !(value.is_finite() && **value > 0.0))
    {
        Some((&value, what)) => Err(PunchFitError::Degenerate { whose, what, value }),
        None => Ok(()),
    }
}

/// `fit.md` (deterministic).
pub fn render_fit(outcome: &PunchFitOutcome) -> String {
    let fit = outcome.fit();
    let file = |p: &Path| {
        p.file_name()
            .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
    };
    let mut s = format!(
        "# The punch demonstrator fitted to IHMC's punches\n\n\
         Generated by `teleassist fit-punch {} --reference …/{}` on the 27 training punches \
         (no test punch). IHMC's LeftPunch models (`chest.json`, `leftForeArm.json`: ProMPs over \
         quaternions learned by IHMC's `promp` library from punches teleoperated on Nadia) are the \
         reference; their samples are assumed {IHMC_SAMPLE_PERIOD_S} s apart (the files have no \
         timestamps). Angles in rad: *spread* is the RMS angle of a draw from the mean at that \
         phase, *turn spread* that of the rotation since phase 0, *mean turn* the angle of the mean \
         from its start (first order about the mean, `src/promp/spread.rs`).\n\n\
         ## The fit\n\n\
         Three parameters, each scaled by its target over its statistic until all three are within \
         {:.1} % ({}).\n\n\
         | iteration | pace | heading SD (rad) | chest turn gain | duration (s) | chest spread at 0 | chest mean turn at 1 |\n\
         |---:|---:|---:|---:|---:|---:|---:|\n",
        outcome.scenario.display(),
        file(&outcome.reference_dir),
        100.0 * FIT_TOLERANCE,
        if outcome.converged {
            "converged"
        } else {
            "**not converged**"
        },
    );
    for (i, step) in outcome.steps.iter().enumerate() {
        let [d, spread, turn] = step.statistics.fitted();
        let _ = writeln!(
            s,
            "| {i} | {:.3} | {:.3} | {:.3} | {d:.2} | {spread:.3} | {turn:.3} |",
            step.fit.pace, step.fit.heading_sd_rad, step.fit.chest_turn_gain
        );
    }
    let [d, spread, turn] = outcome.reference.fitted();
    let _ = write!(
        s,
        "| **IHMC** | | | | {d:.2} | {spread:.3} | {turn:.3} |\n\n\
         Fitted: pace {:.3}, heading SD {:.3} rad, chest turn gain {:.3}; `FITTED_PUNCH` in \
         `src/training/punch.rs` {} these.\n\n\
         ## Residuals: what the three numbers do not set\n\n",
        fit.pace,
        fit.heading_sd_rad,
        fit.chest_turn_gain,
        if rounded(&fit) == rounded(&FITTED_PUNCH) {
            "holds"
        } else {
            "**does not hold**"
        }
    );
    let ours = outcome.steps.last().map(|step| &step.statistics);
    for (name, theirs, mine) in [
        ("chest", &outcome.reference.chest, ours.map(|o| &o.chest)),
        (
            "left forearm",
            &outcome.reference.forearm,
            ours.map(|o| &o.forearm),
        ),
    ] {
        let Some(mine) = mine else { continue };
        let _ = write!(
            s,
            "### {name}\n\n\
             | phase | IHMC spread | ours | IHMC turn spread | ours | IHMC mean turn | ours |\n\
             |---:|---:|---:|---:|---:|---:|---:|\n"
        );
        for (k, z) in theirs.phases.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {z:.1} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                theirs.spread_rad[k],
                mine.spread_rad[k],
                theirs.turn_spread_rad[k],
                mine.turn_spread_rad[k],
                theirs.mean_turn_rad[k],
                mine.mean_turn_rad[k],
            );
        }
        let rms = |a: &[f64], b: &[f64]| {
            (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
        };
        let _ = write!(
            s,
            "| **RMS residual** | {:.3} | | {:.3} | | {:.3} | |\n\n",
            rms(&theirs.spread_rad, &mine.spread_rad),
            rms(&theirs.turn_spread_rad, &mine.turn_spread_rad),
            rms(&theirs.mean_turn_rad, &mine.mean_turn_rad),
        );
    }
    if let Some(ours) = ours {
        let r = &outcome.reference;
        let _ = write!(
            s,
            "## What Table I can reach\n\n\
             The RMS angle by which Table I's protocol (each part conditioned on its first \
             third, via-point variance {DEFAULT_VIA_POINT_VARIANCE:e}, own timing) misses a \
             punch whose distribution has the model's mean and covariance: the posterior's \
             spread over all samples. The conditioning is linear in the observations, so this \
             holds for any such distribution, Gaussian or not, if the learned covariance is the \
             punches' own (with 27 punches and 60–80 weights per part it has rank 26 at most, \
             so a new punch may lie partly outside it and be missed by more).\n\n\
             | part | IHMC | ours | paper's Table I |\n\
             |---|---:|---:|---:|\n\
             | chest | {:.3} | {:.3} | 0.04 (0.01) |\n\
             | left forearm | {:.3} | {:.3} | 0.05 (0.02) |\n",
            r.chest_prediction_rad,
            ours.chest_prediction_rad,
            r.forearm_prediction_rad,
            ours.forearm_prediction_rad,
        );
    }
    s
}

/// The fit as `fit.md` prints it (3 decimals), to compare with [`FITTED_PUNCH`].
fn rounded(fit: &PunchFit) -> [String; 3] {
    [fit.pace, fit.heading_sd_rad, fit.chest_turn_gain].map(|x| format!("{x:.3}"))
}

/// Runs the fit and writes `out_dir/fit.md`; returns the outcome and the file.
pub fn run_fit_punch(
    scenario: &Path,
    reference_dir: &Path,
    demonstrator: &Path,
    out_dir: &Path,
    on_step: impl FnMut(usize),
) -> Result<(PunchFitOutcome, PathBuf), PunchFitError> {
    let outcome = fit_punch_demonstrator(scenario, reference_dir, demonstrator, on_step)?;
    std::fs::create_dir_all(out_dir).map_err(|source| WriteError {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let file = out_dir.join("fit.md");
    write_atomically(&file, render_fit(&outcome).as_bytes())?;
    Ok((outcome, file))
}
