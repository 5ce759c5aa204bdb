//! The operator's motor model (DESIGN §7): an intended reach from the hand's pose to a goal
//! becomes the controller poses a VR tracker reports at [`TRACKER_RATE_HZ`].
//!
//! A reach is planned as a minimum-jerk move ([`MinimumJerkPose`], Flash & Hogan 1985) whose
//! duration follows Fitts' law `MT = a + b log₂(D/W + 1)` (D the translational distance to the
//! goal, W the target's width; a turn in place takes the intercept `a`, and the orientation
//! follows the position's profile over the same time), unless that would be faster than the
//! operator's teleoperation peak speed: an operator who watches a robot follow its hand moves
//! no faster than the robot can (`MT ≥ 1.875·D/v_peak`). Four independent noise sources are then layered on, each per axis:
//!
//! 1. **Constant noise** (aim): the move heads for the goal offset by `N(0, σ_c²)` in position
//!    and `exp(N(0, σ_r²))` in orientation, drawn once per reach; the plan starts and ends at
//!    rest as a minimum-jerk move must, and the endpoint scatter is exactly `σ_c`.
//! 2. **Signal-dependent noise** (Harris & Wolpert 1998): a path deviation of SD `k·|v(t)|`,
//!    `v` the planned speed (and `k·|ω(t)|` in orientation): `k|v| z(t)` with `z` a
//!    unit-variance Ornstein–Uhlenbeck process of correlation time `τ`, exactly discretized
//!    at the tracker rate (`z ← ρ z + √(1−ρ²) ε`, `ρ = exp(−Δt/τ)`, stationary from the first
//!    sample), so the deviation is smooth, zero at rest and largest at peak speed.
//! 3. **Physiological tremor**: a sinusoid `A sin(2π f t + φ)` per axis, the frequency and
//!    amplitude the operator's, the phases drawn per reach (position only).
//! 4. **Tracking jitter**: white Gaussian noise on every tracked sample, in position and
//!    orientation.
//!
//! Draw order is fixed (per reach: 3 + 3 aim normals, 3 tremor phases; per sample: 12
//! normals), whatever the parameter values, so seeded streams stay aligned when a noise source
//! is switched off. Building a reach into an existing [`TrackedReach`] reuses its buffer.

use std::f64::consts::TAU;

use nalgebra::Vector3;
use rand::Rng;

use super::profile::{MotorParams, OperatorParams, TrackingParams};
use crate::control::MinimumJerkPose;
use crate::pose::{Pose, interpolate_pose, pose_from_parts, so3_exp};
use crate::random::{standard_normal, uniform};

/// Rate of the tracked controller poses, Hz (HTC Vive and Meta Quest report controller poses
/// at the display's 90 Hz).
pub const TRACKER_RATE_HZ: f64 = 90.0;

/// Peak over mean speed of a minimum-jerk move (`max ṡ = 15/8`).
pub const PEAK_TO_MEAN_SPEED: f64 = 1.875;
/// A turn of the hand counts as this much travel per radian for the peak-speed limit, m.
pub const HAND_RADIUS_M: f64 = 0.1;
/// Longest reach the model plans, s: a Fitts duration beyond it means a degenerate target
/// width, not a movement.
pub const MAX_REACH_DURATION_S: f64 = 600.0;

/// A reach that cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    #[error("target width {0} m is not a positive finite number")]
    TargetWidth(f64),
    #[error("start or goal pose is not finite")]
    NonFinitePose,
    #[error("Fitts duration {0} s exceeds {MAX_REACH_DURATION_S} s")]
    TooLong(f64),
}

/// One tracked controller pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedSample {
    /// Time since the reach began, s (a multiple of 1 / [`TRACKER_RATE_HZ`]).
    pub time_s: f64,
    pub pose: Pose,
}

/// The tracked poses of one reach, from its start to the first sample at or after its end.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedReach {
    /// The minimum-jerk plan toward the aimed (noisy) goal.
    aimed: MinimumJerkPose,
    samples: Vec<TrackedSample>,
}

