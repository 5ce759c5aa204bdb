//! The robot can physically open the doors (issue 5): the ground-truth scripted door opening.
//!
//! Nadia stands at one of a scenario's start poses; the affordance template for the door's
//! swing (`scenarios/affordances/{push,pull}-lever-door.toml`) is placed in the world with the
//! door's **ground-truth** pose and joints ([`door_kinematics`]); the palm of the hand on the
//! handle's side ([`hand_for_handle`]) follows minimum-jerk segments between consecutive world
//! waypoints, from its standing pose to the first, each gripper command applied on arrival.
//! The chain is that of the scripted runs ([`super::scripted`]): IK at 200 Hz, WBC at 500 Hz,
//! plant at 1 kHz (rapier or MuJoCo, [`PlantConfig::backend`]). The run stops when the leaf passes the scenario's success angle,
//! when the robot falls, or at the time limit; [`DoorRunFigures`] holds what happened.

use crate::assist::palm_targets;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{DVector, UnitQuaternion, Vector3};

use super::scripted::{
    BalanceMonitor, ControlChain, NOMINAL_PELVIS_HEIGHT, TrialError, TrialFigures, load_model,
};
use crate::assist::{
    AffordanceTemplate, BindError, DoorKinematics, GripperAction, WorldWaypoint, fingers_down_grip,
    load_templates_in,
};
use crate::control::ik::{LEFT_PALM, RIGHT_PALM};
use crate::control::{FrameTarget, IkSettings, IkTargets, MinimumJerkPose, WbcSettings};
use crate::pose::{Pose, geodesic_angle};
use crate::robot::{FrameIndex, Model};
use crate::scenario::{
    Door, FileError, Opening, Scenario, StartPose, WorldObject, load_scenario, urdf_path,
};
use crate::sim::{
    DoorGeometry, DoorId, GraspAttempt, GripperCommand, PlantConfig, Side, WorldObjectId,
    build_plant,
};

/// The acceptance limit of issue 5: the door open within 30 s of simulated time.
pub const DOOR_TIME_LIMIT_S: f64 = 30.0;

/// `scenarios/affordances/` of this repository.
pub fn affordance_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/affordances")
}

/// How a door run is configured (default: 30 s, every component at its defaults, the
/// repository's templates).
#[derive(Debug, Clone, PartialEq)]
pub struct DoorRunOptions {
    /// Simulated seconds before the run gives up.
    pub time_limit_s: f64,
    pub ik: IkSettings,
    pub wbc: WbcSettings,
    pub plant: PlantConfig,
    /// Directory of the affordance templates; the one for the door's swing is used.
    pub templates: PathBuf,
}

impl Default for DoorRunOptions {
    fn default() -> Self {
        DoorRunOptions {
            time_limit_s: DOOR_TIME_LIMIT_S,
            ik: IkSettings::default(),
            wbc: WbcSettings::default(),
            plant: PlantConfig::default(),
            templates: affordance_dir(),
        }
    }
}

/// Why a door run could not start.
#[derive(Debug, thiserror::Error)]
pub enum DoorRunError {
    /// The scenario or the template file.
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Trial(#[from] TrialError),
    #[error("{}: no start pose `{name}` (it has: {})", path.display(), available.join(", "))]
    UnknownStart {
        path: PathBuf,
        name: String,
        available: Vec<String>,
    },
    #[error("{}: the scenario has no door", path.display())]
    NoDoor { path: PathBuf },
    #[error("{}: success.door_open_angle_rad is not set", path.display())]
    NoSuccessAngle { path: PathBuf },
    #[error("{}: no affordance template for {opening:?} doors", dir.display())]
    NoTemplate { dir: PathBuf, opening: Opening },
    #[error("template `{template}`: {source}")]
    Bind {
        template: String,
        #[source]
        source: BindError,
    },
    #[error("time limit {0} s: expected a finite positive number of seconds")]
    TimeLimit(f64),
}

/// What one door run did (times in simulated s from the start, angles in rad).
#[derive(Debug, Clone, PartialEq)]
pub struct DoorRunFigures {
    pub start_pose: String,
    /// The hand that opened the door.
    pub hand: Side,
    pub template: String,
    pub success_angle_rad: f64,
    /// When the leaf passed the success angle (`None`: not within the limit).
    pub opened_at_s: Option<f64>,
    /// Largest leaf opening reached.
    pub max_opening_rad: f64,
    /// Largest lever angle reached.
    pub max_handle_angle_rad: f64,
    /// When the latch released.
    pub unlatched_at_s: Option<f64>,
    /// The close of the gripper on the lever (`None`: it never closed), and when.
    pub grasp: Option<GraspAttempt>,
    pub grasp_closed_at_s: Option<f64>,
    /// Largest distance and angle of the palm from its reference, over the whole run.
    pub palm_position_error_max: f64,
    pub palm_orientation_error_max: f64,
    /// The same while the hand held the lever.
    pub palm_position_error_max_grasped: f64,
    /// Balance, joint-limit and QP figures of the run (palm figures unset: see above).
    pub trial: TrialFigures,
}

impl DoorRunFigures {
    /// Whether the door opened within the limit.
    pub fn opened(&self) -> bool {
        self.opened_at_s.is_some()
    }

