//! The whole-body controller's gains, weights and limits ([`WbcSettings`], with the reason for
//! each default) and the error of building a controller ([`WbcError`]).

use nalgebra::Vector3;

use crate::robot::ArmatureError;
use crate::sim::PlantError;

/// Gains and weights of the whole-body QP. Defaults: IHMC's Valkyrie weights where DESIGN §6.2
/// gives them; the others are this project's choices, with the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct WbcSettings {
    /// Controller tick, s. Default 0.002 (500 Hz; the plant steps at 1 kHz and the torques are
    /// held in between).
    pub dt: f64,
    /// Friction coefficient of the pyramid. Default 0.65, below the plant's 0.8 so that planned
    /// forces keep a margin against slip (the pyramid is inscribed in the cone as well).
    pub friction_coefficient: f64,
    /// Lower bound of every ρ, N. Default 4 (IHMC): each corner keeps ≥ 4·4·cos(atan μ) ≈ 13 N
    /// of normal force, so no corner of a loaded foot unloads and the foot cannot tip.
    pub rho_min: f64,
    /// Weight of `‖ρ‖²`. Default 1e-5 (IHMC): spreads the forces over the corners.
    pub rho_weight: f64,
    /// Weight of `‖q̈‖²`. Default 0.005 (IHMC).
    pub acceleration_weight: f64,
    /// Weight of the linear momentum rate row (CoM acceleration units). Default 10: the
    /// balance objective outranks the hands (5), which it must never give way to.
    pub linear_momentum_weight: f64,
    /// Weight of the angular momentum rate row (angular momentum / mass units). Default 0.5:
    /// damping only; reaching and punching arms need to move angular momentum around.
    pub angular_momentum_weight: f64,
    /// CoM stiffness toward the ghost's CoM, 1/s². Default 40 (ω ≈ 6.3 rad/s, faster than the
    /// inverted-pendulum's own √(g/z) ≈ 3.1 rad/s, slow enough for contact forces to follow).
    pub com_kp: f64,
    /// CoM damping, 1/s. Default 2√kp (critical).
    pub com_kd: f64,
    /// Angular-momentum damping gain, 1/s. Default 5.
    pub angular_momentum_gain: f64,
    /// Palm linear task weight. Default 5 (IHMC).
    pub hand_linear_weight: f64,
    /// Palm angular task weight. Default 0.5 (IHMC).
    pub hand_angular_weight: f64,
    /// Palm task stiffness, 1/s². Default 400 (ω = 20 rad/s: the palms settle in ≈ 0.25 s).
    pub hand_kp: f64,
    /// Palm task damping, 1/s. Default 2√kp = 40.
    pub hand_kd: f64,
    /// Chest angular weights about world x, y, z. Default (15, 10, 5) (IHMC; the robot faces
    /// +x, so world x, y, z are the chest's roll, pitch, yaw near upright).
    pub chest_angular_weights: Vector3<f64>,
    /// Chest orientation stiffness, 1/s². Default 200.
    pub chest_kp: f64,
    /// Chest orientation damping, 1/s. Default 2√kp ≈ 28.3.
    pub chest_kd: f64,
    /// Joint-space posture weight toward the ghost (per joint). Default 1: the backbone, under
    /// the tasks' weights so they correct the last millimetres.
    pub posture_weight: f64,
    /// Joint stiffness toward the ghost, 1/s². Default 400.
    pub posture_kp: f64,
    /// Joint damping toward the ghost, 1/s. Default 2√kp = 40.
    pub posture_kd: f64,
    /// Damping of the sole velocities in the foot rows, 1/s. Default 20: a sliding or rocking
    /// foot is brought to rest in ~50 ms without fighting the contact solver.
    pub foot_damping: f64,
    /// Joint acceleration limit, rad/s². Default 200 (far above the tasks' needs; bounds a
    /// runaway solution).
    pub max_joint_acceleration: f64,
    /// Horizon over which a joint must be able to stop before its position limit, s. Default
    /// 0.05 (25 ticks): the bound `q + q̇ T + ½ q̈ T² ∈ [q_min, q_max]`.
    pub limit_horizon: f64,
    /// Fraction of each joint's URDF velocity limit the WBC may reach. Default 0.95 (rapier's
    /// limit constraints are solved, not exact).
    pub velocity_limit_fraction: f64,
    /// Fraction of each joint's effort limit the torque rows allow. Default 1.
    pub torque_limit_fraction: f64,
    /// Reflected rotor inertia per joint, kg·m² (the plant's, [`crate::sim::PlantConfig`]).
    /// Default 0.02.
    pub armature: f64,
    /// Viscous joint damping of the plant, N·m·s/rad, added to the torques. Default 0.1.
    pub joint_damping: f64,
    /// Solve first without the 31 torque rows and the joint acceleration bounds, and add them
    /// only when that solution breaks one. Default true: those dense rows and 74 bound rows
    /// are most of Clarabel's KKT system and are rarely active while balancing, so most ticks
    /// cost about a third of the full solve (measured on nadia standing: 1.2 vs 2.9 ms under
    /// load); a solution of the relaxed QP that satisfies the set-aside constraints is the
    /// full QP's solution (it is feasible there and optimal over a larger set), so the result
    /// is the same and the limits hold in both cases. The relaxed QP is solved on its
    /// structure by [`super::RelaxedWbcQp`] (a 6 × 6 system per working set of the ρ bounds,
    /// once q̈ and the foot rows are eliminated), the full QP by the controller's solver.
    pub lazy_constraints: bool,
    /// With [`WbcSettings::lazy_constraints`]: after a full-QP solve, hold the q̈ bounds its
    /// solution ended on (at most [`super::MAX_FIXED_ACCELERATIONS`]) in the next ticks'
    /// relaxed QP, and take that solution when the held bounds still pull and every set-aside
    /// constraint holds — the full QP's KKT conditions, so its minimizer — instead of falling
    /// back. A joint resting on a position limit keeps its bound active for seconds; that made
    /// most fallbacks (results/bench.md, 2026-12-23: 87 % of one DC trial's, one wrist bound),
    /// and holding it removes 96–98 % of them. Default true: exact in exact arithmetic; it
    /// changes the solves' rounding only (the committed studies and the plant cross-check
    /// were rerun with it, results/plant-crosscheck.md says by how much they moved).
    pub hold_active_bounds: bool,
    /// Consecutive failed ticks during which the last solved torques are held before the
    /// controller falls back to the joint hold. Default 10 (20 ms): a single failed tick
    /// (numerical trouble) passes unnoticed, while open-loop torques are never held long
    /// enough for the state to wander far from where they were computed.
    pub hold_last_ticks: u32,
}

