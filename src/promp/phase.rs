//! Timing: motion-start detection, the number of observations `n_obs`, the phase of an
//! observation (paper §II-C: each ProMP timed to its mean duration), time modulation by a speed
//! factor, and estimation of the user's speed from an observed prefix (beyond the paper, its
//! §IV future work).

use nalgebra::{DMatrix, Vector3};

use super::error::PrompError;
use super::model::ProMP;
use super::recognize::log_likelihood;

/// IHMC's motion-start threshold: displacement of the end effector from its first observed
/// position, metres.
pub const DEFAULT_START_DISPLACEMENT: f64 = 0.04;

/// `n_obs` as a fraction of the mean demonstration length (paper: a fourth to a third).
pub const DEFAULT_OBSERVATION_FRACTION: f64 = 1.0 / 3.0;

/// Observations of a trajectory: `values` is `T × n` (one sample per row, in the ProMP's
/// learned space) and `times[t]` the seconds since motion start of row `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservedPrefix {
    /// Seconds since motion start of each row.
    pub times: Vec<f64>,
    /// `T × n` observed values.
    pub values: DMatrix<f64>,
}

impl ObservedPrefix {
    /// Rows sampled every `sample_period` seconds from motion start (`t_j = j · period`).
    pub fn uniform(values: DMatrix<f64>, sample_period: f64) -> Self {
        let times = (0..values.nrows())
            .map(|j| j as f64 * sample_period)
            .collect();
        Self { times, values }
    }

    /// Number of observations.
    pub fn len(&self) -> usize {
        self.values.nrows()
    }

    /// Whether there are no observations.
    pub fn is_empty(&self) -> bool {
        self.values.nrows() == 0
    }

    /// Checks lengths, finiteness and non-negative times.
    pub fn validate(&self, dims: usize) -> Result<(), PrompError> {
        let invalid = |reason: String| {
            Err(PrompError::InvalidArgument {
                what: "observed prefix".into(),
                reason,
            })
        };
        if self.is_empty() {
            return invalid("no observations".into());
        }
        if self.times.len() != self.values.nrows() {
            return invalid(format!(
                "{} times for {} samples",
                self.times.len(),
                self.values.nrows()
            ));
        }
        if self.values.ncols() != dims {
            return invalid(format!(
                "{} dimensions, the ProMP has {dims}",
                self.values.ncols()
            ));
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            return invalid("non-finite value".into());
        }
        if self.times.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
            return invalid("times must be finite and ≥ 0".into());
        }
        Ok(())
    }
}

/// The phase of each observation time for a ProMP lasting `duration` seconds at speed factor
/// 1, played `speed` times faster: `z = clamp(speed · t / duration, 0, 1)`.
pub fn phases_at_times(times: &[f64], duration: f64, speed: f64) -> Vec<f64> {
    times
        .iter()
        .map(|t| (speed * t / duration).clamp(0.0, 1.0))
        .collect()
}

/// `n_obs = max(1, round(fraction · mean_length))`.
pub fn observation_count(mean_length: usize, fraction: f64) -> usize {
    ((fraction * mean_length as f64).round() as usize).max(1)
}

/// Motion start: the first sample whose position is farther than `displacement_threshold`
/// from the first observed one and, if a velocity threshold is set, whose backward-difference
/// speed exceeds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionStartDetector {
    /// Metres from the first observed position.
    pub displacement_threshold: f64,
    /// Optional minimum speed, metres per second.
    pub velocity_threshold: Option<f64>,
}

impl Default for MotionStartDetector {
    fn default() -> Self {
        Self {
            displacement_threshold: DEFAULT_START_DISPLACEMENT,
            velocity_threshold: None,
        }
    }
}

impl MotionStartDetector {
    /// Index of the first moving sample, or `None` if the hand never moves enough.
    pub fn first_moving_sample(
        &self,
        positions: &[Vector3<f64>],
        sample_period: f64,
    ) -> Option<usize> {
        let origin = positions.first()?;
        (1..positions.len()).find(|&i| {
            let displaced = (positions[i] - origin).norm() > self.displacement_threshold;
            let fast = self
                .velocity_threshold
                .is_none_or(|v| (positions[i] - positions[i - 1]).norm() / sample_period > v);
            displaced && fast
        })
    }
}

/// Search range of [`estimate_speed`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSearch {
    /// Slowest speed factor considered (1 = the demonstrated mean pace).
    pub min_speed: f64,
    /// Fastest speed factor considered.
    pub max_speed: f64,
    /// Log-spaced grid points before the golden-section refinement.
    pub grid_points: usize,
    /// Observation noise variance per coordinate in the likelihood.
    pub observation_variance: f64,
}

impl Default for SpeedSearch {
    fn default() -> Self {
        Self {
            min_speed: 0.5,
            max_speed: 2.0,
            grid_points: 25,
            observation_variance: 1e-4,
        }
    }
}

/// The speed factor that best explains an observed prefix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedEstimate {
    /// Speed factor (1 = the demonstrated mean pace).
    pub speed: f64,
    /// Log-likelihood of the prefix at that speed.
    pub log_likelihood: f64,
}

