//! Assisted door opening end to end (issue 6): a scripted operator drives the assistance, the
//! assistance drives the robot, the robot opens the door on the plant.
//!
//! The chain per base tick: the head camera ([`FiducialEstimator`], seeded noise, occlusion by
//! the door's own boxes) sees the marker on the leaf; every IK tick the [`ScriptedOperator`]
//! reads the assistance panel (its state) and acts, the [`Autonomy`] turns its input, the
//! object estimate and the robot's own palm into a palm target and gripper commands, the
//! [`ControlChain`] tracks the target on the plant (rapier or MuJoCo, [`PlantConfig::backend`]). Ground truth enters only the plant,
//! the camera model (where the marker really is) and the figures.
//!
//! The scripted operator stands for the synthetic operators of issue 7: when the panel shows
//! it presses the assist button after a reaction time, starts a demonstration-like reach toward
//! the task it intends (its goal taken from the scene as a person would see it), accepts the
//! preview after a judging delay and holds the joystick at full tilt.

use crate::assist::palm_targets;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::door_opening::{
    DoorRunError, door_kinematics, fingers_in_palm, hand_for_handle, template_for,
};
use super::door_tasks::{
    DemonstrationSpec, DoorTask, DoorTaskError, DoorTaskLibrary, HumanReach, door_gaze_point,
    door_task_goal, learn_door_tasks, palm_frame, standing_and_looking,
};
use super::scripted::{BalanceMonitor, ControlChain, TrialError, TrialFigures, load_model};
use super::statistics::mean_sd;
use crate::assist::{
    AffordanceTemplate, AssistState, Autonomy, AutonomySettings, DoorKinematics, Event,
    GripperAction, LogEntry, OperatorInput, RobotView,
};
use crate::control::{IkSettings, IkTargets, WbcSettings};
use crate::perception::{FiducialEstimator, OccluderHandle, Occluders, PerceptionError};
use crate::pose::{Pose, geodesic_angle};
use crate::random::{derive_seed, uniform};
use crate::robot::{FrameIndex, Model};
use crate::scenario::{Door, Scenario, StartPose, WorldObject, load_scenario, urdf_path};
use crate::sim::{
    DoorGeometry, DoorId, GraspAttempt, GripperCommand, Plant, PlantConfig, Side, WorldBox,
    WorldObjectId, build_plant,
};
use nalgebra::Vector3;

/// Simulated seconds an assisted run may take before it counts as failed (the acceptance of
/// issue 6 asks only that the door opens; the study's limit is the scenario's).
pub const ASSISTED_TIME_LIMIT_S: f64 = 30.0;

/// How the scripted operator acts.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedOperatorSpec {
    /// The task it means to do.
    pub task: DoorTask,
    /// From the panel showing to pressing the button, uniform, s. Default 0.25–0.45 (simple
    /// reaction ≈ 0.25 s, Card, Moran & Newell 1983, plus reading the panel).
    pub press_after_s: (f64, f64),
    /// From the press to starting to move, uniform, s. Default 0.2–0.4.
    pub move_after_s: (f64, f64),
    /// From the preview showing to accepting it, uniform, s. Default 0.5–1.0.
    pub accept_after_s: (f64, f64),
    /// Its reaches vary like the demonstrator's (durations and bulge of this spec).
    pub reach: DemonstrationSpec,
}

impl Default for ScriptedOperatorSpec {
    fn default() -> Self {
        ScriptedOperatorSpec {
            task: DoorTask::OpenLever,
            press_after_s: (0.25, 0.45),
            move_after_s: (0.2, 0.4),
            accept_after_s: (0.5, 1.0),
            reach: DemonstrationSpec::default(),
        }
    }
}

/// The scripted operator of one run (module documentation).
#[derive(Debug, Clone)]
pub struct ScriptedOperator {
    reach: HumanReach,
    press_after: f64,
    move_after: f64,
    accept_after: f64,
    panel_seen_at: Option<f64>,
    pressed_at: Option<f64>,
    preview_seen_at: Option<f64>,
    accepted: bool,
}

