//! What every trial in one world shares ([`TrialSetup`]): the robot, the world's objects and
//! start poses, the settings of the chain and the plant, and, where the world has a door, its
//! layout and template, and the assistance's task library and head camera when it is used.
//!
//! Three kinds of world, each with its own way of standing the robot at a start pose:
//! the robot alone ([`TrialSetup::robot_alone`]: the nominal pose at the origin), a door without
//! the assistance ([`TrialSetup::door_world`]: standing, the operated hand the one on the
//! lever's side of the start pose), and a door with the assistance
//! ([`TrialSetup::door_assistance`]: standing and looking at the door, the hand the library's,
//! the IK holding the gaze and the WBC's palm tasks tracking the ghost's palms).

use std::path::{Path, PathBuf};

use nalgebra::{DVector, Vector3};

use super::error::RunError;
use crate::assist::{AffordanceTemplate, AutonomySettings, DoorKinematics};
use crate::control::{IkSettings, WbcSettings};
use crate::operator::DemonstrationSpec;
use crate::perception::FiducialEstimator;
use crate::robot::{Model, load_robot, nominal_configuration, standing_configuration};
use crate::scenario::{Door, Scenario, StartPose, WorldObject, load_scenario, urdf_path};
use crate::sim::{DoorGeometry, PlantConfig, Side};
use crate::training::{
    DoorTaskLibrary, DoorTraining, affordance_dir, door_gaze_point, door_kinematics,
    hand_for_handle, learn_door_library, standing_and_looking, template_for,
};

/// The settings of a study's trials (default: every component at its defaults, the
/// repository's templates).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSettings {
    pub ik: IkSettings,
    pub wbc: WbcSettings,
    pub plant: PlantConfig,
    pub autonomy: AutonomySettings,
    /// Directory of the affordance templates; the one for the door's swing is used.
    pub templates: PathBuf,
    /// How the demonstrator varies the demonstrations the door's task library learns from.
    pub demonstrations: DemonstrationSpec,
    /// A divergence forced on purpose, to test that a study survives one (`None`: never).
    pub injected_fault: Option<InjectedFault>,
}

/// From `at_s` on, the trials with seed `seed` break down as `kind` says: a real breakdown of
/// the plant or of the controller, whatever the engine, for the tests of what a study does with
/// a trial that cannot go on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InjectedFault {
    pub seed: u64,
    pub at_s: f64,
    pub kind: InjectedFaultKind,
}

/// How an [`InjectedFault`] breaks a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InjectedFaultKind {
    /// The pelvis is pushed with [`InjectedFault::FORCE_N`]: the plant's state diverges.
    Divergence,
    /// The whole-body controller is told of a non-finite wrench at the operated palm, so every
    /// QP from then on has bad data and fails (the plant itself is untouched).
    QpFailure,
}

impl InjectedFault {
    /// Thirty orders of magnitude above the robot's weight: no engine integrates it.
    pub const FORCE_N: f64 = 1e30;
}

impl Default for TrialSettings {
    fn default() -> Self {
        TrialSettings {
            ik: IkSettings::default(),
            wbc: WbcSettings::default(),
            plant: PlantConfig::default(),
            autonomy: AutonomySettings::default(),
            templates: affordance_dir(),
            demonstrations: DemonstrationSpec::default(),
            injected_fault: None,
        }
    }
}

impl TrialSettings {
    /// How the door's task library is learned with these settings (the plant's door layout,
    /// the templates, the demonstrations): what the training phase caches.
    pub fn door_training(&self) -> DoorTraining {
        DoorTraining {
            door_config: self.plant.door.clone(),
            templates: self.templates.clone(),
            demonstrations: self.demonstrations.clone(),
        }
    }
}

/// The world's first door as the trials know it.
#[derive(Debug, Clone)]
pub struct SetupDoor {
    /// Its place in the world's objects.
    pub index: usize,
    pub door: Door,
    /// Laid out as the plant lays it out.
    pub geometry: DoorGeometry,
    pub kinematics: DoorKinematics,
    /// The template for its swing.
    pub template: AffordanceTemplate,
    /// The leaf opened past this completes a trial.
    pub success_angle_rad: f64,
}

/// The assistance on the door: its learned task library and the head camera's estimator.
#[derive(Debug, Clone)]
pub struct SetupAssistance {
    pub library: DoorTaskLibrary,
    /// A fresh estimator of the door's marker (each trial starts from a copy).
    pub estimator: FiducialEstimator,
    /// What the robot looks at from its start pose.
    pub gaze: Vector3<f64>,
}

/// What every trial in one world shares (module documentation).
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The file the world came from (the scenario, or the URDF for the robot alone).
    pub source: PathBuf,
    /// The scenario, when the world came from one.
    pub scenario: Option<Scenario>,
    pub model: Model,
    pub urdf_text: String,
    pub objects: Vec<WorldObject>,
    pub starts: Vec<StartPose>,
    pub settings: TrialSettings,
    pub door: Option<SetupDoor>,
    pub assistance: Option<SetupAssistance>,
}

