//! `teleassist train`: learn a ProMP from demonstration CSV files and save it as JSON.

use std::path::{Path, PathBuf};

use clap::ValueEnum;
use nalgebra::DMatrix;
use teleassist::promp::io::{DemoLayout, SavedModel, read_demonstrations, save_model};
use teleassist::promp::model::{DEFAULT_RIDGE, DEFAULT_SAMPLE_PERIOD};
use teleassist::promp::{
    Basis, BasisPreset, DataError, LearnOptions, PhaseAlignment, PoseProMP, PrompError,
};

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    /// Demonstration files, or directories whose *.csv files are all used.
    #[arg(long, num_args = 1.., required = true)]
    demos: Vec<PathBuf>,
    /// Column layout of the files: plain, pose, ihmc-left or ihmc-right.
    #[arg(long)]
    layout: DemoLayout,
    /// Output model file.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, value_enum, default_value = "ihmc")]
    basis: BasisArg,
    /// Basis functions per dimension.
    #[arg(long, default_value_t = 20)]
    basis_count: usize,
    /// Seconds between samples (the files have no timestamps).
    #[arg(long, default_value_t = DEFAULT_SAMPLE_PERIOD)]
    sample_period: f64,
    /// Ridge factor λ of the weight regression.
    #[arg(long, default_value_t = DEFAULT_RIDGE)]
    ridge: f64,
    /// Fit each demonstration at its own phases instead of resampling to the mean length.
    #[arg(long)]
    own_phases: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum BasisArg {
    Ihmc,
    Dfki,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    train(
        &args.demos,
        args.layout,
        &args.out,
        args.basis,
        args.basis_count,
        args.sample_period,
        args.ridge,
        args.own_phases,
    )
}

#[allow(clippy::too_many_arguments)]
fn train(
    inputs: &[PathBuf],
    layout: DemoLayout,
    out: &Path,
    basis: BasisArg,
    basis_count: usize,
    sample_period: f64,
    ridge: f64,
    own_phases: bool,
) -> Result<(), CliError> {
    let preset = match basis {
        BasisArg::Ihmc => BasisPreset::Ihmc,
        BasisArg::Dfki => BasisPreset::Dfki,
    };
    let basis = Basis::from_preset(preset, basis_count)
        .map_err(|e| CliError::argument("--basis-count", basis_count, e))?;
    if !(sample_period.is_finite() && sample_period > 0.0) {
        return Err(CliError::argument(
            "--sample-period",
            sample_period,
            "must be positive",
        ));
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(CliError::argument(
            "--ridge",
            ridge,
            "must be finite and ≥ 0",
        ));
    }
    let demonstrations = read_demonstrations(inputs, layout)?;
    let value_layout = layout.value_layout(demonstrations[0].values.ncols());
    let options = LearnOptions {
        basis,
        ridge,
        alignment: if own_phases {
            PhaseAlignment::OwnPhases
        } else {
            PhaseAlignment::ResampleToMeanLength
        },
        sample_period,
    };
    let values: Vec<DMatrix<f64>> = demonstrations.iter().map(|d| d.values.clone()).collect();
    let learned = PoseProMP::learn(value_layout, &values, &options).map_err(|source| {
        // Name the demonstration at fault when the error says which, else the first input.
        let path = match &source {
            PrompError::DemonstrationTooShort { index, .. }
            | PrompError::DimensionMismatch { index, .. } => demonstrations[*index].path.clone(),
            _ => inputs[0].clone(),
        };
        DataError::Promp { path, source }
    })?;
    let model = learned.model;
    // Samples each weight fit sees: the mean length after resampling, else each own length.
    let fitted_samples = if own_phases {
        demonstrations
            .iter()
            .map(|d| d.values.nrows())
            .min()
            .unwrap_or(0)
    } else {
        model.promp().mean_length()
    };
    if fitted_samples < basis_count {
        eprintln!(
            "warning: weights fitted on {fitted_samples} samples with {basis_count} basis \
             functions; the ridge factor, not the data, fixes part of them"
        );
    }
    save_model(
        out,
        &SavedModel {
            demo_layout: layout,
            model: model.clone(),
        },
    )?;
    let promp = model.promp();
    println!(
        "wrote {}: {} demonstrations, layout {layout}, {} learned dimensions × {} basis functions, mean length {} samples ({:.2} s)",
        out.display(),
        demonstrations.len(),
        promp.dims(),
        promp.basis().count(),
        promp.mean_length(),
        promp.mean_duration()
    );
    Ok(())
}