impl ScriptedOperator {
    /// An operator whose hand rests at `hand` and who reaches for `goal` (world).
    pub fn draw(
        hand: Pose,
        goal: Pose,
        spec: &ScriptedOperatorSpec,
        rng: &mut ChaCha8Rng,
    ) -> ScriptedOperator {
        let mut draw = |(lo, hi): (f64, f64)| uniform(rng, lo, hi);
        let press_after = draw(spec.press_after_s);
        let move_after = draw(spec.move_after_s);
        let accept_after = draw(spec.accept_after_s);
        ScriptedOperator {
            reach: HumanReach::draw(hand, goal, &spec.reach, rng),
            press_after,
            move_after,
            accept_after,
            panel_seen_at: None,
            pressed_at: None,
            preview_seen_at: None,
            accepted: false,
        }
    }

    /// What it does at `t` s, seeing the panel in `state`.
    pub fn input(&mut self, t: f64, state: AssistState) -> OperatorInput {
        let moving_since = self.pressed_at.map(|p| p + self.move_after);
        let hand = match moving_since {
            Some(t0) if t >= t0 => self.reach.pose(t - t0),
            _ => self.reach.start,
        };
        let mut input = OperatorInput::hand_only(hand);
        match state {
            AssistState::Available if self.pressed_at.is_none() => {
                let seen = *self.panel_seen_at.get_or_insert(t);
                if t - seen >= self.press_after {
                    input.assist_pressed = true;
                    self.pressed_at = Some(t);
                }
            }
            AssistState::Previewing if !self.accepted => {
                let seen = *self.preview_seen_at.get_or_insert(t);
                if t - seen >= self.accept_after {
                    input.accept = true;
                    self.accepted = true;
                }
            }
            AssistState::Executing | AssistState::Affordance | AssistState::Done => {
                input.tilt = 1.0;
            }
            _ => {}
        }
        input
    }
}

/// Settings of the assisted runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistedRunOptions {
    pub time_limit_s: f64,
    pub ik: IkSettings,
    pub wbc: WbcSettings,
    pub plant: PlantConfig,
    pub templates: PathBuf,
    pub autonomy: AutonomySettings,
    pub demonstrations: DemonstrationSpec,
    pub operator: ScriptedOperatorSpec,
}

impl Default for AssistedRunOptions {
    fn default() -> Self {
        AssistedRunOptions {
            time_limit_s: ASSISTED_TIME_LIMIT_S,
            ik: IkSettings::default(),
            wbc: WbcSettings::default(),
            plant: PlantConfig::default(),
            templates: super::door_opening::affordance_dir(),
            autonomy: AutonomySettings::default(),
            demonstrations: DemonstrationSpec::default(),
            operator: ScriptedOperatorSpec::default(),
        }
    }
}

