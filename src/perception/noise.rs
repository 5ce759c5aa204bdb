//! The fiducial error model of the scenario's `[fiducial_noise]` (DESIGN §5.2).
//!
//! At distance `d` and viewing angle `θ` (see [`super::camera`]):
//!
//! ```text
//! s(d, θ) = (d / 1 m)^k · (1 + g · θ)
//! σ_p = position_sigma_at_1m_m    · s(d, θ)
//! σ_o = orientation_sigma_at_1m_rad · s(d, θ)
//! ```
//!
//! with `k = distance_exponent` (2 for a pinhole estimate, whose depth error grows with d²)
//! and `g = viewing_angle_gain_per_rad` (a foreshortened marker's corners are localized worse).
//!
//! A measurement is the true pose perturbed by independent Gaussians:
//!
//! - position: `p̃ = p + e`, `e ~ N(0, σ_p² I₃)` in world axes. **Isotropic**: the scenario gives
//!   one σ, and splitting it into depth and lateral parts would need a ratio the file does
//!   not state. Each world coordinate of the error has standard deviation σ_p.
//! - orientation: `R̃ = R · exp(ω)`, `ω ~ N(0, σ_o² I₃)`, a rotation vector in the marker frame
//!   (isotropic, so its distribution does not depend on the frame chosen).
//!
//! Draws come from the caller's `ChaCha8Rng`, six standard normals per measurement in a fixed
//! order (position x, y, z, then ω x, y, z), so a trial is reproducible from its seed.

use nalgebra::{Translation3, Vector3};
use rand::Rng;

use crate::pose::{Pose, so3_exp};
use crate::random::standard_normal;
use crate::scenario::FiducialNoise;

/// σ of the position and orientation error as a function of the viewing geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseModel {
    pub position_sigma_at_1m_m: f64,
    pub orientation_sigma_at_1m_rad: f64,
    pub distance_exponent: f64,
    pub viewing_angle_gain_per_rad: f64,
}

impl From<&FiducialNoise> for NoiseModel {
    fn from(n: &FiducialNoise) -> Self {
        Self {
            position_sigma_at_1m_m: n.position_sigma_at_1m_m,
            orientation_sigma_at_1m_rad: n.orientation_sigma_at_1m_rad,
            distance_exponent: n.distance_exponent,
            viewing_angle_gain_per_rad: n.viewing_angle_gain_per_rad,
        }
    }
}

impl NoiseModel {
    /// `s(d, θ)` of the module doc.
    pub fn scale(&self, distance_m: f64, viewing_angle_rad: f64) -> f64 {
        distance_m.powf(self.distance_exponent)
            * (1.0 + self.viewing_angle_gain_per_rad * viewing_angle_rad)
    }

    /// σ_p, per world coordinate.
    pub fn position_sigma_m(&self, distance_m: f64, viewing_angle_rad: f64) -> f64 {
        self.position_sigma_at_1m_m * self.scale(distance_m, viewing_angle_rad)
    }

    /// σ_o, per rotation-vector coordinate.
    pub fn orientation_sigma_rad(&self, distance_m: f64, viewing_angle_rad: f64) -> f64 {
        self.orientation_sigma_at_1m_rad * self.scale(distance_m, viewing_angle_rad)
    }

    /// One noisy measurement of `t_world_marker` seen from `distance_m` at `viewing_angle_rad`.
    pub fn measure(
        &self,
        t_world_marker: &Pose,
        distance_m: f64,
        viewing_angle_rad: f64,
        rng: &mut impl Rng,
    ) -> Pose {
        let scale = self.scale(distance_m, viewing_angle_rad);
        let sigma_p = self.position_sigma_at_1m_m * scale;
        let sigma_o = self.orientation_sigma_at_1m_rad * scale;
        let e = Vector3::new(
            standard_normal(rng),
            standard_normal(rng),
            standard_normal(rng),
        ) * sigma_p;
        let omega = Vector3::new(
            standard_normal(rng),
            standard_normal(rng),
            standard_normal(rng),
        ) * sigma_o;
        Pose::from_parts(
            Translation3::from(t_world_marker.translation.vector + e),
            t_world_marker.rotation * so3_exp(&omega),
        )
    }
}