/// Maximum-likelihood speed factor `s` of an observed prefix: the observations at times `t`
/// are taken at phases `s·t / mean_duration` and scored by [`log_likelihood`]. A log-spaced
/// grid over `[min_speed, max_speed]` brackets the optimum, which golden-section search then
/// refines (the likelihood is smooth in `s` but not necessarily unimodal over a wide range).
pub fn estimate_speed(
    promp: &ProMP,
    prefix: &ObservedPrefix,
    search: &SpeedSearch,
) -> Result<SpeedEstimate, PrompError> {
    if !(search.min_speed > 0.0
        && search.max_speed >= search.min_speed
        && search.max_speed.is_finite()
        && search.grid_points >= 2)
    {
        return Err(PrompError::InvalidArgument {
            what: "speed search".into(),
            reason: "needs 0 < min_speed ≤ max_speed and at least 2 grid points".into(),
        });
    }
    let score = |s: f64| log_likelihood(promp, prefix, search.observation_variance, s);
    let (lo, hi) = (search.min_speed.ln(), search.max_speed.ln());
    let grid: Vec<f64> = (0..search.grid_points)
        .map(|k| lo + (hi - lo) * k as f64 / (search.grid_points - 1) as f64)
        .collect();
    let mut best = (0, f64::NEG_INFINITY);
    for (k, &x) in grid.iter().enumerate() {
        let value = score(x.exp())?;
        if value > best.1 {
            best = (k, value);
        }
    }
    let mut a = grid[best.0.saturating_sub(1)];
    let mut b = grid[(best.0 + 1).min(grid.len() - 1)];
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut fc, mut fd) = (score(c.exp())?, score(d.exp())?);
    for _ in 0..40 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - ratio * (b - a);
            fc = score(c.exp())?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + ratio * (b - a);
            fd = score(d.exp())?;
        }
    }
    let (x, value) = if fc > fd { (c, fc) } else { (d, fd) };
    let (speed, log_likelihood) = if value >= best.1 {
        (x.exp(), value)
    } else {
        (grid[best.0].exp(), best.1)
    };
    Ok(SpeedEstimate {
        speed,
        log_likelihood,
    })
}

/// Number of samples of the ProMP replayed at `speed` with its own sample period:
/// `round((mean_length − 1) / speed) + 1`.
pub fn samples_at_speed(promp: &ProMP, speed: f64) -> usize {
    ((promp.mean_length() - 1) as f64 / speed).round() as usize + 1
}

/// Mean trajectory replayed at speed factor `speed` with the ProMP's sample period:
/// [`samples_at_speed`] rows at phases `linspace(0, 1, ·)`, i.e. lasting
/// `mean_duration / speed` seconds (up to rounding to whole samples).
pub fn modulated_mean_trajectory(promp: &ProMP, speed: f64) -> Result<DMatrix<f64>, PrompError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(PrompError::InvalidArgument {
            what: "speed factor".into(),
            reason: format!("{speed} must be finite and positive"),
        });
    }
    let samples = samples_at_speed(promp, speed).max(2);
    Ok(promp.mean_trajectory(&super::model::linspace_phases(samples)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_starts_after_four_centimetres() {
        let positions: Vec<Vector3<f64>> = (0..10)
            .map(|i| Vector3::new(0.01 * i as f64, 0.0, 0.0))
            .collect();
        let detector = MotionStartDetector::default();
        assert_eq!(detector.first_moving_sample(&positions, 0.1), Some(5));
        let slow = MotionStartDetector {
            velocity_threshold: Some(0.2),
            ..detector
        };
        assert_eq!(slow.first_moving_sample(&positions, 0.1), None);
    }

    #[test]
    fn speed_of_a_time_scaled_mean_is_recovered() {
        use crate::promp::model::LearnOptions;
        use crate::promp::synthetic::{ReachSpec, reach_demonstrations};
        use crate::promp::{PoseProMP, ValueLayout};
        use rand::SeedableRng;

        let spec = ReachSpec::default();
        let demos = reach_demonstrations(&spec, &mut rand_chacha::ChaCha8Rng::seed_from_u64(5));
        let options = LearnOptions {
            sample_period: spec.sample_period,
            ..LearnOptions::default()
        };
        let model = PoseProMP::learn(ValueLayout::Pose, &demos, &options)
            .unwrap()
            .model;
        let promp = model.promp();
        for speed in [0.7, 1.0, 1.3, 1.8] {
            let observed = observation_count(samples_at_speed(promp, speed), 0.4);
            let times: Vec<f64> = (0..observed)
                .map(|j| j as f64 * promp.sample_period())
                .collect();
            let phases = phases_at_times(&times, promp.mean_duration(), speed);
            let prefix = ObservedPrefix {
                values: promp.mean_trajectory(&phases),
                times,
            };
            let estimate = estimate_speed(promp, &prefix, &SpeedSearch::default()).unwrap();
            assert!(
                (estimate.speed / speed - 1.0).abs() < 0.02,
                "speed {speed}: estimated {}",
                estimate.speed
            );
        }
    }

    #[test]
    fn faster_replay_has_fewer_samples_and_the_same_end_points() {
        use crate::promp::model::LearnOptions;
        let demos: Vec<DMatrix<f64>> = (0..3)
            .map(|k| DMatrix::from_fn(41, 1, |t, _| (t as f64 / 40.0).powi(2) + 0.01 * k as f64))
            .collect();
        let promp = ProMP::learn(&demos, &LearnOptions::default())
            .unwrap()
            .promp;
        let normal = modulated_mean_trajectory(&promp, 1.0).unwrap();
        let fast = modulated_mean_trajectory(&promp, 2.0).unwrap();
        assert_eq!(normal.nrows(), 41);
        assert_eq!(fast.nrows(), 21);
        assert_eq!(fast[(0, 0)], normal[(0, 0)]);
        assert_eq!(fast[(20, 0)], normal[(40, 0)]);
        assert!(modulated_mean_trajectory(&promp, 0.0).is_err());
    }

    #[test]
    fn observation_count_is_a_third_by_default() {
        assert_eq!(observation_count(48, DEFAULT_OBSERVATION_FRACTION), 16);
        assert_eq!(observation_count(1, 0.1), 1);
    }
}