/// Why an assisted run could not start.
#[derive(Debug, thiserror::Error)]
pub enum AssistedRunError {
    #[error(transparent)]
    Door(#[from] DoorRunError),
    #[error(transparent)]
    Tasks(#[from] DoorTaskError),
    #[error(transparent)]
    Perception(#[from] PerceptionError),
    #[error(transparent)]
    Autonomy(#[from] crate::assist::AutonomyError),
}

impl From<TrialError> for AssistedRunError {
    fn from(e: TrialError) -> Self {
        AssistedRunError::Door(DoorRunError::Trial(e))
    }
}

/// What one assisted run did (times in simulated s from the start).
#[derive(Debug, Clone, PartialEq)]
pub struct AssistedRunFigures {
    pub start_pose: String,
    pub seed: u64,
    pub intended: DoorTask,
    /// The recognized task (`None`: never recognized).
    pub recognized: Option<DoorTask>,
    /// Its estimated pace and the observed samples it was predicted from.
    pub recognized_speed: Option<f64>,
    pub recognized_from_samples: Option<usize>,
    /// Its log-likelihood lead over the runner-up.
    pub recognized_gap: Option<f64>,
    /// Predictions that came out ambiguous before the decision.
    pub ambiguous_predictions: usize,
    /// Error of the object estimate the reference was placed with (ground truth vs estimate).
    pub object_position_error_m: Option<f64>,
    pub object_orientation_error_rad: Option<f64>,
    /// The interface's transitions.
    pub events: Vec<Event>,
    /// When each state was entered first.
    pub available_at_s: Option<f64>,
    pub generating_at_s: Option<f64>,
    pub previewing_at_s: Option<f64>,
    pub executing_at_s: Option<f64>,
    pub affordance_at_s: Option<f64>,
    pub done_at_s: Option<f64>,
    /// Largest palm distance between the ghost's preview and the reference.
    pub preview_max_deviation_m: Option<f64>,
    /// Largest distance between the commanded and the measured palm while executing.
    pub max_tracking_deviation_m: f64,
    pub success_angle_rad: f64,
    pub opened_at_s: Option<f64>,
    pub unlatched_at_s: Option<f64>,
    pub max_opening_rad: f64,
    pub grasp: Option<GraspAttempt>,
    pub progress_at_end: f64,
    pub trial: TrialFigures,
}

impl AssistedRunFigures {
    pub fn opened(&self) -> bool {
        self.opened_at_s.is_some()
    }

    /// The figures as aligned text lines.
    pub fn render(&self) -> String {
        let time = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.3} s"));
        let mut s = String::new();
        s += &format!(
            "assisted run                start `{}`, seed {}, intends `{}`\n",
            self.start_pose,
            self.seed,
            self.intended.name()
        );
        s += &format!(
            "recognized                  {} (lead {}; {} ambiguous before; from {} samples, pace {})\n",
            self.recognized.map_or("nothing", |t| t.name()),
            self.recognized_gap
                .map_or("-".to_string(), |g| format!("{g:.1}")),
            self.ambiguous_predictions,
            self.recognized_from_samples
                .map_or("-".to_string(), |n| n.to_string()),
            self.recognized_speed
                .map_or("-".to_string(), |v| format!("{v:.3}"))
        );
        if let (Some(p), Some(a)) = (
            self.object_position_error_m,
            self.object_orientation_error_rad,
        ) {
            s += &format!(
                "object estimate error       {:.1} mm, {:.4} rad\n",
                p * 1e3,
                a
            );
        }
        s += &format!(
            "panel / motion / preview    {} / {} / {}\n",
            time(self.available_at_s),
            time(self.generating_at_s),
            time(self.previewing_at_s)
        );
        s += &format!(
            "execute / template / done   {} / {} / {}\n",
            time(self.executing_at_s),
            time(self.affordance_at_s),
            time(self.done_at_s)
        );
        s += &format!(
            "preview / tracking dev.     {} / {:.1} mm\n",
            self.preview_max_deviation_m
                .map_or("-".to_string(), |d| format!("{:.1} mm", d * 1e3)),
            self.max_tracking_deviation_m * 1e3
        );
        s += &format!(
            "opened past {:.3} rad        {} (unlatched {}, max {:.3} rad)\n",
            self.success_angle_rad,
            time(self.opened_at_s),
            time(self.unlatched_at_s),
            self.max_opening_rad
        );
        s += &self.trial.render();
        s
    }
}

/// A door's object model and the task library learned for it.
pub struct DoorLibrary {
    pub geometry: DoorGeometry,
    pub kinematics: DoorKinematics,
    pub template: AffordanceTemplate,
    pub library: DoorTaskLibrary,
}

/// The door's object model and its task library, learned from the demonstrator's recordings
/// around `starts` (the opening hand: the one on the lever's side of the first start pose).
/// Shared by [`AssistedDoorSetup::new`] and the training phase ([`super::training`]); uses
/// `options`' door plant settings, templates and demonstration spec.
pub fn learn_door_library(
    model: &Model,
    door: &Door,
    starts: &[StartPose],
    options: &AssistedRunOptions,
) -> Result<DoorLibrary, AssistedRunError> {
    let geometry = DoorGeometry::new(door, &options.plant.door).map_err(TrialError::from)?;
    let kinematics = door_kinematics(door, &geometry);
    let template = template_for(&options.templates, door.opening)?;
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
        &options.demonstrations,
    )?;
    Ok(DoorLibrary {
        geometry,
        kinematics,
        template,
        library,
    })
}

/// What every run on one scenario shares: the scenario, the robot, the door's object model
/// and the learned task library.
pub struct AssistedDoorSetup {
    pub(super) scenario_path: PathBuf,
    pub(super) scenario: Scenario,
    pub(super) model: Model,
    pub(super) urdf_text: String,
    pub(super) door_index: usize,
    pub(super) geometry: DoorGeometry,
    pub(super) kinematics: DoorKinematics,
    pub(super) template: AffordanceTemplate,
    pub(super) library: DoorTaskLibrary,
    pub(super) options: AssistedRunOptions,
}

impl AssistedDoorSetup {
    /// Loads the scenario and learns the door's tasks from the demonstrator's recordings.
    pub fn new(
        scenario_path: &Path,
        options: AssistedRunOptions,
    ) -> Result<AssistedDoorSetup, AssistedRunError> {
        if !(options.time_limit_s.is_finite() && options.time_limit_s > 0.0) {
            return Err(DoorRunError::TimeLimit(options.time_limit_s).into());
        }
        let scenario = load_scenario(scenario_path).map_err(DoorRunError::from)?;
        let (door_index, door) = scenario
            .objects
            .iter()
            .enumerate()
            .find_map(|(i, o)| match o {
                WorldObject::Door(d) => Some((i, d.clone())),
                _ => None,
            })
            .ok_or(DoorRunError::NoDoor {
                path: scenario_path.to_path_buf(),
            })?;
        if scenario.success.door_open_angle_rad.is_none() {
            return Err(DoorRunError::NoSuccessAngle {
                path: scenario_path.to_path_buf(),
            }
            .into());
        }
        let (model, urdf_text) = load_model(&urdf_path(&scenario, scenario_path))?;
        let DoorLibrary {
            geometry,
            kinematics,
            template,
            library,
        } = learn_door_library(&model, &door, &scenario.robot.start_poses, &options)?;
        Ok(AssistedDoorSetup {
            scenario_path: scenario_path.to_path_buf(),
            scenario,
            model,
            urdf_text,
            door_index,
            geometry,
            kinematics,
            template,
            library,
            options,
        })
    }

    pub fn library(&self) -> &DoorTaskLibrary {
        &self.library
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn options(&self) -> &AssistedRunOptions {
        &self.options
    }

    /// The robot model (what the recording draws with, [`crate::record`]).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The robot's URDF text (its visuals for the recording).
    pub fn urdf_text(&self) -> &str {
        &self.urdf_text
    }

    /// The scenario door's geometry.
    pub fn door_geometry(&self) -> &DoorGeometry {
        &self.geometry
    }

    /// One run from start pose `start_name` with `seed` (perception noise and the operator's
    /// draws), the operator intending `intended`.
    pub fn run(
        &self,
        start_name: &str,
        intended: DoorTask,
        seed: u64,
    ) -> Result<AssistedRunFigures, AssistedRunError> {
        self.run_until(start_name, intended, seed, false)
    }

    /// [`Self::run`], stopping at the preview when `recognition_only` (for recognition
    /// statistics: what happens after does not depend on which task was meant).
    pub fn run_until(
        &self,
        start_name: &str,
        intended: DoorTask,
        seed: u64,
        recognition_only: bool,
    ) -> Result<AssistedRunFigures, AssistedRunError> {
        let RunBench {
            start_index,
            start,
            palm,
            fingers,
            mut plant,
            door_id,
            mut camera,
            mut chain,
            mut balance,
            mut autonomy,
        } = self.bench(start_name)?;
        let options = &self.options;
        let model = &self.model;
        let hand = self.library.hand;
        let t_world_door = self.geometry.door_pose;
        let plant_dt = plant.dt();
        let key = start_index as u64;
        let mut perception_rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[key, 0]));
        let mut operator_rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[key, 1]));
        let goal =
            t_world_door * door_task_goal(intended, &self.kinematics, &self.template, &fingers)?;
        let mut operator = ScriptedOperator::draw(
            plant.frame_pose(palm),
            goal,
            &options.operator,
            &mut operator_rng,
        );
        let success_angle = self
            .scenario
            .success
            .door_open_angle_rad
            .unwrap_or(f64::INFINITY);
        let mut figures = AssistedRunFigures {
            start_pose: start.name.clone(),
            seed,
            intended,
            recognized: None,
            recognized_speed: None,
            recognized_from_samples: None,
            recognized_gap: None,
            ambiguous_predictions: 0,
            object_position_error_m: None,
            object_orientation_error_rad: None,
            events: Vec::new(),
            available_at_s: None,
            generating_at_s: None,
            previewing_at_s: None,
            executing_at_s: None,
            affordance_at_s: None,
            done_at_s: None,
            preview_max_deviation_m: None,
            max_tracking_deviation_m: 0.0,
            success_angle_rad: success_angle,
            opened_at_s: None,
            unlatched_at_s: None,
            max_opening_rad: 0.0,
            grasp: None,
            progress_at_end: 0.0,
            trial: TrialFigures {
                min_com_margin: f64::INFINITY,
                ..TrialFigures::default()
            },
        };
        let steps = (options.time_limit_s / plant_dt).round() as u64;
        let mut targets = IkTargets::default();
        let mut leaf_pose = t_world_door;
        let wall = Instant::now();
        let mut ticks_run = 0;
        for tick in 0..steps {
            let t = tick as f64 * plant_dt;
            camera.observe(tick, &*plant, &leaf_pose, &mut perception_rng);
            if chain.is_ik_tick(tick) {
                let input = operator.input(t, autonomy.state());
                let object = camera.estimate();
                let palm_now = plant.frame_pose(palm);
                let command = autonomy.step(
                    tick,
                    &input,
                    &RobotView {
                        object: object.as_ref(),
                        palm: &palm_now,
                        ghost_q: chain.ghost_configuration(),
                    },
                );
                targets = palm_targets(hand, command.palm);
                match command.gripper {
                    Some(GripperAction::Close) => {
                        plant.set_gripper(hand, GripperCommand::Closed);
                        figures.grasp = plant.last_grasp_attempt(hand);
                    }
                    Some(GripperAction::Open) => plant.set_gripper(hand, GripperCommand::Open),
                    None => {}
                }
            }
            chain.control(
                model,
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
            balance.record(model, &*plant, &chain.polygon, &mut figures.trial);
            let t = ticks_run as f64 * plant_dt;
            if let Some(state) = plant.door_state(door_id) {
                leaf_pose = state.leaf_pose;
                figures.max_opening_rad = figures.max_opening_rad.max(state.opening_angle_rad);
                if !state.latched && figures.unlatched_at_s.is_none() {
                    figures.unlatched_at_s = Some(t);
                }
                if state.opening_angle_rad >= success_angle {
                    figures.opened_at_s = Some(t);
                    break;
                }
            }
            if figures.trial.fell || (recognition_only && autonomy.recognized().is_some()) {
                break;
            }
        }
        let seconds = |tick: u64| tick as f64 * plant_dt;
        for event in autonomy.events() {
            let slot = match event.to {
                AssistState::Available => &mut figures.available_at_s,
                AssistState::Generating => &mut figures.generating_at_s,
                AssistState::Previewing => &mut figures.previewing_at_s,
                AssistState::Executing => &mut figures.executing_at_s,
                AssistState::Affordance => &mut figures.affordance_at_s,
                AssistState::Done => &mut figures.done_at_s,
                _ => continue,
            };
            slot.get_or_insert(seconds(event.tick));
        }
        figures.events = autonomy.events().to_vec();
        for entry in autonomy.log() {
            match entry {
                LogEntry::Ambiguous { .. } if figures.recognized.is_none() => {
                    figures.ambiguous_predictions += 1
                }
                LogEntry::Recognized(r) if figures.recognized.is_none() => {
                    figures.recognized = DoorTask::ALL.get(r.task).copied();
                    figures.recognized_speed = Some(r.speed);
                    figures.recognized_from_samples = Some(r.observed_samples);
                    figures.recognized_gap = Some(r.log_likelihood_gap);
                    figures.object_position_error_m = Some(
                        (r.t_world_object.translation.vector - t_world_door.translation.vector)
                            .norm(),
                    );
                    figures.object_orientation_error_rad = Some(geodesic_angle(
                        &r.t_world_object.rotation,
                        &t_world_door.rotation,
                    ));
                }
                _ => {}
            }
        }
        figures.preview_max_deviation_m = autonomy.preview().map(|p| p.max_deviation_m);
        figures.max_tracking_deviation_m = autonomy.tracking_deviation_m().1;
        figures.progress_at_end = autonomy.progress();
        let trial = &mut figures.trial;
        trial.simulated_seconds = ticks_run as f64 * plant_dt;
        trial.wall_seconds = wall.elapsed().as_secs_f64();
        trial.real_time_factor = trial.simulated_seconds / trial.wall_seconds.max(1e-9);
        trial.wbc_failures = chain.wbc_failures();
        Ok(figures)
    }
}

