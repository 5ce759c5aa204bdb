//! `teleassist recognize`: which model an observed prefix belongs to (paper eq. 4, likelihood,
//! posterior).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use teleassist::promp::io::{SavedModel, load_model, read_observations_csv};
use teleassist::promp::recognize::{
    DEFAULT_AMBIGUITY_MARGIN, DEFAULT_RECOGNITION_VARIANCE, recognize_each,
};
use teleassist::promp::{
    DataError, Decision, MotionStartDetector, ObservedPrefix, ProMP, RecognitionOptions,
    ValueLayout,
};

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    #[arg(required = true)]
    models: Vec<PathBuf>,
    /// Observations, in the layout the models were trained from, from motion start.
    #[arg(long)]
    obs: PathBuf,
    /// Seconds between observation rows (default: the first model's sample period).
    #[arg(long)]
    obs_period: Option<f64>,
    /// Observation noise variance of the likelihood.
    #[arg(long, default_value_t = DEFAULT_RECOGNITION_VARIANCE)]
    variance: f64,
    /// Minimum log posterior ratio of the best two models for a decision.
    #[arg(long, default_value_t = DEFAULT_AMBIGUITY_MARGIN)]
    margin: f64,
    /// Speed factor of the ProMP timing.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Drop the rows before motion start (displacement > 0.04 m; pose layouts only).
    #[arg(long)]
    detect_start: bool,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    recognize(
        &args.models,
        &args.obs,
        args.obs_period,
        args.variance,
        args.margin,
        args.speed,
        args.detect_start,
    )
}

fn recognize(
    model_paths: &[PathBuf],
    obs: &Path,
    obs_period: Option<f64>,
    variance: f64,
    margin: f64,
    speed: f64,
    detect_start: bool,
) -> Result<(), CliError> {
    let saved: Vec<SavedModel> = model_paths
        .iter()
        .map(|p| load_model(p))
        .collect::<Result<_, _>>()?;
    let period = obs_period.unwrap_or(saved[0].model.promp().sample_period());
    if !(period.is_finite() && period > 0.0) {
        return Err(CliError::argument(
            "--obs-period",
            period,
            "must be positive",
        ));
    }
    let mut prefixes = Vec::with_capacity(saved.len());
    for (path, s) in model_paths.iter().zip(&saved) {
        let mut values = read_observations_csv(obs, s.demo_layout)?;
        if detect_start {
            if s.model.layout() != ValueLayout::Pose {
                return Err(CliError::argument(
                    "--detect-start",
                    path.display(),
                    "motion start needs a pose model",
                ));
            }
            let positions: Vec<Vector3<f64>> = (0..values.nrows())
                .map(|t| Vector3::new(values[(t, 0)], values[(t, 1)], values[(t, 2)]))
                .collect();
            let start = MotionStartDetector::default()
                .first_moving_sample(&positions, period)
                .ok_or_else(|| {
                    CliError::argument(
                        "--obs",
                        obs.display(),
                        "the hand never moves 0.04 m from its first position",
                    )
                })?;
            values = values.rows(start, values.nrows() - start).into_owned();
        }
        let learned = s
            .model
            .to_learned_rows(&values)
            .map_err(|source| DataError::Promp {
                path: obs.to_owned(),
                source,
            })?;
        prefixes.push(ObservedPrefix::uniform(learned, period));
    }
    let pairs: Vec<(&ProMP, &ObservedPrefix)> = saved
        .iter()
        .zip(&prefixes)
        .map(|(s, p)| (s.model.promp(), p))
        .collect();
    let options = RecognitionOptions {
        observation_variance: variance,
        ambiguity_margin: margin,
        speed,
    };
    let result = recognize_each(&pairs, &options).map_err(|source| DataError::Promp {
        path: obs.to_owned(),
        source,
    })?;
    println!(
        "{:<40} {:>14} {:>16} {:>10}",
        "model", "eq4_distance", "log_likelihood", "posterior"
    );
    for (path, score) in model_paths.iter().zip(&result.scores) {
        println!(
            "{:<40} {:>14.6} {:>16.3} {:>10.6}",
            path.display().to_string(),
            score.distance,
            score.log_likelihood,
            score.posterior
        );
    }
    println!(
        "nearest mean (eq. 4): {}",
        model_paths[result.nearest_mean].display()
    );
    match result.decision {
        Decision::Task(k) => println!("decision: {}", model_paths[k].display()),
        Decision::Ambiguous { best, runner_up } => println!(
            "decision: ambiguous ({} vs {})",
            model_paths[best].display(),
            model_paths[runner_up].display()
        ),
    }
    Ok(())
}