impl Default for WbcSettings {
    fn default() -> Self {
        WbcSettings {
            dt: 0.002,
            friction_coefficient: 0.65,
            rho_min: 4.0,
            rho_weight: 1e-5,
            acceleration_weight: 0.005,
            linear_momentum_weight: 10.0,
            angular_momentum_weight: 0.5,
            com_kp: 40.0,
            com_kd: 2.0 * 40.0_f64.sqrt(),
            angular_momentum_gain: 5.0,
            hand_linear_weight: 5.0,
            hand_angular_weight: 0.5,
            hand_kp: 400.0,
            hand_kd: 40.0,
            chest_angular_weights: Vector3::new(15.0, 10.0, 5.0),
            chest_kp: 200.0,
            chest_kd: 2.0 * 200.0_f64.sqrt(),
            posture_weight: 1.0,
            posture_kp: 400.0,
            posture_kd: 40.0,
            foot_damping: 20.0,
            max_joint_acceleration: 200.0,
            limit_horizon: 0.05,
            velocity_limit_fraction: 0.95,
            torque_limit_fraction: 1.0,
            armature: 0.02,
            joint_damping: 0.1,
            lazy_constraints: true,
            hold_active_bounds: true,
            hold_last_ticks: 10,
        }
    }
}

/// Why a [`WholeBodyController`](super::WholeBodyController) could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WbcError {
    #[error("the model has no frame `{0}`, which the whole-body controller needs")]
    MissingFrame(&'static str),
    #[error("whole-body setting `{field}` is {value}, expected {expected}")]
    InvalidSetting {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("armature: {0}")]
    Armature(#[from] ArmatureError),
    #[error("safe-hold controller: {0}")]
    Hold(#[from] PlantError),
}

impl WbcSettings {
    /// Every setting finite; dt, the horizon, the friction coefficient and the limit
    /// fractions positive, the rest non-negative.
    pub fn validate(&self) -> Result<(), WbcError> {
        let s = self;
        let check = |field, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(WbcError::InvalidSetting {
                    field,
                    value,
                    expected,
                })
            }
        };
        for (field, value) in [
            ("dt", s.dt),
            ("friction_coefficient", s.friction_coefficient),
            ("limit_horizon", s.limit_horizon),
            ("velocity_limit_fraction", s.velocity_limit_fraction),
            ("torque_limit_fraction", s.torque_limit_fraction),
            ("acceleration_weight", s.acceleration_weight),
            ("rho_weight", s.rho_weight),
            ("max_joint_acceleration", s.max_joint_acceleration),
        ] {
            check(field, value, value > 0.0, "a finite value > 0")?;
        }
        for (field, value) in [
            ("rho_min", s.rho_min),
            ("linear_momentum_weight", s.linear_momentum_weight),
            ("angular_momentum_weight", s.angular_momentum_weight),
            ("com_kp", s.com_kp),
            ("com_kd", s.com_kd),
            ("angular_momentum_gain", s.angular_momentum_gain),
            ("hand_linear_weight", s.hand_linear_weight),
            ("hand_angular_weight", s.hand_angular_weight),
            ("hand_kp", s.hand_kp),
            ("hand_kd", s.hand_kd),
            ("chest_angular_weights.x", s.chest_angular_weights.x),
            ("chest_angular_weights.y", s.chest_angular_weights.y),
            ("chest_angular_weights.z", s.chest_angular_weights.z),
            ("chest_kp", s.chest_kp),
            ("chest_kd", s.chest_kd),
            ("posture_weight", s.posture_weight),
            ("posture_kp", s.posture_kp),
            ("posture_kd", s.posture_kd),
            ("foot_damping", s.foot_damping),
            ("armature", s.armature),
            ("joint_damping", s.joint_damping),
        ] {
            check(field, value, value >= 0.0, "a finite value ≥ 0")?;
        }
        Ok(())
    }
}