/// What one run on the plant needs, built the same way for every run of a setup: the robot
/// standing at a start pose and looking at the door, the door, the head camera, the control
/// chain (its palm tasks tracking the ghost's palms) and the autonomy.
pub(super) struct RunBench<'a> {
    pub start_index: usize,
    pub start: &'a StartPose,
    pub palm: FrameIndex,
    pub fingers: Vector3<f64>,
    pub plant: Box<dyn Plant>,
    pub door_id: DoorId,
    pub camera: DoorCamera,
    pub chain: ControlChain,
    pub balance: BalanceMonitor,
    pub autonomy: Autonomy,
}

/// The head camera watching the door's marker, with the door's boxes as occluders.
pub(super) struct DoorCamera {
    frame: FrameIndex,
    estimator: FiducialEstimator,
    boxes: Vec<WorldBox>,
    occluders: Occluders,
    handles: Vec<OccluderHandle>,
}

impl DoorCamera {
    /// On a camera frame tick: moves the occluders with the plant's boxes and observes the
    /// marker on the leaf at `leaf_pose` (ground truth, from the runner).
    pub fn observe(
        &mut self,
        tick: u64,
        plant: &dyn Plant,
        leaf_pose: &Pose,
        rng: &mut ChaCha8Rng,
    ) {
        if !self.estimator.camera().is_frame_tick(tick) {
            return;
        }
        plant.world_boxes_into(&mut self.boxes);
        for (h, b) in self.handles.iter().zip(&self.boxes) {
            self.occluders.set_pose(*h, &b.pose);
        }
        let camera = plant.frame_pose(self.frame);
        self.estimator
            .observe(tick, &camera, leaf_pose, &self.occluders, rng);
    }

