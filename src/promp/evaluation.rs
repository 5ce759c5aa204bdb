//! Leave-one-out evaluation of pose ProMP conditioning, shared by the `promp-real-data` and
//! `promp-demo` jobs: learn on all demonstrations but one, condition on the first part of the
//! held-out one plus its final pose, and measure how far the conditioned mean is from it.

use nalgebra::{DMatrix, UnitQuaternion};

use super::basis::Basis;
use super::condition::{DEFAULT_VIA_POINT_VARIANCE, ViaPoint};
use super::error::PrompError;
use super::model::{LearnOptions, linspace_phases};
use super::phase::{
    DEFAULT_OBSERVATION_FRACTION, ObservedPrefix, observation_count, phases_at_times,
};
use super::pose::{PoseProMP, ValueLayout};
use super::speed::{SpeedSearch, estimate_speed};
use crate::pose::{geodesic_angle, quaternion_from_xyzw};

/// Parameters of [`leave_one_out`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeaveOneOutOptions {
    /// Learning parameters of every fold.
    pub learn: LearnOptions,
    /// Fraction of the held-out demonstration observed before conditioning.
    pub observation_fraction: f64,
    /// Via-point noise variance per learned coordinate.
    pub via_variance: f64,
    /// `κ` added to the diagonal of the learned `Σ_w` before conditioning
    /// ([`PoseProMP::with_added_weight_variance`]); 0 is the paper's model.
    pub added_weight_variance: f64,
    /// How the demonstrations' columns are learned: a pose (`T × 7`, the default) or, for a
    /// position-only model, `Plain { dims: 3 }` on `T × 3` demonstrations.
    pub layout: ValueLayout,
}

impl Default for LeaveOneOutOptions {
    fn default() -> Self {
        Self {
            learn: LearnOptions::default(),
            observation_fraction: DEFAULT_OBSERVATION_FRACTION,
            via_variance: DEFAULT_VIA_POINT_VARIANCE,
            added_weight_variance: 0.0,
            layout: ValueLayout::Pose,
        }
    }
}

/// Position RMS (metres) and orientation RMS (radians, geodesic) of a predicted trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajectoryError {
    /// Root mean square of the position error, metres.
    pub position_rms: f64,
    /// Root mean square of the geodesic orientation error, radians.
    pub orientation_rms: f64,
}

/// One fold.
#[derive(Debug, Clone, PartialEq)]
pub struct FoldResult {
    /// Name of the held-out demonstration.
    pub name: String,
    /// Its number of samples `T`.
    pub samples: usize,
    /// Number of its first samples used as via-points.
    pub observed: usize,
    /// The learned (unconditioned) mean.
    pub prior: TrajectoryError,
    /// Conditioned with the observations at the held-out demonstration's own phases
    /// `j / (T − 1)` (its duration known).
    pub conditioned: TrajectoryError,
    /// Conditioned with the observations timed to the model's mean duration (paper §II-C).
    pub conditioned_mean_timing: TrajectoryError,
    /// Conditioned with the observations timed by the speed estimated from the prefix.
    pub conditioned_estimated_speed: TrajectoryError,
    /// Speed factor estimated from the observed prefix.
    pub estimated_speed: f64,
    /// The held-out duration over the model's mean duration (the speed an oracle would use).
    pub true_speed: f64,
}

/// Leave-one-out over pose demonstrations (`T × 7`, `x, y, z, qx, qy, qz, qw`), one fold per
/// demonstration. Errors are measured at the held-out demonstration's samples, the predicted
/// trajectories being evaluated at its phases `linspace(0, 1, T)`.
pub fn leave_one_out(
    demonstrations: &[(String, DMatrix<f64>)],
    options: &LeaveOneOutOptions,
    mut on_fold: impl FnMut(usize),
) -> Result<Vec<FoldResult>, PrompError> {
    if demonstrations.len() < 3 {
        return Err(PrompError::InvalidArgument {
            what: "leave-one-out".into(),
            reason: format!(
                "{} demonstrations; at least 3 are needed",
                demonstrations.len()
            ),
        });
    }
    let mut folds = Vec::with_capacity(demonstrations.len());
    for (held_out, (name, target)) in demonstrations.iter().enumerate() {
        let training: Vec<DMatrix<f64>> = demonstrations
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != held_out)
            .map(|(_, (_, d))| d.clone())
            .collect();
        folds.push(evaluate_fold(&training, name, target, options)?);
        on_fold(held_out);
    }
    Ok(folds)
}

