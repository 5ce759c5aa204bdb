//! Recognizing which of `K` ProMPs an observed prefix belongs to (paper eq. 4), with the
//! log-likelihood of the prefix under each ProMP and a posterior over tasks.
//!
//! Timing (paper §II-C): an observation `t` seconds after motion start sits at phase
//! `t / mean_duration` of each ProMP (times a speed factor, 1 by default).

use nalgebra::{DMatrix, DVector};

use super::condition::{NoiseWhitening, solve_regularized_least_squares, whiten_rows};
use super::error::PrompError;
use super::model::ProMP;
use super::phase::{ObservedPrefix, phases_at_times};
use super::pose::PoseProMP;

/// Default observation noise variance per coordinate in the likelihood (1 cm standard
/// deviation for positions).
pub const DEFAULT_RECOGNITION_VARIANCE: f64 = 1e-4;

/// Default ambiguity margin: the log posterior ratio of the best two tasks below which the
/// decision is "ambiguous" (`ln 10`: the best task must be ten times as probable).
pub const DEFAULT_AMBIGUITY_MARGIN: f64 = std::f64::consts::LN_10;

/// Paper eq. 4 for one ProMP: `Σ_t ‖y(t) − Φ_t μ_w‖` (Euclidean norm per sample, not squared).
pub fn eq4_distance(promp: &ProMP, prefix: &ObservedPrefix, speed: f64) -> Result<f64, PrompError> {
    prefix.validate(promp.dims())?;
    validate_speed(speed)?;
    let phases = phases_at_times(&prefix.times, promp.mean_duration(), speed);
    let mean = promp.mean_trajectory(&phases);
    Ok((0..prefix.len())
        .map(|t| (prefix.values.row(t) - mean.row(t)).norm())
        .sum())
}

/// Log-density of the stacked prefix under the ProMP's predictive Gaussian
/// `N(H μ_w, H Σ_w Hᵀ + σ² I)` (the joint over all observed samples, not a product of
/// per-sample marginals). Needs `σ² > 0`.
pub fn log_likelihood(
    promp: &ProMP,
    prefix: &ObservedPrefix,
    observation_variance: f64,
    speed: f64,
) -> Result<f64, PrompError> {
    prefix.validate(promp.dims())?;
    validate_speed(speed)?;
    if !(observation_variance.is_finite() && observation_variance > 0.0) {
        return Err(PrompError::InvalidArgument {
            what: "observation variance".into(),
            reason: format!("{observation_variance} must be finite and positive"),
        });
    }
    let phases = phases_at_times(&prefix.times, promp.mean_duration(), speed);
    let n = promp.dims();
    let p = (prefix.len() * n) as f64;
    let normalization = p * (2.0 * std::f64::consts::PI).ln();
    if let Some(factor) = promp.weight_covariance_factor() {
        // S = G Gᵀ + σ² I with G = H U: eᵀ S⁻¹ e and ln det S = p ln σ² + 2 Σ ln |T_ii| from the
        // QR of [G/σ, e/σ; I, 0] (see condition::FactoredUpdate), O(p r²) instead of O(p³).
        let k = prefix.len();
        let phi = promp.basis().phi(&phases);
        let mut system = promp.factored_system(factor, &phi, |d, t| prefix.values[(t, d)]);
        let whitening = vec![NoiseWhitening::Scale(1.0 / observation_variance.sqrt()); k];
        whiten_rows(&mut system, &whitening, n, k);
        let update = solve_regularized_least_squares(system, factor.ncols());
        if update.is_finite() {
            let log_det = p * observation_variance.ln()
                + update
                    .triangle
                    .diagonal()
                    .iter()
                    .map(|t| 2.0 * t.abs().ln())
                    .sum::<f64>();
            return Ok(-0.5 * (update.residual_squared + log_det + normalization));
        }
    }
    let (mean, mut covariance) = promp.predictive_distribution(&phases);
    for i in 0..covariance.nrows() {
        covariance[(i, i)] += observation_variance;
    }
    let observed = DVector::from_fn(prefix.len() * n, |k, _| prefix.values[(k / n, k % n)]);
    let cholesky = covariance
        .cholesky()
        .ok_or_else(|| PrompError::NotPositiveDefinite {
            what: "predictive covariance of the observations".into(),
        })?;
    let mut whitened = observed - mean;
    if !cholesky.l_dirty().solve_lower_triangular_mut(&mut whitened) {
        return Err(PrompError::NotPositiveDefinite {
            what: "predictive covariance of the observations".into(),
        });
    }
    let log_det: f64 = cholesky
        .l_dirty()
        .diagonal()
        .iter()
        .map(|d| 2.0 * d.ln())
        .sum();
    Ok(-0.5 * (whitened.norm_squared() + log_det + normalization))
}