impl Default for TrackedReach {
    fn default() -> Self {
        TrackedReach {
            aimed: MinimumJerkPose {
                start: Pose::identity(),
                end: Pose::identity(),
                duration: 0.0,
            },
            samples: Vec::new(),
        }
    }
}

impl TrackedReach {
    /// The Fitts duration of the reach, s.
    pub fn duration_s(&self) -> f64 {
        self.aimed.duration
    }

    /// The goal the operator actually aimed at (the goal plus the constant noise).
    pub fn aimed_goal(&self) -> &Pose {
        &self.aimed.end
    }

    /// The tracked samples, `k / TRACKER_RATE_HZ` apart, the last at or after the end.
    pub fn samples(&self) -> &[TrackedSample] {
        &self.samples
    }

    /// The latest tracked pose at time `t` s (zero-order hold, as a tracker delivers): the first
    /// sample before the start, the last one after the end. A buffer never reached into holds
    /// the identity.
    pub fn pose_at(&self, t: f64) -> Pose {
        let index = if t > 0.0 {
            // A tick's time is a multiple of the period up to rounding; 1e-9 keeps it on its own
            // sample.
            ((t * TRACKER_RATE_HZ + 1e-9).floor() as usize)
                .min(self.samples.len().saturating_sub(1))
        } else {
            0
        };
        self.samples.get(index).map_or(self.aimed.start, |s| s.pose)
    }
}

impl TrackedReach {
    /// The tracked pose at `t` s interpolated between the two samples around it, as a
    /// teleoperation pipeline upsamples the 90 Hz tracker to its control rate (one tracker
    /// period of latency: the sample after `t` must have arrived). Held at the ends.
    pub fn interpolated_pose_at(&self, t: f64) -> Pose {
        let (Some(first), Some(last)) = (self.samples.first(), self.samples.last()) else {
            return self.aimed.start;
        };
        let x = t * TRACKER_RATE_HZ;
        if x <= 0.0 {
            return first.pose;
        }
        let k = x.floor() as usize;
        if k + 1 >= self.samples.len() {
            return last.pose;
        }
        interpolate_pose(
            &self.samples[k].pose,
            &self.samples[k + 1].pose,
            x - k as f64,
        )
    }
}

/// Three independent standard normal draws, x then y then z.
fn normal3(rng: &mut impl Rng) -> Vector3<f64> {
    Vector3::new(
        standard_normal(rng),
        standard_normal(rng),
        standard_normal(rng),
    )
}

/// One operator's motor and tracking parameters, ready to produce reaches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorModel {
    pub motor: MotorParams,
    pub tracking: TrackingParams,
}

impl MotorModel {
    pub fn new(motor: MotorParams, tracking: TrackingParams) -> Self {
        MotorModel { motor, tracking }
    }

    pub fn of_operator(operator: &OperatorParams) -> Self {
        MotorModel::new(operator.motor, operator.tracking)
    }

    /// Fitts' law movement time `a + b log₂(D/W + 1)` for distance `D` and target width `W`, m.
    pub fn fitts_duration_s(&self, distance_m: f64, target_width_m: f64) -> f64 {
        self.motor.fitts_intercept_s
            + self.motor.fitts_slope_s_per_bit * (distance_m / target_width_m + 1.0).log2()
    }

    /// Duration of a reach over `distance_m` turning by `turn_rad` onto a target
    /// `target_width_m` wide: Fitts' law, but never faster than the operator's peak speed allows
    /// (`1.875·(D + 0.1 m·θ)/v`, a point on the hand 0.1 m from the wrist).
    pub fn reach_duration_s(&self, distance_m: f64, turn_rad: f64, target_width_m: f64) -> f64 {
        let paced = PEAK_TO_MEAN_SPEED * (distance_m + HAND_RADIUS_M * turn_rad)
            / self.motor.peak_speed_m_per_s;
        self.fitts_duration_s(distance_m, target_width_m).max(paced)
    }