    /// The figures as aligned text lines.
    pub fn render(&self) -> String {
        let time = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.3} s"));
        let grasp = match &self.grasp {
            None => "gripper never closed".to_string(),
            Some(a) => match a.outcome {
                crate::sim::GraspOutcome::Attached { offset, .. } => format!(
                    "attached at {} ({:.1} mm, {:.3} rad off the grip line)",
                    time(self.grasp_closed_at_s),
                    offset.distance_m * 1e3,
                    offset.angle_rad
                ),
                crate::sim::GraspOutcome::Missed { nearest } => match nearest {
                    Some((_, offset)) => format!(
                        "MISSED ({:.1} mm, {:.3} rad off the grip line)",
                        offset.distance_m * 1e3,
                        offset.angle_rad
                    ),
                    None => "MISSED (no lever)".to_string(),
                },
            },
        };
        let mut s = String::new();
        s += &format!(
            "door run                    start `{}`, {:?} hand, template `{}`\n",
            self.start_pose, self.hand, self.template
        );
        s += &format!(
            "opened past {:.3} rad        {}\n",
            self.success_angle_rad,
            time(self.opened_at_s)
        );
        s += &format!(
            "max leaf / lever angle      {:.3} rad / {:.3} rad\n",
            self.max_opening_rad, self.max_handle_angle_rad
        );
        s += &format!(
            "unlatched                   {}\n",
            time(self.unlatched_at_s)
        );
        s += &format!("grasp                       {grasp}\n");
        s += &format!(
            "palm error to reference     max {:.3} mm, {:.3} rad (grasped: {:.3} mm)\n",
            self.palm_position_error_max * 1e3,
            self.palm_orientation_error_max,
            self.palm_position_error_max_grasped * 1e3
        );
        s += &self.trial.render();
        s
    }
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

/// The direction the fingers of a hand point in its palm frame: from the wrist (the origin of
/// the hand's body) through the palm frame, which sits between it and the finger tips.
pub fn fingers_in_palm(model: &Model, palm: FrameIndex) -> Vector3<f64> {
    let placement = model.frames()[palm].placement.to_isometry();
    (placement.rotation.inverse() * placement.translation.vector)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::zeros)
}

/// The nominal standing configuration at a start pose.
pub fn standing_configuration(model: &Model, start: &StartPose) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    q[0] = start.position_m[0];
    q[1] = start.position_m[1];
    q[2] = NOMINAL_PELVIS_HEIGHT;
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), start.approach_yaw_rad);
    q[3] = r.i;
    q[4] = r.j;
    q[5] = r.k;
    q[6] = r.w;
    q
}

/// The palm's scripted motion: minimum-jerk segments through the world waypoints.
struct PalmScript {
    /// Each segment with its start time and the gripper command on arrival.
    segments: Vec<(f64, MinimumJerkPose, Option<GripperAction>)>,
}

