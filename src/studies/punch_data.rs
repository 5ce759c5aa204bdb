//! The punch study's inputs and the pieces every punch evaluation shares: the recorded punches
//! as rows per body part ([`PunchRecord`]), their models and the settings they were learned
//! with ([`PunchData`], read from the `train-tasks` cache or trained), how a part's model is
//! learned at a basis count and `κ` ([`learn_part`]), and how a model is conditioned on a
//! punch's prefix at a pace ([`condition_on_prefix`], [`prefix_speed`]). Table I
//! ([`super::punch`]), the choice of settings ([`super::punch_choice`]) and Fig. 5 build on
//! them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

use crate::assist::predict::pose_rows;
use crate::files::{LabelledCsvError, WriteError, read_labelled_csv};
use crate::plot::PlotError;
use crate::promp::basis::Basis;
use crate::promp::condition::{DEFAULT_VIA_POINT_VARIANCE, ViaPoint};
use crate::promp::evaluation::Candidate;
use crate::promp::io::load_body_part_set;
use crate::promp::model::LearnOptions;
use crate::promp::phase::{
    DEFAULT_OBSERVATION_FRACTION, ObservedPrefix, observation_count, phases_at_times,
};
use crate::promp::speed::{SpeedSearch, estimate_speed};
use crate::promp::{BodyPartSet, DataError, PoseProMP, PrompError, ValueLayout};
use crate::training::{
    CHEST_PART, LEFT_FOREARM_PART, LEFT_HAND_PART, PUNCH_CSV_HEADER, PunchLibrary, PunchSplit,
    PunchTechnique, TrainOptions, TrainingError, cache_dir, orientation_rows, punch_learn_options,
    train_tasks,
};

/// The parts in table order.
pub const PARTS: [&str; 3] = [LEFT_HAND_PART, LEFT_FOREARM_PART, CHEST_PART];

/// One recorded punch as rows in each part's layout (hand `T × 7`, forearm and chest `T × 4`),
/// target frame, one row per [`crate::training::PUNCH_SAMPLE_PERIOD`] from motion start.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchRecord {
    pub technique: PunchTechnique,
    pub split: PunchSplit,
    pub index: usize,
    /// Rows by part name ([`PARTS`]).
    pub parts: BTreeMap<String, DMatrix<f64>>,
}

impl PunchRecord {
    pub fn samples(&self) -> usize {
        self.parts.values().next().map_or(0, |m| m.nrows())
    }
}

/// The punch models and the punches they were learned from and are tested on.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchData {
    pub models: BodyPartSet,
    pub records: Vec<PunchRecord>,
    /// Read from these cached files; `None`: trained by this run (and cached).
    pub cached_from: Option<[PathBuf; 2]>,
    /// The basis count and `κ` each part's model was learned with ([`PARTS`] order).
    pub settings: PartSettings,
}

impl PunchData {
    /// From a freshly learned library.
    pub fn from_library(library: &PunchLibrary) -> PunchData {
        let records = library
            .demonstrations
            .iter()
            .map(|d| PunchRecord {
                technique: d.technique,
                split: d.split,
                index: d.index,
                parts: BTreeMap::from([
                    (
                        LEFT_HAND_PART.to_string(),
                        pose_rows(d.left_palm.iter().copied()),
                    ),
                    (
                        LEFT_FOREARM_PART.to_string(),
                        orientation_rows(&d.left_forearm),
                    ),
                    (CHEST_PART.to_string(), orientation_rows(&d.chest)),
                ]),
            })
            .collect();
        PunchData {
            models: library.models.clone(),
            records,
            cached_from: None,
            settings: IHMC_SETTINGS,
        }
    }

    /// The same punches with every part's model learned anew from the training punches with
    /// `settings` ([`learn_part`]).
    pub fn with_settings(&self, settings: PartSettings) -> Result<PunchData, PunchStudyError> {
        let mut models = BodyPartSet::default();
        for (part, setting) in PARTS.iter().zip(settings) {
            let rows: Vec<DMatrix<f64>> = self
                .training()
                .map(|r| part_rows(r, part).cloned())
                .collect::<Result<_, _>>()?;
            let model =
                learn_part(self.model(part)?.layout(), &rows, setting).map_err(|source| {
                    PunchStudyError::Promp {
                        test: format!("the {part} model"),
                        source,
                    }
                })?;
            models.parts.insert(part.to_string(), model);
        }
        Ok(PunchData {
            models,
            settings,
            ..self.clone()
        })
    }