/// Learns on `training` and scores the conditioning of `target` (named `name`) as
/// [`leave_one_out`] does for each fold.
fn evaluate_fold(
    training: &[DMatrix<f64>],
    name: &str,
    target: &DMatrix<f64>,
    options: &LeaveOneOutOptions,
) -> Result<FoldResult, PrompError> {
    let model = PoseProMP::learn(options.layout, training, &options.learn)?
        .model
        .with_added_weight_variance(options.added_weight_variance)?;
    let samples = target.nrows();
    let observed = observation_count(samples, options.observation_fraction).min(samples - 1);
    let own_phases = linspace_phases(samples);
    let learned_target = model.to_learned_rows(target)?;
    let goal = ViaPoint::new(
        1.0,
        learned_target.row(samples - 1).transpose(),
        options.via_variance,
    );
    let condition_at = |phases: &[f64]| -> Result<PoseProMP, PrompError> {
        let mut via: Vec<ViaPoint> = (0..observed)
            .map(|j| {
                ViaPoint::new(
                    phases[j],
                    learned_target.row(j).transpose(),
                    options.via_variance,
                )
            })
            .collect();
        via.push(goal.clone());
        model.condition_on_via_points(&via)
    };

    let prior = trajectory_error(&model, target, &own_phases)?;
    let conditioned = trajectory_error(&condition_at(&own_phases)?, target, &own_phases)?;

    let period = model.promp().sample_period();
    let prefix = ObservedPrefix::uniform(learned_target.rows(0, observed).into_owned(), period);
    let duration = model.promp().mean_duration();
    let mean_timing = phases_at_times(&prefix.times, duration, 1.0);
    let conditioned_mean_timing =
        trajectory_error(&condition_at(&mean_timing)?, target, &own_phases)?;
    let estimate = estimate_speed(model.promp(), &prefix, &SpeedSearch::default())?;
    let estimated_timing = phases_at_times(&prefix.times, duration, estimate.speed);
    let conditioned_estimated_speed =
        trajectory_error(&condition_at(&estimated_timing)?, target, &own_phases)?;

    Ok(FoldResult {
        name: name.to_string(),
        samples,
        observed,
        prior,
        conditioned,
        conditioned_mean_timing,
        conditioned_estimated_speed,
        estimated_speed: estimate.speed,
        true_speed: duration / ((samples - 1) as f64 * period),
    })
}

/// A setting [`nested_leave_one_out`] may choose: the IHMC basis with `basis_count`
/// functions (its width `1/m²` follows the count) and the added weight variance `κ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub basis_count: usize,
    pub added_weight_variance: f64,
}

/// The basis counts of the nested choice: from 5 (a smooth reach, a function per 10 samples
/// of a 45-sample demonstration) up past IHMC's 20 to 25, where such a reach is fitted almost
/// sample by sample.
pub const NESTED_BASIS_COUNTS: [usize; 6] = [5, 7, 10, 15, 20, 25];
/// The added weight variances of the nested choice: none (the paper's model), then decades up
/// to 0.1, where the learned Σ_w no longer shapes the conditioning.
pub const NESTED_KAPPAS: [f64; 7] = [0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1];

/// Every pairing of [`NESTED_BASIS_COUNTS`] and [`NESTED_KAPPAS`], in that order.
pub fn nested_candidates() -> Vec<Candidate> {
    NESTED_BASIS_COUNTS
        .iter()
        .flat_map(|&basis_count| {
            NESTED_KAPPAS
                .iter()
                .map(move |&added_weight_variance| Candidate {
                    basis_count,
                    added_weight_variance,
                })
        })
        .collect()
}