impl PalmScript {
    fn new(palm_start: Pose, waypoints: &[WorldWaypoint]) -> PalmScript {
        let mut from = palm_start;
        let mut t = 0.0;
        let segments = waypoints
            .iter()
            .map(|w| {
                let segment = MinimumJerkPose {
                    start: from,
                    end: w.pose,
                    duration: w.duration_s,
                };
                let start = t;
                t += w.duration_s;
                from = w.pose;
                (start, segment, w.gripper)
            })
            .collect();
        PalmScript { segments }
    }

    /// The segment active at `t` (the last one after the end).
    fn segment(&self, t: f64) -> &(f64, MinimumJerkPose, Option<GripperAction>) {
        self.segments
            .iter()
            .find(|(start, m, _)| t < start + m.duration)
            .unwrap_or_else(|| &self.segments[self.segments.len() - 1])
    }

    fn target(&self, t: f64) -> FrameTarget {
        let (start, m, _) = self.segment(t);
        let s = m.sample(t - start);
        FrameTarget {
            position: Some(s.pose.translation.vector),
            orientation: Some(s.pose.rotation),
            linear_velocity: s.linear_velocity,
            angular_velocity: s.angular_velocity,
        }
    }

    /// Arrival time of segment `k`.
    fn arrival(&self, k: usize) -> f64 {
        let (start, m, _) = &self.segments[k];
        start + m.duration
    }
}

/// The first door of `scenario` among the plant's objects.
fn first_door(scenario: &Scenario, ids: &[WorldObjectId]) -> Option<(Door, DoorId)> {
    scenario
        .objects
        .iter()
        .zip(ids)
        .find_map(|(object, id)| match (object, id) {
            (WorldObject::Door(door), WorldObjectId::Door(id)) => Some((door.clone(), *id)),
            _ => None,
        })
}

pub(crate) fn template_for(
    dir: &Path,
    opening: Opening,
) -> Result<AffordanceTemplate, DoorRunError> {
    load_templates_in(dir)?
        .into_iter()
        .find(|t| t.opening == opening)
        .ok_or_else(|| DoorRunError::NoTemplate {
            dir: dir.to_path_buf(),
            opening,
        })
}

