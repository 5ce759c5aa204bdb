//! A lever door as a task: its object model from the plant's layout (ground truth, the numbers
//! the assistance is given), the affordance template for its swing, the hand that opens it,
//! and the task library learned from the demonstrator's recordings in simulation (paper §IV-A:
//! fewer than 30 demonstrations, "done in different ways"; DESIGN §7).
//!
//! Two tasks are linked to a lever door, so that recognition has a choice to make:
//! - **`open-lever`**: the palm to the affordance template's first waypoint (the pre-grasp
//!   above the lever), after which the reference blends into the template (grasp, turn, push);
//! - **`push-leaf`**: the palm to the leaf's face at hip height, inboard of the lever (as to
//!   push an unlatched door open); no template.
//!
//! A demonstration: the robot stands at one of the scenario's start poses moved by up to
//! `position_jitter_m` and turned by up to `yaw_jitter_rad` (varied approach positions and
//! angles), looking at the handle; the demonstrator's hand moves by a minimum-jerk reach of a
//! random duration from the palm's standing pose to the task's goal, bent by a random bulge
//! (the "different ways"); the kinematic ghost robot follows it through the IK at 200 Hz
//! ([`Ghost`]), and the ghost's palm is recorded in the door frame. Recordings are trimmed at motion start by the
//! assistance's own [`crate::promp::MotionStartDetector`] rule (so phase 0 of the models is
//! where live observation begins) and sampled every [`DOOR_SAMPLE_PERIOD`].

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::ghost::{Ghost, GhostError};
use crate::assist::predict::{Task, pose_rows};
use crate::assist::{
    AffordanceTemplate, BindError, DoorKinematics, LinkedTask, fingers_down_grip, load_templates_in,
};
use crate::control::ik::palm_frame_name;
use crate::control::{IkSettings, IkTargets};
use crate::operator::{DemonstrationSpec, HumanReach, TimedStream};
use crate::pose::Pose;
use crate::promp::{LearnOptions, MotionStartDetector, PoseProMP, PrompError, ValueLayout};
use crate::random::{derive_seed, uniform};
use crate::robot::{
    FrameIndex, MissingFrame, Model, fingers_in_palm, gaze_at, standing_configuration,
    update_frame_placement,
};
use crate::scenario::{Door, FileError, Opening, StartPose};
use crate::sim::{DoorConfig, DoorGeometry, PlantError, Side};

/// Seconds between samples of the door demonstrations and of the models learned from them
/// (20 Hz: the reference the joystick plays is interpolated between samples).
pub const DOOR_SAMPLE_PERIOD: f64 = 0.05;

/// The tasks linked to a lever door, in library order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DoorTask {
    OpenLever,
    PushLeaf,
}

impl DoorTask {
    pub const ALL: [DoorTask; 2] = [DoorTask::OpenLever, DoorTask::PushLeaf];

    pub fn name(self) -> &'static str {
        match self {
            DoorTask::OpenLever => "open-lever",
            DoorTask::PushLeaf => "push-leaf",
        }
    }

    /// Index in the library.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Where `push-leaf` ends, in the door frame: the hand as for the lever (fingers down) 2 cm
/// farther from the leaf than the lever's grip (6 cm off the face), `PUSH_LEAF_TOWARD_LEVER_M`
/// from the leaf's centre line toward the lever, at hip height: low on the leaf, as one pushes
/// a swinging door with the hand down. Our choice: reachable by the opening hand from every
/// feasibility start pose, and a reach whose direction differs from the lever's (forward and
/// level rather than forward and up) from its start, so that its first third tells them apart.
const PUSH_LEAF_BEYOND_LEVER_M: f64 = 0.02;
const PUSH_LEAF_TOWARD_LEVER_M: f64 = 0.05;
const PUSH_LEAF_HEIGHT_M: f64 = 0.85;

