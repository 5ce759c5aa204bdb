//! The ProMP reports: leave-one-out conditioning on IHMC's real ReachHandle demonstrations
//! (`teleassist promp-real-data`, `results/promp-real-data.md`) and on seeded synthetic
//! door-handle reaches (`teleassist promp-demo`), each with the sensitivity to an added weight
//! variance κ.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::promp::evaluation::{
    FoldResult, LeaveOneOutOptions, added_variance_sweep, leave_one_out, render_markdown,
    render_sweep_markdown,
};
use crate::promp::io::{DemoLayout, read_demonstrations};
use crate::promp::synthetic::{ReachSpec, reach_demonstrations};
use crate::promp::{DataError, LearnOptions, PrompError};

/// Added weight variances of the sensitivity table in the reports.
pub const SWEEP_KAPPAS: [f64; 5] = [0.0, 1e-6, 1e-5, 1e-4, 1e-3];

/// A rendered report and the folds it summarizes.
#[derive(Debug, Clone)]
pub struct PrompReport {
    pub markdown: String,
    pub folds: Vec<FoldResult>,
}

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PrompReportError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("{}: {source}", path.display())]
    Promp {
        path: PathBuf,
        #[source]
        source: PrompError,
    },
    #[error("seed {seed}: {source}")]
    Synthetic {
        seed: u64,
        #[source]
        source: PrompError,
    },
}

/// The folds of the IHMC ReachHandle demonstrations under `data` (`data/ReachHandle`), or
/// `None` when they are not there; `on_fold(i, folds)` sees each fold as it finishes.
pub fn real_data_report(
    data: &Path,
    on_fold: impl Fn(usize, usize),
) -> Result<Option<PrompReport>, PrompReportError> {
    let dir = data.join("ReachHandle");
    if !dir.is_dir() {
        return Ok(None);
    }
    let demonstrations = read_demonstrations(std::slice::from_ref(&dir), DemoLayout::IhmcRight)?;
    let named: Vec<(String, DMatrix<f64>)> = demonstrations
        .iter()
        .map(|d| {
            let name = d.path.file_name().map_or_else(
                || d.path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            (name, d.values.clone())
        })
        .collect();
    let options = LeaveOneOutOptions::default();
    let in_dir = |source| PrompReportError::Promp {
        path: dir.clone(),
        source,
    };
    let total = named.len();
    let folds = leave_one_out(&named, &options, |i| on_fold(i, total)).map_err(in_dir)?;
    let preamble = format!(
        "IHMC ReachHandle demonstrations (right hand, handle frame; layout `ihmc-right`), {} files. \
         Leave-one-out: learn a pose ProMP (position + rotation vector around the Karcher mean, \
         `ihmc` basis, m = {}, resampled to the mean length) on the others, condition on the \
         first third of the held-out demonstration plus its final pose (via-point variance {:e}). \
         Sample period {} s assumed (the files have no timestamps). Regenerate: \
         `cargo run --release -- promp-real-data`.",
        named.len(),
        options.learn.basis.count(),
        options.via_variance,
        options.learn.sample_period,
    );
    let sweep = added_variance_sweep(&named, &options, &SWEEP_KAPPAS).map_err(in_dir)?;
    let markdown = render_markdown(
        "ProMP conditioning on real demonstrations",
        &preamble,
        &folds,
    ) + &render_sweep_markdown(&sweep);
    Ok(Some(PrompReport { markdown, folds }))
}

/// The folds of seeded synthetic door-handle reaches; `on_fold(i, folds)` sees each fold as
/// it finishes.
pub fn synthetic_report(
    seed: u64,
    on_fold: impl Fn(usize, usize),
) -> Result<PrompReport, PrompReportError> {
    let spec = ReachSpec::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let demonstrations = reach_demonstrations(&spec, &mut rng);
    let named: Vec<(String, DMatrix<f64>)> = demonstrations
        .into_iter()
        .enumerate()
        .map(|(i, d)| (format!("synthetic-{i:02}"), d))
        .collect();
    let options = LeaveOneOutOptions {
        learn: LearnOptions {
            sample_period: spec.sample_period,
            ..LearnOptions::default()
        },
        ..LeaveOneOutOptions::default()
    };
    let failed = |source| PrompReportError::Synthetic { seed, source };
    let total = named.len();
    let folds = leave_one_out(&named, &options, |i| on_fold(i, total)).map_err(failed)?;
    let preamble = format!(
        "Synthetic door-handle reaches in the handle frame (seed {seed}, ChaCha8): {} demonstrations, \
         minimum-jerk position from varied start poses with a sideways arc, orientation slerp with \
         the same timing, durations {}–{} s sampled every {} s, tracking noise {} m and {} rad. \
         Leave-one-out: learn a pose ProMP on the others (`ihmc` basis, m = {}), condition on the \
         first third of the held-out reach plus its final pose (via-point variance {:e}). \
         Regenerate: `cargo run --release -- promp-demo --seed {seed}`.",
        spec.count,
        spec.min_duration,
        spec.max_duration,
        spec.sample_period,
        spec.position_noise,
        spec.orientation_noise,
        options.learn.basis.count(),
        options.via_variance,
    );
    let sweep = added_variance_sweep(&named, &options, &SWEEP_KAPPAS).map_err(failed)?;
    let markdown = render_markdown("ProMP conditioning on synthetic reaches", &preamble, &folds)
        + &render_sweep_markdown(&sweep);
    Ok(PrompReport { markdown, folds })
}
