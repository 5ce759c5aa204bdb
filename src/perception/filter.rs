//! First-order smoothing of a pose estimate (DESIGN §5.2: "a filter smooths it").
//!
//! The continuous filter `ẋ = (z − x) / τ`, discretized exactly for a measurement held over
//! one camera period `Δt` (zero-order hold), is the exponential moving average
//!
//! ```text
//! α = 1 − exp(−Δt / τ)          (α = 1, no smoothing, for τ = 0)
//! p_k = p_{k−1} + α (z_k − p_{k−1})                    positions: lerp
//! R_k = R_{k−1} · exp(α · log(R_{k−1}⁻¹ Z_k))            orientations: slerp, via crate::pose
//! ```
//!
//! For white measurement noise of variance σ² around a fixed pose, the stationary variance
//! of the output is `σ² α / (2 − α)` (the sum of the geometric series `α² Σ (1−α)^{2i}`); for
//! orientations this holds to first order in σ. The first measurement after a reset initializes
//! the state.

use nalgebra::{Translation3, UnitQuaternion};

use crate::pose::{Pose, so3_exp, so3_log};

/// Exponential smoothing on SE(3), position and orientation separately.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFilter {
    alpha: f64,
    state: Option<Pose>,
}

impl PoseFilter {
    /// A filter with time constant `time_constant_s` (≥ 0) updated every `period_s` (> 0).
    pub fn new(time_constant_s: f64, period_s: f64) -> Self {
        let alpha = if time_constant_s > 0.0 {
            1.0 - (-period_s / time_constant_s).exp()
        } else {
            1.0
        };
        Self { alpha, state: None }
    }

    /// The smoothing factor `α` in (0, 1].
    pub fn smoothing_factor(&self) -> f64 {
        self.alpha
    }

    /// The stationary variance ratio `α / (2 − α)` of output to white input noise.
    pub fn stationary_variance_ratio(&self) -> f64 {
        self.alpha / (2.0 - self.alpha)
    }

    /// Feeds one measurement and returns the new filtered pose.
    pub fn filter(&mut self, measurement: &Pose) -> Pose {
        let next = match &self.state {
            None => *measurement,
            Some(x) => {
                let p = x.translation.vector
                    + self.alpha * (measurement.translation.vector - x.translation.vector);
                let step = so3_log(&(x.rotation.inverse() * measurement.rotation));
                // Renormalized so that float drift cannot accumulate over a long trial.
                let r = UnitQuaternion::new_normalize(
                    (x.rotation * so3_exp(&(self.alpha * step))).into_inner(),
                );
                Pose::from_parts(Translation3::from(p), r)
            }
        };
        self.state = Some(next);
        next
    }

    /// Forgets the state; the next measurement initializes it.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// The current filtered pose, if any measurement arrived since the last reset.
    pub fn state(&self) -> Option<&Pose> {
        self.state.as_ref()
    }
}
