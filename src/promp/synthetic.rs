//! Seeded synthetic demonstrations of reaching a door handle, in the handle frame (the frame
//! the paper records the door task's training data in), for the `promp-demo` job and tests.
//!
//! Each demonstration starts from a varied hand pose in front of the handle and reaches a
//! grasp pose near the handle origin: minimum-jerk position with a sideways arc, orientation
//! slerped with the same timing law, white tracking noise on top, and a varied duration.

use nalgebra::{DMatrix, UnitQuaternion, Vector3};
use rand::Rng;

use crate::pose::{so3_exp, so3_log};
pub use crate::random::standard_normal;
use crate::random::uniform;

/// Parameters of [`reach_demonstrations`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachSpec {
    /// Number of demonstrations.
    pub count: usize,
    /// Seconds between samples.
    pub sample_period: f64,
    /// Shortest duration, seconds.
    pub min_duration: f64,
    /// Longest duration, seconds.
    pub max_duration: f64,
    /// Standard deviation of the tracking noise on positions, metres.
    pub position_noise: f64,
    /// Standard deviation of the tracking noise per rotation-vector coordinate, radians.
    pub orientation_noise: f64,
}

impl Default for ReachSpec {
    fn default() -> Self {
        Self {
            count: 12,
            sample_period: 0.05,
            min_duration: 1.8,
            max_duration: 3.0,
            position_noise: 0.0015,
            orientation_noise: 0.01,
        }
    }
}

/// Minimum-jerk timing law `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`.
pub fn minimum_jerk(tau: f64) -> f64 {
    tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
}

/// `spec.count` demonstrations as `T × 7` matrices (`x, y, z, qx, qy, qz, qw`, handle frame).
pub fn reach_demonstrations(spec: &ReachSpec, rng: &mut impl Rng) -> Vec<DMatrix<f64>> {
    // Grasp: palm facing the handle (−X of the handle frame), thumb up.
    let grasp_orientation = so3_exp(&Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0));
    (0..spec.count)
        .map(|_| {
            let goal = Vector3::new(
                -0.02 + 0.01 * standard_normal(rng),
                0.01 * standard_normal(rng),
                0.01 * standard_normal(rng),
            );
            let goal_orientation =
                grasp_orientation * so3_exp(&Vector3::from_fn(|_, _| 0.04 * standard_normal(rng)));
            let start = Vector3::new(
                uniform(rng, -0.55, -0.35),
                uniform(rng, -0.25, 0.25),
                uniform(rng, -0.35, -0.1),
            );
            let start_orientation =
                goal_orientation * so3_exp(&Vector3::from_fn(|_, _| uniform(rng, -0.35, 0.35)));
            let travel = goal - start;
            let side = travel.cross(&Vector3::z()).normalize() * uniform(rng, -0.06, 0.06)
                + Vector3::z() * uniform(rng, 0.0, 0.05);
            let rotation = so3_log(&(start_orientation.inverse() * goal_orientation));
            let duration = uniform(rng, spec.min_duration, spec.max_duration);
            let samples = (duration / spec.sample_period).round() as usize + 1;
            let mut out = DMatrix::zeros(samples, 7);
            for t in 0..samples {
                let tau = t as f64 / (samples - 1) as f64;
                let s = minimum_jerk(tau);
                let p = start
                    + travel * s
                    + side * (std::f64::consts::PI * s).sin()
                    + Vector3::from_fn(|_, _| spec.position_noise * standard_normal(rng));
                let q: UnitQuaternion<f64> = start_orientation
                    * so3_exp(&(rotation * s))
                    * so3_exp(&Vector3::from_fn(|_, _| {
                        spec.orientation_noise * standard_normal(rng)
                    }));
                for c in 0..3 {
                    out[(t, c)] = p[c];
                }
                out[(t, 3)] = q.i;
                out[(t, 4)] = q.j;
                out[(t, 5)] = q.k;
                out[(t, 6)] = q.w;
            }
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn same_seed_same_demonstrations() {
        let spec = ReachSpec::default();
        let a = reach_demonstrations(&spec, &mut ChaCha8Rng::seed_from_u64(7));
        let b = reach_demonstrations(&spec, &mut ChaCha8Rng::seed_from_u64(7));
        assert_eq!(a, b);
        let c = reach_demonstrations(&spec, &mut ChaCha8Rng::seed_from_u64(8));
        assert_ne!(a, c);
    }

    #[test]
    fn reaches_end_near_the_handle() {
        let demos = reach_demonstrations(&ReachSpec::default(), &mut ChaCha8Rng::seed_from_u64(1));
        for d in &demos {
            let last = d.nrows() - 1;
            let end = Vector3::new(d[(last, 0)], d[(last, 1)], d[(last, 2)]);
            assert!(end.norm() < 0.1, "{end}");
        }
    }

    #[test]
    fn minimum_jerk_boundary_values() {
        assert_eq!(minimum_jerk(0.0), 0.0);
        assert!((minimum_jerk(1.0) - 1.0).abs() < 1e-15);
        assert!((minimum_jerk(0.5) - 0.5).abs() < 1e-15);
    }
}