    /// Only the training punches, each also as a test punch: the study's in-sample reading
    /// (the models are conditioned on punches they were learned from).
    pub fn training_as_tests(&self) -> PunchData {
        let training: Vec<PunchRecord> = self.training().cloned().collect();
        let tests = training.iter().cloned().map(|r| PunchRecord {
            split: PunchSplit::Test,
            ..r
        });
        let records = training.iter().cloned().chain(tests).collect();
        PunchData {
            records,
            ..self.clone()
        }
    }

    pub fn training(&self) -> impl Iterator<Item = &PunchRecord> {
        self.records
            .iter()
            .filter(|r| r.split == PunchSplit::Training)
    }

    pub fn tests(&self) -> impl Iterator<Item = &PunchRecord> {
        self.records.iter().filter(|r| r.split == PunchSplit::Test)
    }

    pub(crate) fn model(&self, part: &str) -> Result<&PoseProMP, PunchStudyError> {
        part_of(&self.models, part)
    }
}

/// Why the study could not run; nothing was written.
#[derive(Debug, thiserror::Error)]
pub enum PunchStudyError {
    #[error(transparent)]
    Training(#[from] TrainingError),
    #[error("{}: the scenario has no punch target to study", path.display())]
    NoPunchTarget { path: PathBuf },
    #[error(transparent)]
    Cache(#[from] LabelledCsvError),
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("the punch models have no part `{0}` (expected left_hand, left_forearm, chest)")]
    MissingPart(String),
    #[error("{}: line {line}: {reason}", path.display())]
    Label {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    #[error("{0} test punches; the study needs at least one of each technique")]
    TooFewTests(usize),
    #[error("conditioning test {test}: {source}")]
    Promp {
        test: String,
        #[source]
        source: PrompError,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// The cached files of `scenario` under `models_root`: `punch.json`, `punch-demonstrations.csv`.
pub fn cached_punch_files(
    scenario: &Path,
    models_root: &Path,
) -> Result<[PathBuf; 2], PunchStudyError> {
    let dir = cache_dir(scenario, models_root)?;
    Ok([dir.join("punch.json"), dir.join("punch-demonstrations.csv")])
}

/// The cached models and punches when both files exist, else trains them (writing the cache).
pub fn load_or_train_punches(
    scenario: &Path,
    models_root: &Path,
) -> Result<PunchData, PunchStudyError> {
    let files = cached_punch_files(scenario, models_root)?;
    if files.iter().all(|f| f.is_file()) {
        let models = load_body_part_set(&files[0])?;
        let records = read_punch_csv(&files[1])?;
        return Ok(PunchData {
            models,
            records,
            cached_from: Some(files),
            settings: IHMC_SETTINGS,
        });
    }
    let outcome = train_tasks(scenario, models_root, &TrainOptions::default())?;
    let library = outcome
        .punch
        .ok_or_else(|| PunchStudyError::NoPunchTarget {
            path: scenario.to_path_buf(),
        })?;
    Ok(PunchData::from_library(&library))
}

/// Reads `punch-demonstrations.csv`.
pub fn read_punch_csv(path: &Path) -> Result<Vec<PunchRecord>, PunchStudyError> {
    let rows = read_labelled_csv(path, PUNCH_CSV_HEADER, 3, &[3, 7, 11])?;
    let label_error = |k: usize, reason: String| PunchStudyError::Label {
        path: path.to_path_buf(),
        // The header, then each demonstration's rows: the first line of demonstration `k`.
        line: 2 + rows[..k].iter().map(|r| r.values.nrows()).sum::<usize>(),
        reason,
    };
    let mut records = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let technique = PunchTechnique::ALL
            .into_iter()
            .find(|t| t.name() == row.labels[0])
            .ok_or_else(|| label_error(k, format!("technique {:?}", row.labels[0])))?;
        let split = [PunchSplit::Training, PunchSplit::Test]
            .into_iter()
            .find(|s| s.name() == row.labels[1])
            .ok_or_else(|| label_error(k, format!("split {:?}", row.labels[1])))?;
        let index = row.labels[2]
            .parse()
            .map_err(|_| label_error(k, format!("demo {:?} is not an index", row.labels[2])))?;
        let v = &row.values;
        records.push(PunchRecord {
            technique,
            split,
            index,
            parts: BTreeMap::from([
                (LEFT_HAND_PART.to_string(), v.columns(0, 7).into_owned()),
                (LEFT_FOREARM_PART.to_string(), v.columns(7, 4).into_owned()),
                (CHEST_PART.to_string(), v.columns(11, 4).into_owned()),
            ]),
        });
    }
    Ok(records)
}

/// Settings of [`super::punch::run_punch_study`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PunchStudyOptions {
    /// Fraction of each test observed. Default a third (paper: "about a third").
    pub observation_fraction: f64,
    /// Via-point noise variance per learned coordinate.
    pub via_variance: f64,
    pub speed_search: SpeedSearch,
}

impl Default for PunchStudyOptions {
    fn default() -> Self {
        PunchStudyOptions {
            observation_fraction: DEFAULT_OBSERVATION_FRACTION,
            via_variance: DEFAULT_VIA_POINT_VARIANCE,
            speed_search: SpeedSearch::default(),
        }
    }
}

/// The setting of IHMC's punch models and of the paper's protocol as we read it: IHMC's 20
/// basis functions, the learned `Σ_w` as it is.
pub const IHMC_SETTING: Candidate = Candidate {
    basis_count: 20,
    added_weight_variance: 0.0,
};

/// A setting per part, in [`PARTS`] order.
pub type PartSettings = [Candidate; 3];

/// [`IHMC_SETTING`] for every part: the models `train-tasks` caches.
pub const IHMC_SETTINGS: PartSettings = [IHMC_SETTING; 3];

/// `demonstrations` (in `layout`) learned with `setting`: the IHMC basis of its count at the
/// punch sample period, then `κ I` added to `Σ_w`.
pub fn learn_part(
    layout: ValueLayout,
    demonstrations: &[DMatrix<f64>],
    setting: Candidate,
) -> Result<PoseProMP, PrompError> {
    let options = LearnOptions {
        basis: Basis::ihmc(setting.basis_count)?,
        ..punch_learn_options()
    };
    PoseProMP::learn(layout, demonstrations, &options)?
        .model
        .with_added_weight_variance(setting.added_weight_variance)
}

/// `model` conditioned on the first `observed` rows of `rows` (its layout), observation `j` at
/// `phases[j]`.
pub fn condition_on_prefix(
    model: &PoseProMP,
    rows: &DMatrix<f64>,
    phases: &[f64],
    via_variance: f64,
) -> Result<PoseProMP, PrompError> {
    let learned = model.to_learned_rows(rows)?;
    let via: Vec<ViaPoint> = phases
        .iter()
        .enumerate()
        .map(|(j, &z)| ViaPoint::new(z, learned.row(j).transpose(), via_variance))
        .collect();
    model.condition_on_via_points(&via)
}

/// How many of a punch's `samples` Table I observes: `fraction` of them, at least one left
/// unobserved.
pub fn observed_samples(samples: usize, fraction: f64) -> usize {
    observation_count(samples, fraction).min(samples.saturating_sub(1))
}

/// The phases of a punch's `samples` at `pace` under `model`'s timing: sample `j` at
/// `pace · j Δt / D` (clamped to 1).
pub fn paced_phases(model: &PoseProMP, samples: usize, pace: f64) -> Vec<f64> {
    let period = model.promp().sample_period();
    let times: Vec<f64> = (0..samples).map(|j| j as f64 * period).collect();
    phases_at_times(&times, model.promp().mean_duration(), pace)
}

/// The pace of the first `observed` rows of `rows` under `model` (paper §IV future work, as
/// the assistance estimates it).
pub fn prefix_speed(
    model: &PoseProMP,
    rows: &DMatrix<f64>,
    observed: usize,
    search: &SpeedSearch,
) -> Result<f64, PrompError> {
    let prefix = observed_prefix(model, rows, observed)?;
    Ok(estimate_speed(model.promp(), &prefix, search)?.speed)
}

/// The first `observed` rows of `rows` in `model`'s learned space, one per sample period.
pub(crate) fn observed_prefix(
    model: &PoseProMP,
    rows: &DMatrix<f64>,
    observed: usize,
) -> Result<ObservedPrefix, PrompError> {
    let learned = model.to_learned_rows(&rows.rows(0, observed).into_owned())?;
    Ok(ObservedPrefix::uniform(
        learned,
        model.promp().sample_period(),
    ))
}

pub(crate) fn part_of<'a>(
    set: &'a BodyPartSet,
    part: &str,
) -> Result<&'a PoseProMP, PunchStudyError> {
    set.parts
        .get(part)
        .ok_or_else(|| PunchStudyError::MissingPart(part.to_string()))
}

/// `record`'s rows of `part`.
pub fn part_rows<'a>(
    record: &'a PunchRecord,
    part: &str,
) -> Result<&'a DMatrix<f64>, PunchStudyError> {
    record
        .parts
        .get(part)
        .ok_or_else(|| PunchStudyError::MissingPart(part.to_string()))
}