    /// A tracked reach from `start` to `goal` onto a target `target_width_m` wide.
    pub fn reach(
        &self,
        start: &Pose,
        goal: &Pose,
        target_width_m: f64,
        rng: &mut impl Rng,
    ) -> Result<TrackedReach, ReachError> {
        let mut out = TrackedReach::default();
        self.reach_into(start, goal, target_width_m, rng, &mut out)?;
        Ok(out)
    }

    /// [`MotorModel::reach`] into `out`, reusing its buffer (no allocation when it already
    /// holds as many samples). On error `out` is left unchanged and nothing is drawn.
    pub fn reach_into(
        &self,
        start: &Pose,
        goal: &Pose,
        target_width_m: f64,
        rng: &mut impl Rng,
        out: &mut TrackedReach,
    ) -> Result<(), ReachError> {
        if !(target_width_m.is_finite() && target_width_m > 0.0) {
            return Err(ReachError::TargetWidth(target_width_m));
        }
        let finite = |p: &Pose| {
            p.translation.vector.iter().all(|x| x.is_finite())
                && p.rotation.coords.iter().all(|x| x.is_finite())
        };
        if !(finite(start) && finite(goal)) {
            return Err(ReachError::NonFinitePose);
        }
        let distance = (goal.translation.vector - start.translation.vector).norm();
        let turn = crate::pose::geodesic_angle(&start.rotation, &goal.rotation);
        let duration = self.reach_duration_s(distance, turn, target_width_m);
        if !(duration.is_finite() && duration <= MAX_REACH_DURATION_S) {
            return Err(ReachError::TooLong(duration));
        }

        let m = &self.motor;
        let aim_position = normal3(rng) * m.constant_noise_m;
        let aim_rotation = normal3(rng) * m.constant_noise_rad;
        let phases = Vector3::new(
            uniform(rng, 0.0, TAU),
            uniform(rng, 0.0, TAU),
            uniform(rng, 0.0, TAU),
        );
        out.aimed = MinimumJerkPose {
            start: *start,
            end: pose_from_parts(
                goal.translation.vector + aim_position,
                so3_exp(&aim_rotation) * goal.rotation,
            ),
            duration,
        };

        let dt = 1.0 / TRACKER_RATE_HZ;
        let rho = (-dt / m.noise_correlation_s).exp();
        let innovation = (1.0 - rho * rho).sqrt();
        let last = (duration * TRACKER_RATE_HZ - 1e-9).ceil().max(0.0) as usize;
        out.samples.clear();
        out.samples.reserve(last + 1);
        let (mut z_position, mut z_rotation) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..=last {
            let t = k as f64 * dt;
            let (e_position, e_rotation) = (normal3(rng), normal3(rng));
            if k == 0 {
                // Stationary start: the deviation process has unit variance from the first sample.
                z_position = e_position;
                z_rotation = e_rotation;
            } else {
                z_position = z_position * rho + e_position * innovation;
                z_rotation = z_rotation * rho + e_rotation * innovation;
            }
            let jitter_position = normal3(rng) * self.tracking.jitter_m;
            let jitter_rotation = normal3(rng) * self.tracking.jitter_rad;

            let plan = out.aimed.sample(t);
            let signal_dependent = m.signal_dependent_noise_s * plan.linear_velocity.norm();
            let tremor = phases
                .map(|phi| m.tremor_amplitude_m * (TAU * m.tremor_frequency_hz * t + phi).sin());
            let position = plan.pose.translation.vector
                + z_position * signal_dependent
                + tremor
                + jitter_position;
            let rotation_noise = z_rotation
                * (m.signal_dependent_noise_s * plan.angular_velocity.norm())
                + jitter_rotation;
            out.samples.push(TrackedSample {
                time_s: t,
                pose: pose_from_parts(position, so3_exp(&rotation_noise) * plan.pose.rotation),
            });
        }
        Ok(())
    }
}
