//! `teleassist condition`: condition a model on via-points and a goal; write the mean and SD
//! trajectory as CSV.

use std::path::{Path, PathBuf};

use teleassist::files::write_atomically;
use teleassist::promp::condition::DEFAULT_VIA_POINT_VARIANCE;
use teleassist::promp::io::{load_model, trajectory_csv};
use teleassist::promp::model::linspace_phases;
use teleassist::promp::{DataError, PrompError, ViaPoint};

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    model: PathBuf,
    /// "z,v1,...,vn": phase in [0,1] and values in the model's layout (pose: x,y,z,qx,qy,qz,qw).
    #[arg(long, allow_hyphen_values = true)]
    via: Vec<String>,
    /// "v1,...,vn": values at phase 1.
    #[arg(long, allow_hyphen_values = true)]
    goal: Option<String>,
    /// Observation variance per learned coordinate.
    #[arg(long, default_value_t = DEFAULT_VIA_POINT_VARIANCE)]
    via_noise: f64,
    /// Rows of the output (default: the model's mean length).
    #[arg(long)]
    samples: Option<usize>,
    /// Map via-points farther than K standard deviations onto the K-σ ellipsoid first.
    #[arg(long)]
    outlier_sigmas: Option<f64>,
    /// Add κ to the diagonal of Σ_w before conditioning (0: the learned model as is).
    #[arg(long, default_value_t = 0.0)]
    added_weight_variance: f64,
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    condition(
        &args.model,
        &args.via,
        args.goal.as_deref(),
        args.via_noise,
        args.samples,
        args.outlier_sigmas,
        args.added_weight_variance,
        &args.out,
    )
}

fn parse_numbers(option: &str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|cell| {
            let cell = cell.trim();
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(CliError::argument(
                    option,
                    text,
                    format!("{cell:?} is not finite"),
                )),
                Err(_) => Err(CliError::argument(
                    option,
                    text,
                    format!("{cell:?} is not a number"),
                )),
            }
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn condition(
    model_path: &Path,
    vias: &[String],
    goal: Option<&str>,
    via_noise: f64,
    samples: Option<usize>,
    outlier_sigmas: Option<f64>,
    added_weight_variance: f64,
    out: &Path,
) -> Result<(), CliError> {
    let saved = load_model(model_path)?;
    let model = saved
        .model
        .with_added_weight_variance(added_weight_variance)
        .map_err(|source| CliError::Promp {
            option: "--added-weight-variance".into(),
            value: added_weight_variance.to_string(),
            source,
        })?;
    let width = model.layout().value_width();
    let mut via_points: Vec<ViaPoint> = Vec::with_capacity(vias.len() + 1);
    for text in vias {
        let numbers = parse_numbers("--via", text)?;
        if numbers.len() != width + 1 {
            return Err(CliError::Promp {
                option: "--via".into(),
                value: text.clone(),
                source: PrompError::ViaPointLength {
                    index: via_points.len(),
                    expected: width,
                    got: numbers.len().saturating_sub(1),
                },
            });
        }
        let via = model
            .via_point(numbers[0], &numbers[1..], via_noise)
            .and_then(|v| {
                v.validate(via_points.len(), model.promp().dims())
                    .map(|()| v)
            })
            .map_err(|source| CliError::Promp {
                option: "--via".into(),
                value: text.clone(),
                source,
            })?;
        via_points.push(via);
    }
    if let Some(text) = goal {
        let numbers = parse_numbers("--goal", text)?;
        let via = model
            .via_point(1.0, &numbers, via_noise)
            .and_then(|v| {
                v.validate(via_points.len(), model.promp().dims())
                    .map(|()| v)
            })
            .map_err(|source| CliError::Promp {
                option: "--goal".into(),
                value: text.into(),
                source,
            })?;
        via_points.push(via);
    }
    if let Some(k) = outlier_sigmas {
        let report = model
            .promp()
            .map_outlier_via_points(&via_points, k)
            .map_err(|source| CliError::Promp {
                option: "--outlier-sigmas".into(),
                value: k.to_string(),
                source,
            })?;
        let moved = report.moved.iter().filter(|m| **m).count();
        eprintln!(
            "outlier check: {moved} of {} via-points mapped onto the {k}-σ ellipsoid",
            via_points.len()
        );
        via_points = report.via_points;
    }
    let samples = samples.unwrap_or(model.promp().mean_length());
    if samples < 2 {
        return Err(CliError::argument(
            "--samples",
            samples,
            "must be at least 2",
        ));
    }
    let posterior = model
        .condition_on_via_points(&via_points)
        .map_err(|source| DataError::Promp {
            path: model_path.to_owned(),
            source,
        })?;
    write_atomically(
        out,
        trajectory_csv(&posterior, &linspace_phases(samples)).as_bytes(),
    )?;
    println!(
        "wrote {}: {samples} samples conditioned on {} via-points",
        out.display(),
        via_points.len()
    );
    Ok(())
}