/// What the inner folds minimise: the mean conditioned position RMS in units of 3 cm plus the
/// orientation RMS in units of 0.06 rad — the two targets of the real-data evaluation weighted
/// equally, so neither error is bought with the other.
pub fn selection_score(e: &TrajectoryError) -> f64 {
    e.position_rms / 0.03 + e.orientation_rms / 0.06
}

/// One outer fold of [`nested_leave_one_out`].
#[derive(Debug, Clone, PartialEq)]
pub struct NestedFold {
    /// The held-out demonstration scored with the choice of the inner folds.
    pub outer: FoldResult,
    /// What the inner folds chose.
    pub choice: Candidate,
    /// Its inner score ([`selection_score`] of the inner folds' mean conditioned error).
    pub inner_score: f64,
}

/// Nested leave-one-out: for each held-out demonstration, every candidate is scored by a
/// leave-one-out over the others alone (the inner folds, never the held-out one), the best
/// ([`selection_score`] of the own-phase conditioned error; the first in `candidates` on a tie)
/// is learned on all the others, and the held-out demonstration is scored with it. Needs 4
/// demonstrations (an inner leave-one-out of 3).
pub fn nested_leave_one_out(
    demonstrations: &[(String, DMatrix<f64>)],
    options: &LeaveOneOutOptions,
    candidates: &[Candidate],
    mut on_fold: impl FnMut(usize),
) -> Result<Vec<NestedFold>, PrompError> {
    if demonstrations.len() < 4 || candidates.is_empty() {
        return Err(PrompError::InvalidArgument {
            what: "nested leave-one-out".into(),
            reason: format!(
                "{} demonstrations and {} candidates; at least 4 and 1 are needed",
                demonstrations.len(),
                candidates.len()
            ),
        });
    }
    let with = |c: &Candidate| -> Result<LeaveOneOutOptions, PrompError> {
        Ok(LeaveOneOutOptions {
            learn: LearnOptions {
                basis: Basis::ihmc(c.basis_count)?,
                ..options.learn.clone()
            },
            added_weight_variance: c.added_weight_variance,
            ..options.clone()
        })
    };
    let mut folds = Vec::with_capacity(demonstrations.len());
    for (held_out, (name, target)) in demonstrations.iter().enumerate() {
        let inner: Vec<(String, DMatrix<f64>)> = demonstrations
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != held_out)
            .map(|(_, d)| d.clone())
            .collect();
        let mut best: Option<(Candidate, f64)> = None;
        for c in candidates {
            let inner_folds = leave_one_out(&inner, &with(c)?, |_| {})?;
            let score = selection_score(&mean_errors(&inner_folds, |f| f.conditioned));
            if best.is_none_or(|(_, s)| score < s) {
                best = Some((*c, score));
            }
        }
        let (choice, inner_score) = best.expect("at least one candidate");
        let training: Vec<DMatrix<f64>> = inner.into_iter().map(|(_, d)| d).collect();
        folds.push(NestedFold {
            outer: evaluate_fold(&training, name, target, &with(&choice)?)?,
            choice,
            inner_score,
        });
        on_fold(held_out);
    }
    Ok(folds)
}