fn validate_speed(speed: f64) -> Result<(), PrompError> {
    if speed.is_finite() && speed > 0.0 {
        Ok(())
    } else {
        Err(PrompError::InvalidArgument {
            what: "speed factor".into(),
            reason: format!("{speed} must be finite and positive"),
        })
    }
}

/// Parameters of [`recognize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecognitionOptions {
    /// `σ²` of [`log_likelihood`].
    pub observation_variance: f64,
    /// Minimum `ln(P(best) / P(second))` (equivalently the log-likelihood gap, the prior being
    /// uniform) for a decision; below it the outcome is [`Decision::Ambiguous`].
    pub ambiguity_margin: f64,
    /// Speed factor applied to every ProMP's timing.
    pub speed: f64,
}

impl Default for RecognitionOptions {
    fn default() -> Self {
        Self {
            observation_variance: DEFAULT_RECOGNITION_VARIANCE,
            ambiguity_margin: DEFAULT_AMBIGUITY_MARGIN,
            speed: 1.0,
        }
    }
}

/// Scores of one candidate ProMP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskScore {
    /// Paper eq. 4 distance.
    pub distance: f64,
    /// [`log_likelihood`] of the prefix.
    pub log_likelihood: f64,
    /// Posterior probability with a uniform prior over the candidates.
    pub posterior: f64,
}

/// Outcome of [`recognize`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// The task with the highest posterior, clear by the margin.
    Task(usize),
    /// The best two tasks are within the margin.
    Ambiguous {
        /// Highest posterior.
        best: usize,
        /// Second highest.
        runner_up: usize,
    },
}

/// Scores and decision over the candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct Recognition {
    /// Scores, in candidate order.
    pub scores: Vec<TaskScore>,
    /// `argmin_k` of the eq. 4 distance: the paper's choice.
    pub nearest_mean: usize,
    /// Decision on the posterior, with the ambiguity margin.
    pub decision: Decision,
}

/// Scores every candidate on the prefix (eq. 4 distance, log-likelihood, posterior) and
/// decides. All candidates must have the prefix's dimension.
pub fn recognize(
    candidates: &[&ProMP],
    prefix: &ObservedPrefix,
    options: &RecognitionOptions,
) -> Result<Recognition, PrompError> {
    let pairs: Vec<(&ProMP, &ObservedPrefix)> = candidates.iter().map(|c| (*c, prefix)).collect();
    recognize_each(&pairs, options)
}

/// [`recognize`] when each candidate sees the observations in its own learned space (pose
/// ProMPs with different reference orientations): one prefix per candidate.
pub fn recognize_each(
    candidates: &[(&ProMP, &ObservedPrefix)],
    options: &RecognitionOptions,
) -> Result<Recognition, PrompError> {
    let timed: Vec<(&ProMP, &ObservedPrefix, f64)> = candidates
        .iter()
        .map(|&(promp, prefix)| (promp, prefix, options.speed))
        .collect();
    recognize_each_at_speeds(&timed, options)
}