impl TrialSetup {
    /// The robot of the URDF at `urdf` alone on the floor, at its nominal pose at the origin
    /// (start pose `nominal`).
    pub fn robot_alone(urdf: &Path, settings: TrialSettings) -> Result<TrialSetup, RunError> {
        let (model, urdf_text) = load_robot(urdf)?;
        Ok(TrialSetup {
            source: urdf.to_path_buf(),
            scenario: None,
            model,
            urdf_text,
            objects: Vec::new(),
            starts: vec![StartPose {
                name: "nominal".to_string(),
                position_m: [0.0, 0.0],
                approach_yaw_rad: 0.0,
            }],
            settings,
            door: None,
            assistance: None,
        })
    }

    /// The scenario at `scenario_path`, which must have a door with a success angle, without
    /// the assistance.
    pub fn door_world(
        scenario_path: &Path,
        settings: TrialSettings,
    ) -> Result<TrialSetup, RunError> {
        let scenario = load_scenario(scenario_path)?;
        let path = || scenario_path.to_path_buf();
        let (index, door) = scenario
            .objects
            .iter()
            .enumerate()
            .find_map(|(i, o)| match o {
                WorldObject::Door(d) => Some((i, d.clone())),
                _ => None,
            })
            .ok_or(RunError::NoDoor { path: path() })?;
        let success_angle_rad = scenario
            .success
            .door_open_angle_rad
            .ok_or(RunError::NoSuccessAngle { path: path() })?;
        let (model, urdf_text) = load_robot(&urdf_path(&scenario, scenario_path))?;
        let geometry = DoorGeometry::new(&door, &settings.plant.door)?;
        let kinematics = door_kinematics(&door, &geometry);
        let template = template_for(&settings.templates, door.opening)?;
        Ok(TrialSetup {
            source: path(),
            objects: scenario.objects.clone(),
            starts: scenario.robot.start_poses.clone(),
            scenario: Some(scenario),
            model,
            urdf_text,
            settings,
            door: Some(SetupDoor {
                index,
                door,
                geometry,
                kinematics,
                template,
                success_angle_rad,
            }),
            assistance: None,
        })
    }

    /// [`TrialSetup::door_world`] with the assistance: the door's task library learned from
    /// the demonstrator's recordings, and the head camera watching the door's marker.
    pub fn door_assistance(
        scenario_path: &Path,
        settings: TrialSettings,
    ) -> Result<TrialSetup, RunError> {
        let mut setup = TrialSetup::door_world(scenario_path, settings)?;
        let (Some(scenario), Some(door)) = (&setup.scenario, &setup.door) else {
            return Err(RunError::NoDoor {
                path: scenario_path.to_path_buf(),
            });
        };
        let learned = learn_door_library(
            &setup.model,
            &door.door,
            &setup.starts,
            &setup.settings.door_training(),
        )?;
        let estimator = FiducialEstimator::for_door(scenario, door.index)?;
        let gaze = door_gaze_point(
            &door.geometry.door_pose,
            &door.kinematics,
            &door.geometry.marker_in_leaf,
        );
        setup.assistance = Some(SetupAssistance {
            library: learned.library,
            estimator,
            gaze,
        });
        Ok(setup)
    }

    /// The scenario's time limit, s (`None` for the robot alone).
    pub fn scenario_time_limit_s(&self) -> Option<f64> {
        self.scenario.as_ref().map(|s| s.time.limit_s)
    }

    /// The start pose `name` and its place in the list.
    pub fn start(&self, name: &str) -> Result<(usize, &StartPose), RunError> {
        self.starts
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == name)
            .ok_or_else(|| RunError::UnknownStart {
                path: self.source.clone(),
                name: name.to_string(),
                available: self.starts.iter().map(|s| s.name.clone()).collect(),
            })
    }

    /// The names of the start poses, in order.
    pub fn start_names(&self) -> Vec<String> {
        self.starts.iter().map(|s| s.name.clone()).collect()
    }

    /// The hand a trial from `start` operates with: the assistance library's; at a door
    /// without it, the one on the lever's side of the start pose; the right one alone.
    pub fn hand_at(&self, start: &StartPose) -> Side {
        match (&self.assistance, &self.door) {
            (Some(assistance), _) => assistance.library.hand,
            (None, Some(door)) => hand_for_handle(
                start,
                &(door.geometry.door_pose * door.geometry.grasp_in_door()),
            ),
            (None, None) => Side::Right,
        }
    }

    /// The robot's configuration at `start` (module documentation).
    pub fn initial_configuration(&self, start: &StartPose) -> Result<DVector<f64>, RunError> {
        Ok(match (&self.assistance, &self.door) {
            (Some(assistance), _) => standing_and_looking(&self.model, start, &assistance.gaze)?,
            (None, Some(_)) => {
                standing_configuration(&self.model, start.position_m, start.approach_yaw_rad)
            }
            (None, None) => nominal_configuration(&self.model),
        })
    }
}
