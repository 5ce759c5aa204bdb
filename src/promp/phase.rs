//! Timing: motion-start detection, the number of observations `n_obs`, the observed prefix and
//! the phase of each observation (paper §II-C: each ProMP timed to its mean duration), and time
//! modulation by a speed factor. Estimating that factor from a prefix is `speed.rs`'s.

use nalgebra::{DMatrix, Vector3};

use super::error::PrompError;
use super::model::ProMP;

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