/// Markdown table of [`nested_leave_one_out`]: each outer fold's choice and its held-out
/// errors, and their means — the result of the evaluation.
pub fn render_nested_markdown(folds: &[NestedFold]) -> String {
    let mut out = String::from(
        "\n## Nested leave-one-out: κ and the basis count chosen without the held-out demonstration\n\n\
         For each held-out demonstration, every pairing of a basis count m (IHMC basis, width \
         1/m²) and an added weight variance κ is scored by a leave-one-out over the other \
         demonstrations alone (score: mean conditioned position RMS / 3 cm + orientation RMS / \
         0.06 rad, own-phase timing); the best is learned on all of them and scores the held-out \
         one. The means below are the evaluation's result; no choice saw the fold it is scored on.\n\n\
         | fold | chosen m | chosen κ | inner score | prior pos | prior rot | cond. pos | cond. rot | est.-speed pos | est.-speed rot |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let kappa = |k: f64| {
        if k == 0.0 {
            "0".to_string()
        } else {
            format!("{k:e}")
        }
    };
    for f in folds {
        let o = &f.outer;
        out.push_str(&format!(
            "| {} | {} | {} | {:.3} | {} | {} | {} |\n",
            o.name,
            f.choice.basis_count,
            kappa(f.choice.added_weight_variance),
            f.inner_score,
            error_cells(&o.prior),
            error_cells(&o.conditioned),
            error_cells(&o.conditioned_estimated_speed),
        ));
    }
    let outer: Vec<FoldResult> = folds.iter().map(|f| f.outer.clone()).collect();
    let worse = outer
        .iter()
        .filter(|f| f.conditioned.position_rms > f.prior.position_rms)
        .count();
    out.push_str(&format!(
        "| **mean** | | | | {} | {} | {} |\n\n\
         Folds whose conditioned position is worse than their prior: {worse} of {}.\n",
        error_cells(&mean_errors(&outer, |f| f.prior)),
        error_cells(&mean_errors(&outer, |f| f.conditioned)),
        error_cells(&mean_errors(&outer, |f| f.conditioned_estimated_speed)),
        outer.len()
    ));
    out
}

/// Mean conditioned error (observations at the held-out demonstration's own phases) for each
/// added weight variance `κ`: a sensitivity study, evaluated on the same folds.
pub fn added_variance_sweep(
    demonstrations: &[(String, DMatrix<f64>)],
    options: &LeaveOneOutOptions,
    kappas: &[f64],
) -> Result<Vec<(f64, TrajectoryError)>, PrompError> {
    kappas
        .iter()
        .map(|&kappa| {
            let options = LeaveOneOutOptions {
                added_weight_variance: kappa,
                ..options.clone()
            };
            let folds = leave_one_out(demonstrations, &options, |_| {})?;
            Ok((kappa, mean_errors(&folds, |f| f.conditioned)))
        })
        .collect()
}

/// Markdown table of [`added_variance_sweep`].
pub fn render_sweep_markdown(sweep: &[(f64, TrajectoryError)]) -> String {
    let mut out = String::from(
        "\n## Sensitivity to an added weight variance κ\n\n\
         With D training demonstrations the learned Σ_w has rank at most D − 1, so the \
         conditioned mean can only move within their span and cannot follow the observations \
         exactly. Adding κ I to Σ_w (`condition --added-weight-variance κ`) removes that limit. \
         Mean conditioned error (own-phase timing) over the same folds for several κ; this is \
         a sensitivity study on the evaluation data, not a held-out choice of κ.\n\n\
         | κ | cond. pos (cm) | cond. rot (rad) |\n|---:|---:|---:|\n",
    );
    for (kappa, e) in sweep {
        let kappa = if *kappa == 0.0 {
            "0".to_string()
        } else {
            format!("{kappa:e}")
        };
        out.push_str(&format!(
            "| {kappa} | {:.2} | {:.3} |\n",
            100.0 * e.position_rms,
            e.orientation_rms
        ));
    }
    out
}