/// [`recognize_each`] with each candidate timed at its own speed factor (e.g. the pace that
/// explains the prefix best under that candidate, [`crate::promp::speed::estimate_speed`]):
/// the comparison is then between tasks, not between paces. `options.speed` is ignored.
pub fn recognize_each_at_speeds(
    candidates: &[(&ProMP, &ObservedPrefix, f64)],
    options: &RecognitionOptions,
) -> Result<Recognition, PrompError> {
    if candidates.is_empty() {
        return Err(PrompError::InvalidArgument {
            what: "candidates".into(),
            reason: "no ProMP to recognize among".into(),
        });
    }
    if !(options.ambiguity_margin.is_finite() && options.ambiguity_margin >= 0.0) {
        return Err(PrompError::InvalidArgument {
            what: "ambiguity margin".into(),
            reason: format!("{} must be finite and ≥ 0", options.ambiguity_margin),
        });
    }
    let mut scores = Vec::with_capacity(candidates.len());
    for &(promp, prefix, speed) in candidates {
        scores.push(TaskScore {
            distance: eq4_distance(promp, prefix, speed)?,
            log_likelihood: log_likelihood(promp, prefix, options.observation_variance, speed)?,
            posterior: 0.0,
        });
    }
    // Softmax of the log-likelihoods (uniform prior), shifted by the maximum.
    let max = scores
        .iter()
        .map(|s| s.log_likelihood)
        .fold(f64::NEG_INFINITY, f64::max);
    let total: f64 = scores.iter().map(|s| (s.log_likelihood - max).exp()).sum();
    for s in &mut scores {
        s.posterior = (s.log_likelihood - max).exp() / total;
    }
    let nearest_mean = (0..scores.len())
        .min_by(|&a, &b| scores[a].distance.total_cmp(&scores[b].distance))
        .unwrap_or(0);
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| {
        scores[b]
            .log_likelihood
            .total_cmp(&scores[a].log_likelihood)
    });
    let best = order[0];
    let decision = match order.get(1) {
        Some(&runner_up)
            if scores[best].log_likelihood - scores[runner_up].log_likelihood
                < options.ambiguity_margin =>
        {
            Decision::Ambiguous { best, runner_up }
        }
        _ => Decision::Task(best),
    };
    Ok(Recognition {
        scores,
        nearest_mean,
        decision,
    })
}

/// [`recognize_each`] for pose ProMPs, with the observations given in each model's layout
/// (`T × value_width`, rows every `sample_period` seconds from motion start).
pub fn recognize_in_layout(
    models: &[&PoseProMP],
    values: &DMatrix<f64>,
    sample_period: f64,
    options: &RecognitionOptions,
) -> Result<Recognition, PrompError> {
    let prefixes: Vec<ObservedPrefix> = models
        .iter()
        .map(|m| {
            Ok(ObservedPrefix::uniform(
                m.to_learned_rows(values)?,
                sample_period,
            ))
        })
        .collect::<Result<_, PrompError>>()?;
    let pairs: Vec<(&ProMP, &ObservedPrefix)> = models
        .iter()
        .zip(&prefixes)
        .map(|(m, p)| (m.promp(), p))
        .collect();
    recognize_each(&pairs, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::promp::model::{LearnOptions, linspace_phases};

    fn task(offset: f64) -> ProMP {
        let demos: Vec<DMatrix<f64>> = (0..4)
            .map(|k| {
                DMatrix::from_fn(30, 1, |t, _| {
                    offset + (t as f64 / 29.0) * (1.0 + 0.05 * k as f64)
                })
            })
            .collect();
        ProMP::learn(&demos, &LearnOptions::default())
            .unwrap()
            .promp
    }

    #[test]
    fn identical_candidates_are_ambiguous() {
        let a = task(0.0);
        let values = a
            .mean_trajectory(&linspace_phases(30))
            .rows(0, 10)
            .into_owned();
        let prefix = ObservedPrefix::uniform(values, a.sample_period());
        let result = recognize(&[&a, &a.clone()], &prefix, &RecognitionOptions::default()).unwrap();
        assert!(matches!(result.decision, Decision::Ambiguous { .. }));
        assert!((result.scores[0].posterior - 0.5).abs() < 1e-12);
    }

    #[test]
    fn distinct_candidates_are_told_apart() {
        let (a, b) = (task(0.0), task(0.5));
        let values = b
            .mean_trajectory(&linspace_phases(30))
            .rows(0, 10)
            .into_owned();
        let prefix = ObservedPrefix::uniform(values, b.sample_period());
        let result = recognize(&[&a, &b], &prefix, &RecognitionOptions::default()).unwrap();
        assert_eq!(result.decision, Decision::Task(1));
        assert_eq!(result.nearest_mean, 1);
        assert!(result.scores[1].distance < 1e-6);
    }
}