    /// Perception's current estimate of the door's pose (`None`: not seen).
    pub fn estimate(&self) -> Option<Pose> {
        self.estimator.estimate().map(|e| e.t_world_object)
    }

    /// The camera's frame (the operator's viewpoint).
    pub fn frame(&self) -> FrameIndex {
        self.frame
    }
}

impl AssistedDoorSetup {
    /// The [`RunBench`] for start pose `start_name`.
    pub(super) fn bench(&self, start_name: &str) -> Result<RunBench<'_>, AssistedRunError> {
        let starts = &self.scenario.robot.start_poses;
        let (start_index, start) = starts
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == start_name)
            .ok_or_else(|| DoorRunError::UnknownStart {
                path: self.scenario_path.clone(),
                name: start_name.to_string(),
                available: starts.iter().map(|s| s.name.clone()).collect(),
            })?;
        let options = &self.options;
        let model = &self.model;
        let hand = self.library.hand;
        let palm = palm_frame(model, hand)?;
        let frame = model
            .frame_index("HEAD_CAMERA")
            .ok_or(TrialError::MissingFrame("HEAD_CAMERA"))?;
        let gaze = door_gaze_point(
            &self.geometry.door_pose,
            &self.kinematics,
            &self.geometry.marker_in_leaf,
        );
        let q0 = standing_and_looking(model, start, &gaze)?;
        let (plant, ids) = build_plant(
            model.clone(),
            &self.urdf_text,
            options.plant.clone(),
            &q0,
            &self.scenario.objects,
        )
        .map_err(TrialError::from)?;
        let door_id = match ids.get(self.door_index) {
            Some(WorldObjectId::Door(id)) => *id,
            _ => {
                return Err(DoorRunError::NoDoor {
                    path: self.scenario_path.clone(),
                }
                .into());
            }
        };
        let estimator = FiducialEstimator::for_door(&self.scenario, self.door_index)?;
        let mut boxes: Vec<WorldBox> = Vec::new();
        plant.world_boxes_into(&mut boxes);
        let mut occluders = Occluders::new();
        let handles = boxes
            .iter()
            .map(|b| occluders.insert_box(&b.half_extents, &b.pose))
            .collect();
        let fingers = fingers_in_palm(model, palm);
        let autonomy = Autonomy::new(
            model,
            self.library.tasks.clone(),
            self.kinematics.clone(),
            hand,
            palm,
            fingers,
            AutonomySettings {
                control_dt: options.ik.dt,
                ik: options.ik.clone(),
                ..options.autonomy.clone()
            },
            &q0,
        )?;
        let mut chain = ControlChain::new(
            model,
            options.ik.clone(),
            options.wbc.clone(),
            &q0,
            plant.dt(),
        )?;
        // The operator keeps looking at the door: the gaze is the posture the IK returns to.
        chain.set_privileged_posture(&q0)?;
        // The whole-body controller's palm task tracks the ghost's palm, not the operator's
        // hand: when the IK lags a fast, rotating reach (up to 0.15 m here), a palm task pulling
        // ahead of the posture backbone tipped the robot backward from the centre pose.
        chain.palms_from_ghost = Some(super::scripted::GhostPalms::new(model)?);
        let balance = BalanceMonitor::new(model, &*plant)?;
        Ok(RunBench {
            start_index,
            start,
            palm,
            fingers,
            plant,
            door_id,
            camera: DoorCamera {
                frame,
                estimator,
                boxes,
                occluders,
                handles,
            },
            chain,
            balance,
            autonomy,
        })
    }
}