/// Errors of the model's mean at `phases` against `target` rows, in the model's layout: the
/// position error over the first three values of a pose (the whole vector of a plain layout),
/// the geodesic angle between the quaternions of a pose or an orientation (0 where the layout
/// has none of either).
pub fn trajectory_error(
    model: &PoseProMP,
    target: &DMatrix<f64>,
    phases: &[f64],
) -> Result<TrajectoryError, PrompError> {
    let predicted = model.mean_values(phases);
    let layout = model.layout();
    let offset = layout.quaternion_offset();
    let position_columns = match layout {
        ValueLayout::Orientation => 0..0,
        ValueLayout::Pose => 0..3,
        ValueLayout::Plain { dims } => 0..dims,
    };
    let mut position = 0.0;
    let mut orientation = 0.0;
    for t in 0..target.nrows() {
        position += position_columns
            .clone()
            .map(|c| (predicted[(t, c)] - target[(t, c)]).powi(2))
            .sum::<f64>();
        if let Some(o) = offset {
            let q = |m: &DMatrix<f64>| -> Result<UnitQuaternion<f64>, PrompError> {
                quaternion_from_xyzw([m[(t, o)], m[(t, o + 1)], m[(t, o + 2)], m[(t, o + 3)]])
                    .map_err(|source| PrompError::InvalidQuaternion { row: t, source })
            };
            orientation += geodesic_angle(&q(&predicted)?, &q(target)?).powi(2);
        }
    }
    let count = target.nrows() as f64;
    Ok(TrajectoryError {
        position_rms: (position / count).sqrt(),
        orientation_rms: (orientation / count).sqrt(),
    })
}

/// Mean of each error over the folds.
pub fn mean_errors(
    folds: &[FoldResult],
    pick: fn(&FoldResult) -> TrajectoryError,
) -> TrajectoryError {
    let count = folds.len().max(1) as f64;
    let sum = folds
        .iter()
        .map(pick)
        .fold(TrajectoryError::default(), |a, b| TrajectoryError {
            position_rms: a.position_rms + b.position_rms,
            orientation_rms: a.orientation_rms + b.orientation_rms,
        });
    TrajectoryError {
        position_rms: sum.position_rms / count,
        orientation_rms: sum.orientation_rms / count,
    }
}

/// Markdown tables of the folds (fixed float formatting, no timing, deterministic).
pub fn render_markdown(title: &str, preamble: &str, folds: &[FoldResult]) -> String {
    let mut out = format!("# {title}\n\n{preamble}\n\n");
    out.push_str(
        "Position RMS in cm, orientation RMS in rad (geodesic), over all samples of the \
         held-out demonstration.\n\n",
    );
    out.push_str(&render_fold_table(folds));
    out.push_str(
        "\nColumns: *prior* is the learned mean; *cond.* conditions on the first third of the \
         held-out demonstration at its own phases j/(T-1) plus its final pose at phase 1; \
         *mean-timing* places the same observations at t / mean duration (paper §II-C); \
         *est.-speed* at s·t / mean duration with s estimated from the observed prefix by \
         maximum likelihood (true s = mean duration / held-out duration).\n",
    );
    out
}

/// `position cm | orientation rad` cells of one error, as every table of the reports shows it.
pub fn error_cells(e: &TrajectoryError) -> String {
    format!("{:.2} | {:.3}", 100.0 * e.position_rms, e.orientation_rms)
}

/// The table of [`render_markdown`]: a row per fold with every timing, and their means.
pub fn render_fold_table(folds: &[FoldResult]) -> String {
    let mut out = String::from(
        "| fold | samples | observed | prior pos | prior rot | cond. pos | cond. rot | \
         mean-timing pos | mean-timing rot | est.-speed pos | est.-speed rot | speed est. / true |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for f in folds {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} / {:.2} |\n",
            f.name,
            f.samples,
            f.observed,
            error_cells(&f.prior),
            error_cells(&f.conditioned),
            error_cells(&f.conditioned_mean_timing),
            error_cells(&f.conditioned_estimated_speed),
            f.estimated_speed,
            f.true_speed,
        ));
    }
    out.push_str(&format!(
        "| **mean** | | | {} | {} | {} | {} | |\n",
        error_cells(&mean_errors(folds, |f| f.prior)),
        error_cells(&mean_errors(folds, |f| f.conditioned)),
        error_cells(&mean_errors(folds, |f| f.conditioned_mean_timing)),
        error_cells(&mean_errors(folds, |f| f.conditioned_estimated_speed)),
    ));
    out
}