/// Opens the first door of the scenario at `scenario_path` from its start pose `start_name`
/// (see the module documentation).
pub fn run_door_opening(
    scenario_path: &Path,
    start_name: &str,
    options: &DoorRunOptions,
) -> Result<DoorRunFigures, DoorRunError> {
    if !(options.time_limit_s.is_finite() && options.time_limit_s > 0.0) {
        return Err(DoorRunError::TimeLimit(options.time_limit_s));
    }
    let scenario = load_scenario(scenario_path)?;
    let path = || scenario_path.to_path_buf();
    let start = scenario
        .robot
        .start_poses
        .iter()
        .find(|s| s.name == start_name)
        .ok_or_else(|| DoorRunError::UnknownStart {
            path: path(),
            name: start_name.to_string(),
            available: scenario
                .robot
                .start_poses
                .iter()
                .map(|s| s.name.clone())
                .collect(),
        })?;
    let success_angle = scenario
        .success
        .door_open_angle_rad
        .ok_or_else(|| DoorRunError::NoSuccessAngle { path: path() })?;

    let (model, text) = load_model(&urdf_path(&scenario, scenario_path))?;
    let q0 = standing_configuration(&model, start);
    let (mut plant, ids) = build_plant(
        model.clone(),
        &text,
        options.plant.clone(),
        &q0,
        &scenario.objects,
    )
    .map_err(TrialError::from)?;
    let (door, door_id) =
        first_door(&scenario, &ids).ok_or(DoorRunError::NoDoor { path: path() })?;
    let geometry = plant
        .door_geometry(door_id)
        .ok_or(DoorRunError::NoDoor { path: path() })?
        .clone();
    let kinematics = door_kinematics(&door, &geometry);
    let template = template_for(&options.templates, door.opening)?;
    let waypoints = template
        .to_world(&kinematics, &geometry.door_pose)
        .map_err(|source| DoorRunError::Bind {
            template: template.name.clone(),
            source,
        })?;
    let hand = hand_for_handle(start, &(geometry.door_pose * geometry.grasp_in_door()));
    let palm_name = match hand {
        Side::Left => LEFT_PALM,
        Side::Right => RIGHT_PALM,
    };
    let palm = model
        .frame_index(palm_name)
        .ok_or(TrialError::MissingFrame(palm_name))?;
    let waypoints = fingers_down_grip(&waypoints, &fingers_in_palm(&model, palm));
    let script = PalmScript::new(plant.frame_pose(palm), &waypoints);

    let plant_dt = plant.dt();
    let mut chain = ControlChain::new(
        &model,
        options.ik.clone(),
        options.wbc.clone(),
        &q0,
        plant_dt,
    )?;
    let mut balance = BalanceMonitor::new(&model, &*plant)?;
    let steps = (options.time_limit_s / plant_dt).round() as u64;
    let mut figures = DoorRunFigures {
        start_pose: start.name.clone(),
        hand,
        template: template.name.clone(),
        success_angle_rad: success_angle,
        opened_at_s: None,
        max_opening_rad: 0.0,
        max_handle_angle_rad: 0.0,
        unlatched_at_s: None,
        grasp: None,
        grasp_closed_at_s: None,
        palm_position_error_max: 0.0,
        palm_orientation_error_max: 0.0,
        palm_position_error_max_grasped: 0.0,
        trial: TrialFigures {
            min_com_margin: f64::INFINITY,
            ..TrialFigures::default()
        },
    };
    let mut targets = IkTargets::default();
    let mut next_arrival = 0;
    let wall = Instant::now();
    let mut ticks_run = 0;
    for tick in 0..steps {
        let t = tick as f64 * plant_dt;
        if chain.is_ik_tick(tick) {
            targets = palm_targets(hand, script.target(t));
        }
        chain.control(
            &model,
            &mut *plant,
            tick,
            t,
            &targets,
            None,
            &mut figures.trial,
            false,
        )?;
        plant.step();
        ticks_run = tick + 1;

        let t = ticks_run as f64 * plant_dt;
        while next_arrival < script.segments.len() && script.arrival(next_arrival) <= t + 1e-9 {
            match script.segments[next_arrival].2 {
                Some(GripperAction::Close) => {
                    plant.set_gripper(hand, GripperCommand::Closed);
                    figures.grasp = plant.last_grasp_attempt(hand);
                    figures.grasp_closed_at_s = Some(t);
                }
                Some(GripperAction::Open) => plant.set_gripper(hand, GripperCommand::Open),
                None => {}
            }
            next_arrival += 1;
        }
        balance.record(&model, &*plant, &chain.polygon, &mut figures.trial);
        let reference = script.segment(t);
        let reference = reference.1.sample(t - reference.0).pose;
        let palm_now = plant.frame_pose(palm);
        let position_error = (palm_now.translation.vector - reference.translation.vector).norm();
        figures.palm_position_error_max = figures.palm_position_error_max.max(position_error);
        figures.palm_orientation_error_max = figures
            .palm_orientation_error_max
            .max(geodesic_angle(&palm_now.rotation, &reference.rotation));
        if plant.held_door(hand).is_some() {
            figures.palm_position_error_max_grasped =
                figures.palm_position_error_max_grasped.max(position_error);
        }
        if let Some(state) = plant.door_state(door_id) {
            figures.max_opening_rad = figures.max_opening_rad.max(state.opening_angle_rad);
            figures.max_handle_angle_rad = figures.max_handle_angle_rad.max(state.handle_angle_rad);
            if !state.latched && figures.unlatched_at_s.is_none() {
                figures.unlatched_at_s = Some(t);
            }
            if state.opening_angle_rad >= success_angle {
                figures.opened_at_s = Some(t);
                break;
            }
        }
        if figures.trial.fell {
            break;
        }
    }
    let trial = &mut figures.trial;
    trial.simulated_seconds = ticks_run as f64 * plant_dt;
    trial.wall_seconds = wall.elapsed().as_secs_f64();
    trial.real_time_factor = trial.simulated_seconds / trial.wall_seconds.max(1e-9);
    trial.wbc_failures = chain.wbc_failures();
    Ok(figures)
}
