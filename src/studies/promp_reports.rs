//! The ProMP reports: leave-one-out conditioning on IHMC's real ReachHandle demonstrations
//! (`teleassist promp-real-data`, `results/promp-real-data.md`) and on seeded synthetic
//! door-handle reaches (`teleassist promp-demo`), each with the sensitivity to an added weight
//! variance κ.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::promp::evaluation::{
    FoldResult, LeaveOneOutOptions, added_variance_sweep, leave_one_out, mean_errors,
    nested_candidates, nested_leave_one_out, render_fold_table, render_markdown,
    render_nested_markdown, render_sweep_markdown,
};
use crate::promp::io::{DemoLayout, read_demonstrations};
use crate::promp::synthetic::{ReachSpec, reach_demonstrations};
use crate::promp::{Basis, DataError, LearnOptions, PhaseAlignment, PrompError, ValueLayout};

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
    let named = named_demonstrations(&dir)?;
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
    let nested =
        nested_leave_one_out(&named, &options, &nested_candidates(), |_| {}).map_err(in_dir)?;
    let ablation = ablation_section(&named, &options).map_err(in_dir)?;
    let mut markdown = render_markdown(
        "ProMP conditioning on real demonstrations",
        &preamble,
        &folds,
    ) + &render_sweep_markdown(&sweep)
        + &ablation
        + &render_nested_markdown(&nested);
    markdown += &push_door_section(data, &options)?;
    Ok(Some(PrompReport { markdown, folds }))
}

/// Named demonstrations, one fold each.
type Named = Vec<(String, DMatrix<f64>)>;

/// The right-hand demonstrations of IHMC's folder `dir` (layout `ihmc-right`), each named by
/// its file name.
fn named_demonstrations(dir: &Path) -> Result<Named, PrompReportError> {
    let demonstrations = read_demonstrations(&[dir.to_path_buf()], DemoLayout::IhmcRight)?;
    Ok(demonstrations
        .into_iter()
        .map(|d| {
            let name = d.path.file_name().map_or_else(
                || d.path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            (name, d.values)
        })
        .collect())
}

/// Where the default model's error comes from: one setting changed at a time, each scored on
/// the same folds (a diagnosis on the evaluation data, like the κ sweep; the nested section
/// is the held-out result).
fn ablation_section(
    named: &[(String, DMatrix<f64>)],
    options: &LeaveOneOutOptions,
) -> Result<String, PrompError> {
    let positions: Vec<(String, DMatrix<f64>)> = named
        .iter()
        .map(|(n, d)| (n.clone(), d.columns(0, 3).into_owned()))
        .collect();
    let with_basis = |count| -> Result<LeaveOneOutOptions, PrompError> {
        Ok(LeaveOneOutOptions {
            learn: LearnOptions {
                basis: Basis::ihmc(count)?,
                ..options.learn.clone()
            },
            ..options.clone()
        })
    };
    /// A row of the table: its label, the hypothesis it tests, its folds' data and settings.
    type Variant<'a> = (&'a str, &'a str, Named, LeaveOneOutOptions);
    let variants: Vec<Variant> = vec![
        ("the defaults", "—", named.to_vec(), options.clone()),
        (
            "position only (no orientation in the model)",
            "orientation coupling",
            positions,
            LeaveOneOutOptions {
                layout: ValueLayout::Plain { dims: 3 },
                ..options.clone()
            },
        ),
        (
            "fit at each demonstration's own phases (no resampling)",
            "resampling",
            named.to_vec(),
            LeaveOneOutOptions {
                learn: LearnOptions {
                    alignment: PhaseAlignment::OwnPhases,
                    ..options.learn.clone()
                },
                ..options.clone()
            },
        ),
        (
            "via-point variance 1e-3",
            "via-point noise",
            named.to_vec(),
            LeaveOneOutOptions {
                via_variance: 1e-3,
                ..options.clone()
            },
        ),
        (
            "via-point variance 1e-7",
            "via-point noise",
            named.to_vec(),
            LeaveOneOutOptions {
                via_variance: 1e-7,
                ..options.clone()
            },
        ),
        (
            "κ = 1e-3",
            "rank-deficient Σ_w",
            named.to_vec(),
            LeaveOneOutOptions {
                added_weight_variance: 1e-3,
                ..options.clone()
            },
        ),
        (
            "m = 7 basis functions",
            "basis count",
            named.to_vec(),
            with_basis(7)?,
        ),
        (
            "m = 7 and κ = 1e-3",
            "both",
            named.to_vec(),
            LeaveOneOutOptions {
                added_weight_variance: 1e-3,
                ..with_basis(7)?
            },
        ),
    ];
    let mut out = String::from(
        "\n## Where the error comes from: one setting changed at a time\n\n\
         Mean over the same folds (a diagnosis on the evaluation data, as the κ sweep is; the \
         nested section below is the held-out result). The timing of the observations is the \
         first table's three timing columns.\n\n\
         | variant | hypothesis | cond. pos (cm) | cond. rot (rad) | est.-speed pos (cm) | est.-speed rot (rad) | folds worse than prior |\n\
         |---|---|---:|---:|---:|---:|---:|\n",
    );
    for (label, hypothesis, demonstrations, variant) in &variants {
        let folds = leave_one_out(demonstrations, variant, |_| {})?;
        let conditioned = mean_errors(&folds, |f| f.conditioned);
        let estimated = mean_errors(&folds, |f| f.conditioned_estimated_speed);
        let worse = folds
            .iter()
            .filter(|f| f.conditioned.position_rms > f.prior.position_rms)
            .count();
        let rot = |e: f64| {
            if matches!(variant.layout, ValueLayout::Plain { .. }) {
                "—".to_string()
            } else {
                format!("{e:.3}")
            }
        };
        out.push_str(&format!(
            "| {label} | {hypothesis} | {:.2} | {} | {:.2} | {} | {worse} |\n",
            100.0 * conditioned.position_rms,
            rot(conditioned.orientation_rms),
            100.0 * estimated.position_rms,
            rot(estimated.orientation_rms),
        ));
    }
    Ok(out)
}

/// Plain leave-one-out on IHMC's three PushDoorWorldFrame demonstrations (right hand, world
/// frame), with the report's default settings: three are too few for a nested choice (its
/// inner leave-one-out would learn from one demonstration).
fn push_door_section(
    data: &Path,
    options: &LeaveOneOutOptions,
) -> Result<String, PrompReportError> {
    let dir = data.join("PushDoorWorldFrame");
    if !dir.is_dir() {
        return Ok(String::new());
    }
    let named = named_demonstrations(&dir)?;
    let folds =
        leave_one_out(&named, options, |_| {}).map_err(|source| PrompReportError::Promp {
            path: dir.clone(),
            source,
        })?;
    let sizes: Vec<String> = named.iter().map(|(_, d)| d.nrows().to_string()).collect();
    let out = format!(
        "\n## PushDoorWorldFrame: reach and push, world frame\n\n\
         IHMC's {} reach-and-push demonstrations (right hand, world frame; {} samples), the \
         same leave-one-out with the default settings above (three demonstrations are too few \
         for the nested choice: its inner folds would learn from one).\n\n{}",
        named.len(),
        sizes.join(", "),
        render_fold_table(&folds)
    );
    Ok(out)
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
