//! Minimum-jerk references between two poses (Flash & Hogan, "The coordination of arm
//! movements", J. Neurosci. 1985): position along `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, orientation by
//! slerp with the same profile, so velocity and acceleration vanish at both ends.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::ik::FrameTarget;
use crate::pose::so3_log;

/// A minimum-jerk move from `start` to `end` (world poses) over `duration` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumJerkPose {
    pub start: Isometry3<f64>,
    pub end: Isometry3<f64>,
    pub duration: f64,
}

/// A sample of the reference: pose and world-frame velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    pub pose: Isometry3<f64>,
    pub linear_velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
}

impl MinimumJerkPose {
    /// The reference at time `t` s from the start (held at the ends outside `[0, duration]`;
    /// a non-positive duration jumps to `end`).
    pub fn sample(&self, t: f64) -> PoseSample {
        let (s, ds) = if self.duration > 0.0 {
            let tau = (t / self.duration).clamp(0.0, 1.0);
            let t2 = tau * tau;
            let s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2);
            let ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / self.duration;
            (s, ds)
        } else {
            (1.0, 0.0)
        };
        let displacement = self.end.translation.vector - self.start.translation.vector;
        // Rotation vector of the move in world axes: R_end = exp(φ) R_start.
        let phi = so3_log(&(self.end.rotation * self.start.rotation.inverse()));
        let position = self.start.translation.vector + displacement * s;
        let rotation = UnitQuaternion::from_scaled_axis(phi * s) * self.start.rotation;
        PoseSample {
            pose: Isometry3::from_parts(Translation3::from(position), rotation),
            linear_velocity: displacement * ds,
            angular_velocity: phi * ds,
        }
    }
}

impl PoseSample {
    /// The sample as a pose target with its velocity feed-forward.
    pub fn to_target(&self) -> FrameTarget {
        FrameTarget {
            position: Some(self.pose.translation.vector),
            orientation: Some(self.pose.rotation),
            linear_velocity: self.linear_velocity,
            angular_velocity: self.angular_velocity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_jerk_velocity_is_the_derivative_of_position() {
        let reference = MinimumJerkPose {
            start: Isometry3::translation(0.1, -0.2, 0.7),
            end: Isometry3::new(Vector3::new(0.4, -0.3, 1.0), Vector3::new(0.3, -1.2, 0.2)),
            duration: 1.5,
        };
        let h = 1e-6;
        for &t in &[0.0, 0.3, 0.75, 1.2, 1.5] {
            let a = reference.sample(t - h);
            let b = reference.sample(t + h);
            let c = reference.sample(t);
            let dp = (b.pose.translation.vector - a.pose.translation.vector) / (2.0 * h);
            let dr = so3_log(&(b.pose.rotation * a.pose.rotation.inverse())) / (2.0 * h);
            assert!((dp - c.linear_velocity).norm() < 1e-6, "t = {t}");
            assert!((dr - c.angular_velocity).norm() < 1e-6, "t = {t}");
        }
        assert_eq!(reference.sample(2.0).pose, reference.end);
    }
}