/// One recorded demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorDemonstration {
    pub task: DoorTask,
    /// Where the robot stood.
    pub start: StartPose,
    /// The palm in the door frame from motion start, one per [`DOOR_SAMPLE_PERIOD`].
    pub palm_in_door: Vec<Pose>,
}

/// The learned library with its demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorTaskLibrary {
    /// In [`DoorTask::ALL`] order.
    pub tasks: Vec<LinkedTask>,
    pub demonstrations: Vec<DoorDemonstration>,
    pub hand: Side,
}

/// Why the library could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DoorTaskError {
    #[error("the scenario has no start pose to vary demonstrations around")]
    NoStartPoses,
    #[error("template `{template}`: {source}")]
    Bind {
        template: String,
        #[source]
        source: BindError,
    },
    #[error("the template has no waypoint")]
    EmptyTemplate,
    #[error("a `{task}` demonstration never moved past the motion-start threshold")]
    NoMotion { task: &'static str },
    #[error("learning `{task}`: {source}")]
    Learn {
        task: &'static str,
        #[source]
        source: PrompError,
    },
    #[error("the door's layout: {0}")]
    Plant(#[from] PlantError),
    /// An affordance template file.
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{}: no affordance template for {opening:?} doors", dir.display())]
    NoTemplate { dir: PathBuf, opening: Opening },
    #[error(transparent)]
    MissingFrame(#[from] MissingFrame),
    #[error(transparent)]
    Ghost(#[from] GhostError),
}

/// Where a task ends in the door frame (`template`: the door's template, whose first waypoint
/// the lever reach ends on; `fingers`: the hand's finger direction in its palm frame).
pub fn door_task_goal(
    task: DoorTask,
    door: &DoorKinematics,
    template: &AffordanceTemplate,
    fingers: &Vector3<f64>,
) -> Result<Pose, DoorTaskError> {
    let waypoints = template
        .to_world(door, &Isometry3::identity())
        .map_err(|source| DoorTaskError::Bind {
            template: template.name.clone(),
            source,
        })?;
    let waypoints = fingers_down_grip(&waypoints, fingers);
    let pre_grasp = waypoints.first().ok_or(DoorTaskError::EmptyTemplate)?.pose;
    Ok(match task {
        DoorTask::OpenLever => pre_grasp,
        DoorTask::PushLeaf => {
            let lever = door.grasp_in_object(0.0, 0.0).translation.vector;
            Isometry3::from_parts(
                Translation3::new(
                    pre_grasp.translation.x + PUSH_LEAF_BEYOND_LEVER_M,
                    lever.y.signum() * PUSH_LEAF_TOWARD_LEVER_M,
                    PUSH_LEAF_HEIGHT_M,
                ),
                pre_grasp.rotation,
            )
        }
    })
}

/// What the operator looks at: halfway between the lever's grip and the marker (both in view).
pub fn door_gaze_point(
    t_world_door: &Pose,
    door: &DoorKinematics,
    t_door_marker: &Pose,
) -> Vector3<f64> {
    let grip = t_world_door * door.grasp_in_object(0.0, 0.0);
    let marker = t_world_door * t_door_marker;
    0.5 * (grip.translation.vector + marker.translation.vector)
}

/// The door's joints as the assistance layer knows them, from the plant's layout of the
/// scenario's `door` (the same numbers: ground truth).
pub fn door_kinematics(door: &Door, geometry: &DoorGeometry) -> DoorKinematics {
    DoorKinematics {
        opening: door.opening,
        hinge_point: geometry.hinge_point,
        hinge_axis: geometry.hinge_axis,
        handle_in_leaf: geometry.handle_in_leaf,
        handle_axis: geometry.handle_axis,
        grasp_in_handle: geometry.grasp_in_handle,
        handle_range_rad: door.handle_range_rad,
        unlatch_angle_rad: door.unlatch_angle_rad,
    }
}

/// The hand on the handle's side: the left one if the grasp point lies to the left of the
/// robot's heading at `start`, else the right.
pub fn hand_for_handle(start: &StartPose, grasp_world: &Pose) -> Side {
    let offset = grasp_world.translation.vector
        - Vector3::new(start.position_m[0], start.position_m[1], 0.0);
    let heading_left = Vector3::new(
        -start.approach_yaw_rad.sin(),
        start.approach_yaw_rad.cos(),
        0.0,
    );
    if offset.dot(&heading_left) >= 0.0 {
        Side::Left
    } else {
        Side::Right
    }
}

/// The template for `opening` doors among the templates in `dir`.
pub fn template_for(dir: &Path, opening: Opening) -> Result<AffordanceTemplate, DoorTaskError> {
    load_templates_in(dir)?
        .into_iter()
        .find(|t| t.opening == opening)
        .ok_or_else(|| DoorTaskError::NoTemplate {
            dir: dir.to_path_buf(),
            opening,
        })
}

/// `scenarios/affordances/` of this repository.
pub fn affordance_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/affordances")
}

/// A door's object model and the task library learned for it.
pub struct DoorLibrary {
    pub geometry: DoorGeometry,
    pub kinematics: DoorKinematics,
    pub template: AffordanceTemplate,
    pub library: DoorTaskLibrary,
}

/// How a door's task library is learned: the door laid out with the plant's `door_config` (so
/// the assistance's object model is the plant's door), its template from the directory
/// `templates`, the demonstrations varied by `demonstrations`.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorTraining {
    pub door_config: DoorConfig,
    pub templates: PathBuf,
    pub demonstrations: DemonstrationSpec,
}

impl Default for DoorTraining {
    fn default() -> Self {
        DoorTraining {
            door_config: DoorConfig::default(),
            templates: affordance_dir(),
            demonstrations: DemonstrationSpec::default(),
        }
    }
}

/// The door's object model and its task library, learned from the demonstrator's recordings
/// around `starts` (the opening hand: the one on the lever's side of the first start pose).
/// The trials and the training phase learn it alike, so the cached models are the ones the
/// trials use.
pub fn learn_door_library(
    model: &Model,
    door: &Door,
    starts: &[StartPose],
    training: &DoorTraining,
) -> Result<DoorLibrary, DoorTaskError> {
    let geometry = DoorGeometry::new(door, &training.door_config)?;
    let kinematics = door_kinematics(door, &geometry);
    let template = template_for(&training.templates, door.opening)?;
    let grasp_world = geometry.door_pose * geometry.grasp_in_door();
    let hand = starts
        .first()
        .map_or(Side::Left, |s| hand_for_handle(s, &grasp_world));
    let library = learn_door_tasks(
        model,
        &kinematics,
        &geometry.door_pose,
        &geometry.marker_in_leaf,
        &template,
        starts,
        hand,
        &training.demonstrations,
    )?;
    Ok(DoorLibrary {
        geometry,
        kinematics,
        template,
        library,
    })
}

/// Records the demonstrations and learns the library (module documentation). `t_world_door`
/// is the door's pose in the simulation, `t_door_marker` its marker's, `starts` the scenario's
/// start poses, `hand` the opening hand.
#[allow(clippy::too_many_arguments)]
pub fn learn_door_tasks(
    model: &Model,
    door: &DoorKinematics,
    t_world_door: &Pose,
    t_door_marker: &Pose,
    template: &AffordanceTemplate,
    starts: &[StartPose],
    hand: Side,
    spec: &DemonstrationSpec,
) -> Result<DoorTaskLibrary, DoorTaskError> {
    if starts.is_empty() {
        return Err(DoorTaskError::NoStartPoses);
    }
    let palm = palm_frame(model, hand)?;
    let fingers = fingers_in_palm(model, palm);
    let ik_settings = IkSettings::default();
    let ticks_per_sample = (DOOR_SAMPLE_PERIOD / ik_settings.dt).round() as usize;
    let detector = MotionStartDetector::default();
    let gaze = door_gaze_point(t_world_door, door, t_door_marker);
    let to_door = t_world_door.inverse();
    let mut demonstrations = Vec::new();
    for task in DoorTask::ALL {
        let goal = t_world_door * door_task_goal(task, door, template, &fingers)?;
        for k in 0..spec.per_task {
            let mut rng =
                ChaCha8Rng::seed_from_u64(derive_seed(spec.seed, &[task.index() as u64, k as u64]));
            let base = &starts[k % starts.len()];
            let j = spec.position_jitter_m;
            let start = StartPose {
                name: format!("{}~{k}", base.name),
                position_m: [
                    base.position_m[0] + uniform(&mut rng, -j, j),
                    base.position_m[1] + uniform(&mut rng, -j, j),
                ],
                approach_yaw_rad: base.approach_yaw_rad
                    + uniform(&mut rng, -spec.yaw_jitter_rad, spec.yaw_jitter_rad),
            };
            let q = standing_and_looking(model, &start, &gaze)?;
            let mut ghost = Ghost::new(model, ik_settings.clone(), &q, hand)?;
            let start_palm = ghost.frame_pose(palm);
            let reach = HumanReach::draw(start_palm, goal, spec, &mut rng);
            let ticks = (reach.duration / ik_settings.dt).ceil() as usize;
            let mut recorded = Vec::with_capacity(ticks + 1);
            recorded.push(start_palm);
            let mut demonstrator = TimedStream::new(|t| IkTargets::palm(hand, reach.target(t)));
            ghost.stream(&mut demonstrator, 1..=ticks, |model, data| {
                recorded.push(update_frame_placement(model, data, palm).to_isometry());
            });
            let positions: Vec<Vector3<f64>> =
                recorded.iter().map(|p| p.translation.vector).collect();
            let first = detector
                .first_moving_sample(&positions, ik_settings.dt)
                .ok_or(DoorTaskError::NoMotion { task: task.name() })?;
            let palm_in_door = recorded[first..]
                .iter()
                .step_by(ticks_per_sample)
                .map(|p| to_door * p)
                .collect();
            demonstrations.push(DoorDemonstration {
                task,
                start,
                palm_in_door,
            });
        }
    }
    let options = LearnOptions {
        sample_period: DOOR_SAMPLE_PERIOD,
        ..LearnOptions::default()
    };
    let mut tasks = Vec::new();
    for task in DoorTask::ALL {
        let demos: Vec<DMatrix<f64>> = demonstrations
            .iter()
            .filter(|d| d.task == task)
            .map(|d| pose_rows(d.palm_in_door.iter().copied()))
            .collect();
        let model = PoseProMP::learn(ValueLayout::Pose, &demos, &options)
            .map_err(|source| DoorTaskError::Learn {
                task: task.name(),
                source,
            })?
            .model;
        tasks.push(LinkedTask {
            task: Task {
                name: task.name().to_string(),
                hand: model,
                goal_in_object: Some(door_task_goal(task, door, template, &fingers)?),
            },
            template: (task == DoorTask::OpenLever).then(|| template.clone()),
        });
    }
    Ok(DoorTaskLibrary {
        tasks,
        demonstrations,
        hand,
    })
}

/// The palm frame of `hand`.
pub fn palm_frame(model: &Model, hand: Side) -> Result<FrameIndex, MissingFrame> {
    let name = palm_frame_name(hand);
    model.frame_index(name).ok_or(MissingFrame(name))
}

/// The standing configuration at `start` looking at `gaze` (world).
pub fn standing_and_looking(
    model: &Model,
    start: &StartPose,
    gaze: &Vector3<f64>,
) -> Result<DVector<f64>, MissingFrame> {
    let mut q = standing_configuration(model, start.position_m, start.approach_yaw_rad);
    gaze_at(model, &mut q, gaze)?;
    Ok(q)
}