/// One sweep row: a start pose's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    pub start_pose: String,
    pub runs: Vec<AssistedRunFigures>,
    /// Recognition-only runs with the operator meaning `push-leaf`.
    pub push_leaf_runs: Vec<AssistedRunFigures>,
}

/// Runs `runs` seeded assisted door openings (seeds 1..=runs) and as many recognition-only
/// runs meaning the other task from every start pose, in parallel on the current rayon pool;
/// results in start-pose and seed order whatever the thread count.
pub fn sweep(
    setup: &AssistedDoorSetup,
    runs: u64,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<SweepRow>, AssistedRunError> {
    use rayon::prelude::*;
    let starts: Vec<String> = setup
        .scenario
        .robot
        .start_poses
        .iter()
        .map(|s| s.name.clone())
        .collect();
    let jobs: Vec<(usize, DoorTask, u64)> = (0..starts.len())
        .flat_map(|s| {
            (1..=runs).flat_map(move |seed| {
                [
                    (s, DoorTask::OpenLever, seed),
                    (s, DoorTask::PushLeaf, seed),
                ]
            })
        })
        .collect();
    let results: Vec<Result<AssistedRunFigures, AssistedRunError>> = jobs
        .par_iter()
        .map(|&(s, task, seed)| {
            let r = setup.run_until(&starts[s], task, seed, task != DoorTask::OpenLever);
            progress.inc(1);
            r
        })
        .collect();
    let mut rows: Vec<SweepRow> = starts
        .iter()
        .map(|s| SweepRow {
            start_pose: s.clone(),
            runs: Vec::new(),
            push_leaf_runs: Vec::new(),
        })
        .collect();
    for ((s, task, _), result) in jobs.iter().zip(results) {
        let figures = result?;
        match task {
            DoorTask::OpenLever => rows[*s].runs.push(figures),
            DoorTask::PushLeaf => rows[*s].push_leaf_runs.push(figures),
        }
    }
    Ok(rows)
}

/// The sweep as a Markdown report (simulated quantities only: byte-identical across machines
/// and thread counts).
pub fn render_sweep(scenario: &str, rows: &[SweepRow]) -> String {
    let mut s = String::new();
    s += "# Assisted door opening: seeded end-to-end runs\n\n";
    s += &format!(
        "Generated by `teleassist assist-sweep {scenario} --runs {}`. Each run: the scripted \
         operator (src/study/assisted_door.rs) presses assist when the panel shows, makes a \
         demonstration-like reach toward the lever, accepts the preview and holds full tilt; the \
         assistance recognizes the task among the door's two (`open-lever`, `push-leaf`), \
         conditions its ProMP on the observed prefix and on the goal in the estimated door frame \
         (head camera, the scenario's fiducial noise), blends into the push-lever-door template \
         and the robot opens the door on the rapier plant. Seeds 1..N set the perception noise \
         and the operator's draws. Times are simulated seconds from the start of the run.\n\n",
        rows.first().map_or(0, |r| r.runs.len())
    );
    s += "| start | opened | time to open, mean (SD) [min, max] s | recognized `open-lever` | ambiguous first | object error mean / max mm | preview dev. max mm | tracking dev. max mm | fell |\n";
    s += "|---|---|---|---|---|---|---|---|---|\n";
    for row in rows {
        let n = row.runs.len();
        let opened: Vec<f64> = row.runs.iter().filter_map(|r| r.opened_at_s).collect();
        let (mean, sd) = mean_sd(&opened);
        let min = opened.iter().copied().fold(f64::INFINITY, f64::min);
        let max = opened.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let correct = row
            .runs
            .iter()
            .filter(|r| r.recognized == Some(DoorTask::OpenLever))
            .count();
        let ambiguous = row
            .runs
            .iter()
            .filter(|r| r.ambiguous_predictions > 0)
            .count();
        let errors: Vec<f64> = row
            .runs
            .iter()
            .filter_map(|r| r.object_position_error_m)
            .collect();
        let (error_mean, _) = mean_sd(&errors);
        let error_max = errors.iter().copied().fold(0.0, f64::max);
        let preview = row
            .runs
            .iter()
            .filter_map(|r| r.preview_max_deviation_m)
            .fold(0.0, f64::max);
        let tracking = row
            .runs
            .iter()
            .map(|r| r.max_tracking_deviation_m)
            .fold(0.0, f64::max);
        let fell = row.runs.iter().filter(|r| r.trial.fell).count();
        s += &format!(
            "| {} | {}/{n} ({:.0} %) | {mean:.3} ({sd:.3}) [{min:.3}, {max:.3}] | {correct}/{n} | {ambiguous}/{n} | {:.1} / {:.1} | {:.1} | {:.1} | {fell} |\n",
            row.start_pose,
            opened.len(),
            100.0 * opened.len() as f64 / n.max(1) as f64,
            error_mean * 1e3,
            error_max * 1e3,
            preview * 1e3,
            tracking * 1e3,
        );
    }
    s += "\n## Recognition in context: the operator means `push-leaf`\n\n";
    s += "Recognition-only runs (stopped at the preview) with the operator reaching for the leaf \
          instead of the lever, same seeds.\n\n";
    s += "| start | recognized `push-leaf` | recognized `open-lever` | never decided | ambiguous first |\n|---|---|---|---|---|\n";
    for row in rows {
        let n = row.push_leaf_runs.len();
        let count = |t: Option<DoorTask>| {
            row.push_leaf_runs
                .iter()
                .filter(|r| r.recognized == t)
                .count()
        };
        let ambiguous = row
            .push_leaf_runs
            .iter()
            .filter(|r| r.ambiguous_predictions > 0)
            .count();
        s += &format!(
            "| {} | {}/{n} | {}/{n} | {}/{n} | {ambiguous}/{n} |\n",
            row.start_pose,
            count(Some(DoorTask::PushLeaf)),
            count(Some(DoorTask::OpenLever)),
            count(None),
        );
    }
    s += "\n## Failed runs\n\n";
    let mut any = false;
    for row in rows {
        for r in row.runs.iter().filter(|r| !r.opened()) {
            any = true;
            s += &format!(
                "- `{}` seed {}: recognized {}, fell {}, max opening {:.3} rad, grasp {}\n",
                r.start_pose,
                r.seed,
                r.recognized.map_or("nothing", |t| t.name()),
                r.trial.fell,
                r.max_opening_rad,
                match &r.grasp {
                    None => "never closed".to_string(),
                    Some(a) => format!("{:?}", a.outcome),
                }
            );
        }
    }
    if !any {
        s += "None.\n";
    }
    s
}
