//! Plant settings and the choice of physics engine (DESIGN §6.3).

use super::{DoorConfig, GraspConfig, Plant, PlantError, RapierPlant, WorldObjectId};
use crate::robot::Model;
use crate::scenario::schema::WorldObject;
use nalgebra::DVector;

/// Which physics engine steps the robot and the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantBackend {
    /// rapier's reduced-coordinate multibody ([`RapierPlant`]): the default of a build without
    /// the `mujoco` feature.
    Rapier,
    /// MuJoCo 3.17.0 (`MujocoPlant`, cargo feature `mujoco`, on by default): the default plant.
    Mujoco,
}

impl Default for PlantBackend {
    /// MuJoCo when the build has it: it steps the same scene 6–9× faster than rapier
    /// (results/bench.md) and gives the same study to within the cross-check's intervals
    /// (results/plant-crosscheck.md). rapier otherwise.
    fn default() -> Self {
        if cfg!(feature = "mujoco") {
            PlantBackend::Mujoco
        } else {
            PlantBackend::Rapier
        }
    }
}

impl PlantBackend {
    /// The name used on the command line and in result files.
    pub fn name(self) -> &'static str {
        match self {
            PlantBackend::Rapier => "rapier",
            PlantBackend::Mujoco => "mujoco",
        }
    }

    /// The backend of a name ([`PlantBackend::name`]).
    pub fn from_name(name: &str) -> Option<PlantBackend> {
        match name {
            "rapier" => Some(PlantBackend::Rapier),
            "mujoco" => Some(PlantBackend::Mujoco),
            _ => None,
        }
    }
}

impl std::fmt::Display for PlantBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Settings of the plant, for either backend. Defaults follow DESIGN §6.3.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    /// The physics engine ([`PlantBackend::default`]: MuJoCo when built with it).
    pub backend: PlantBackend,
    /// Fixed step, s (1 ms).
    pub dt: f64,
    /// Reflected rotor inertia per joint, kg·m² (0.02, geared actuators): what keeps explicit
    /// PD torques stable on light links (DESIGN §6.3).
    pub armature: f64,
    /// Viscous joint damping, N·m·s/rad, integrated implicitly by rapier (0.1, rapier's own
    /// default for angular DoFs).
    pub joint_damping: f64,
    /// Dry joint friction, N·m (0).
    pub joint_friction: f64,
    /// Friction coefficient of the ground and of the robot's colliders (combined by rapier's
    /// default rule, the average): 0.8, rubber sole on a floor.
    pub friction: f64,
    /// Rapier's solver iterations per step (1; each extra costs about as much as a step).
    pub solver_iterations: usize,
    /// Rapier's internal PGS iterations per solver iteration (4; motors and contacts fight with
    /// fewer).
    pub pgs_iterations: usize,
    /// The links whose contacts are reported as the left and right foot.
    pub foot_links: [String; 2],
    /// The frames about whose origins the foot contact wrenches are expressed.
    pub sole_frames: [String; 2],
    /// Grasp tolerances and palm frames.
    pub grasp: GraspConfig,
    /// The door parameters a scenario file does not give.
    pub door: DoorConfig,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            backend: PlantBackend::default(),
            dt: 1e-3,
            armature: 0.02,
            joint_damping: 0.1,
            joint_friction: 0.0,
            friction: 0.8,
            solver_iterations: 1,
            pgs_iterations: 4,
            foot_links: ["LEFT_FOOT".into(), "RIGHT_FOOT".into()],
            sole_frames: ["LEFT_SOLE".into(), "RIGHT_SOLE".into()],
            grasp: GraspConfig::default(),
            door: DoorConfig::default(),
        }
    }
}

impl PlantConfig {
    pub(super) fn validate(&self) -> Result<(), PlantError> {
        let invalid = |field, value: f64, expected| PlantError::InvalidConfig {
            field,
            value: value.to_string(),
            expected,
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid("dt", self.dt, "a positive step in seconds"));
        }
        for (field, value) in [
            ("armature", self.armature),
            ("joint_damping", self.joint_damping),
            ("joint_friction", self.joint_friction),
            ("friction", self.friction),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(invalid(field, value, "a finite value ≥ 0"));
            }
        }
        if self.solver_iterations == 0 {
            return Err(invalid("solver_iterations", 0.0, "at least 1"));
        }
        if self.pgs_iterations == 0 {
            return Err(invalid("pgs_iterations", 0.0, "at least 1"));
        }
        let grasp = &self.grasp;
        for (field, value) in [
            ("grasp.position_tolerance_m", grasp.position_tolerance_m),
            (
                "grasp.orientation_tolerance_rad",
                grasp.orientation_tolerance_rad,
            ),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(invalid(field, value, "a finite value ≥ 0"));
            }
        }
        let axis = grasp.grasp_axis_in_palm.norm();
        if !(axis.is_finite() && (axis - 1.0).abs() < 1e-9) {
            return Err(invalid("grasp.grasp_axis_in_palm", axis, "a unit vector"));
        }
        Ok(())
    }
}

/// Builds the plant of `config.backend` for `model` with the collisions of the same URDF text,
/// the robot at `q` (at rest), and every object of a scenario (their ids in file order).
pub fn build_plant(
    model: Model,
    urdf: &str,
    config: PlantConfig,
    q: &DVector<f64>,
    objects: &[WorldObject],
) -> Result<(Box<dyn Plant>, Vec<WorldObjectId>), PlantError> {
    match config.backend {
        PlantBackend::Rapier => {
            let mut plant = RapierPlant::new(model, urdf, config, q)?;
            let ids = plant.add_scenario_objects(objects)?;
            Ok((Box::new(plant), ids))
        }
        #[cfg(feature = "mujoco")]
        PlantBackend::Mujoco => {
            let (plant, ids) = super::MujocoPlant::new(model, urdf, config, q, objects)?;
            Ok((Box::new(plant), ids))
        }
        #[cfg(not(feature = "mujoco"))]
        PlantBackend::Mujoco => Err(PlantError::BackendUnavailable {
            backend: "mujoco",
            fix: "build with the `mujoco` feature (the default; this build has `--no-default-features`)",
        }),
    }
}
