//! Estimating the user's speed from an observed prefix (beyond the paper, its §IV future work):
//! the speed factor under which the prefix is most likely ([`log_likelihood`]), so that the
//! generated motion follows the user's pace. Timing at a given speed is [`super::phase`]'s.

use super::error::PrompError;
use super::model::ProMP;
use super::phase::ObservedPrefix;
use super::recognize::log_likelihood;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::promp::phase::{observation_count, phases_at_times, samples_at_speed};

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
}
