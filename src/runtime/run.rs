//! [`run_trial`]: the one loop that steps a plant in a trial (module documentation of
//! [`super`]).

use std::time::Instant;

use nalgebra::{DVector, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::attempts::AttemptTracker;
use super::camera::DoorCamera;
use super::chain::ControlChain;
use super::error::RunError;
use super::metrics::{BalanceMonitor, TrialFigures};
use super::outcome::{AssistanceRecord, DoorFigures, PalmTracking, TrialOutcome, WallTimes};
use super::scene::{HISTORY_EVERY_TICKS, SceneTrack, TrialSample};
use super::setup::TrialSetup;
use super::spec::TrialSpec;
use super::truth::{GroundTruth, sealed};
use crate::assist::{AssistState, Autonomy, AutonomySettings, GripperAction, RobotView};
use crate::control::ik::{CHEST, palm_frame_name};
use crate::control::{FrameTarget, IkTargets};
use crate::operator::{Command, DisplayedScene, Operator, SettleGoals};
use crate::pose::{Pose, geodesic_angle};
use crate::random::derive_seed;
use crate::robot::{
    Data, Force, FrameIndex, HEAD_CAMERA, MissingFrame, Model, fingers_in_palm,
    frames_forward_kinematics,
};
use crate::sim::{DoorState, GripperCommand, Plant, Side, WorldObjectId, build_plant};

/// The frames a trial shows its driver and measures.
struct Frames {
    palms: [FrameIndex; 2],
    chest: FrameIndex,
    eye: Option<FrameIndex>,
}

impl Frames {
    fn new(model: &Model) -> Result<Frames, MissingFrame> {
        let frame = |name: &'static str| model.frame_index(name).ok_or(MissingFrame(name));
        Ok(Frames {
            palms: [
                frame(palm_frame_name(Side::Left))?,
                frame(palm_frame_name(Side::Right))?,
            ],
            chest: frame(CHEST)?,
            eye: model.frame_index(HEAD_CAMERA),
        })
    }
}

/// What the driver is shown of the plant, the door and the assistance at `t`.
#[allow(clippy::too_many_arguments)]
fn displayed_scene<'a>(
    t: f64,
    plant: &dyn Plant,
    frames: &Frames,
    hand: Side,
    gripper_closed: bool,
    door: Option<(&Pose, &DoorState)>,
    panel: AssistState,
    preview: Option<&'a [Pose]>,
) -> DisplayedScene<'a> {
    let palms = frames.palms.map(|f| plant.frame_pose(f));
    // Without a head camera the operator looks from the pelvis.
    let eye = frames.eye.map_or_else(
        || plant.body_pose(0).translation.vector,
        |f| plant.frame_pose(f).translation.vector,
    );
    let (door, lever, leaf) = door.map_or((Pose::identity(), 0.0, 0.0), |(pose, state)| {
        (*pose, state.handle_angle_rad, state.opening_angle_rad)
    });
    DisplayedScene {
        time_s: t,
        eye,
        palm: palms[hand.index()],
        palms,
        chest: plant.frame_pose(frames.chest),
        gripper_closed,
        door,
        lever_angle_rad: lever,
        leaf_angle_rad: leaf,
        panel,
        preview,
    }
}

/// The settled-pose figures of a scripted driver's goals.
struct SettleMeasure {
    goals: SettleGoals,
    position_sq: f64,
    orientation_sq: f64,
    samples: u64,
    position_max: f64,
    orientation_max: f64,
}

impl SettleMeasure {
    fn new(goals: SettleGoals) -> SettleMeasure {
        SettleMeasure {
            goals,
            position_sq: 0.0,
            orientation_sq: 0.0,
            samples: 0,
            position_max: 0.0,
            orientation_max: 0.0,
        }
    }

    /// Measures the palms after a step at `t`.
    fn record(&mut self, t: f64, plant: &dyn Plant, frames: &Frames) {
        if t < self.goals.from_s - 1e-9 {
            return;
        }
        for side in 0..2 {
            let Some(goal) = self.goals.palms[side] else {
                continue;
            };
            let palm = plant.frame_pose(frames.palms[side]);
            let position = (palm.translation.vector - goal.translation.vector).norm();
            let orientation = geodesic_angle(&palm.rotation, &goal.rotation);
            self.position_max = self.position_max.max(position);
            self.orientation_max = self.orientation_max.max(orientation);
            self.position_sq += position * position;
            self.orientation_sq += orientation * orientation;
            self.samples += 1;
        }
    }

    /// Writes the figures at the end of the trial (`ghost_q`: the IK's last ghost).
    fn finish(
        &self,
        model: &Model,
        plant: &dyn Plant,
        frames: &Frames,
        ghost_q: &DVector<f64>,
        figures: &mut TrialFigures,
    ) {
        if self.samples > 0 {
            let n = self.samples as f64;
            figures.palm_position_error_max = Some(self.position_max);
            figures.palm_orientation_error_max = Some(self.orientation_max);
            figures.palm_position_error_rms = Some((self.position_sq / n).sqrt());
            figures.palm_orientation_error_rms = Some((self.orientation_sq / n).sqrt());
        }
        if let Some(goal) = self.goals.chest {
            let chest_now = plant.frame_pose(frames.chest).rotation;
            figures.chest_orientation_error_end = Some(geodesic_angle(&chest_now, &goal));
            let mut data = Data::new(model);
            frames_forward_kinematics(model, &mut data, ghost_q);
            let ghost_chest: UnitQuaternion<f64> = data.o_m_f[frames.chest].to_isometry().rotation;
            figures.ghost_chest_orientation_error_end = Some(geodesic_angle(&ghost_chest, &goal));
        }
    }
}

/// Runs one trial of `setup` as `spec` says, driven by `operator`: the only loop in the crate
/// that steps a plant in a trial.
///
/// Per base tick: the head camera observes the door's marker (with the assistance); every
/// control tick the driver sees the [`DisplayedScene`] and acts, its controllers' input going
/// through the assistance (which passes the hand through in direct control) or its stream
/// setting the targets itself, and the gripper commands begin and end attempts; the chain
/// tracks the targets on the plant; after the step the metrics read the plant. The driver and
/// the assistance run [`sealed`] from the door's ground truth. The trial ends when the door is
/// open past the success angle, when the robot falls ([`TrialSpec::stop_on_fall`]), at
/// recognition ([`TrialSpec::stop_at_recognition`]) or at the time limit.
pub fn run_trial(
    setup: &TrialSetup,
    spec: &TrialSpec,
    operator: &mut dyn Operator,
) -> Result<TrialOutcome, RunError> {
    let time_limit_s = spec.time_limit_s;
    if !(time_limit_s.is_finite() && time_limit_s > 0.0) {
        return Err(RunError::TimeLimit(time_limit_s));
    }
    let settings = &setup.settings;
    let model = &setup.model;
    let (start_index, start) = setup.start(&spec.start_pose)?;
    let hand = setup.hand_at(start);
    let frames = Frames::new(model)?;
    let palm = frames.palms[hand.index()];
    let q0 = setup.initial_configuration(start)?;
    let (mut plant, ids) = build_plant(
        model.clone(),
        &setup.urdf_text,
        settings.plant.clone(),
        &q0,
        &setup.objects,
    )?;
    let door_id = match &setup.door {
        Some(door) => match ids.get(door.index) {
            Some(WorldObjectId::Door(id)) => Some(*id),
            _ => {
                return Err(RunError::NoDoor {
                    path: setup.source.clone(),
                });
            }
        },
        None => None,
    };
    let (mut camera, mut autonomy) = match (&setup.assistance, &setup.door) {
        (Some(assistance), Some(door)) => {
            let eye = frames.eye.ok_or(MissingFrame(HEAD_CAMERA))?;
            let camera = DoorCamera::new(eye, assistance.estimator.clone(), &*plant);
            let autonomy = Autonomy::new(
                model,
                assistance.library.tasks.clone(),
                door.kinematics.clone(),
                hand,
                palm,
                fingers_in_palm(model, palm),
                AutonomySettings {
                    control_dt: settings.ik.dt,
                    ik: settings.ik.clone(),
                    ..settings.autonomy.clone()
                },
                &q0,
            )?;
            (Some(camera), Some(autonomy))
        }
        _ => (None, None),
    };
    let plant_dt = plant.dt();
    let mut chain = ControlChain::new(
        model,
        settings.ik.clone(),
        settings.wbc.clone(),
        &q0,
        plant_dt,
    )?;
    if autonomy.is_some() {
        // The operator keeps looking at the door: the gaze is the posture the IK returns to.
        chain.set_privileged_posture(&q0)?;
        // The whole-body controller's palm task tracks the ghost's palm, not the operator's
        // hand: when the IK lags a fast, rotating reach (up to 0.15 m here), a palm task pulling
        // ahead of the posture backbone tipped the robot backward from the centre pose.
        chain.track_ghost_palms(model)?;
    }
    let mut balance = BalanceMonitor::new(model, &*plant)?;

    let key = start_index as u64;
    let mut perception_rng = ChaCha8Rng::seed_from_u64(derive_seed(spec.seed, &[key, 0]));
    let t_world_door = setup
        .door
        .as_ref()
        .map_or_else(Pose::identity, |d| d.geometry.door_pose);
    let success_angle = setup
        .door
        .as_ref()
        .map_or(f64::INFINITY, |d| d.success_angle_rad);
    let opening_direction = setup.door.as_ref().map_or_else(Vector3::zeros, |d| {
        let k = &d.kinematics;
        let moved = k.grasp_in_object(0.1, 0.0).translation.vector
            - k.grasp_in_object(0.0, 0.0).translation.vector;
        t_world_door.rotation * moved.normalize()
    });
    let mut attempts = AttemptTracker::new(opening_direction);
    let mut figures = TrialFigures {
        min_com_margin: f64::INFINITY,
        ..TrialFigures::default()
    };
    let mut door = match door_id {
        Some(id) => Some(GroundTruth::new(plant.door_state(id).ok_or_else(|| {
            RunError::NoDoor {
                path: setup.source.clone(),
            }
        })?)),
        None => None,
    };
    let mut door_figures = door_id.map(|_| DoorFigures::default());
    let mut palm_tracking = PalmTracking::default();
    let steps = (time_limit_s / plant_dt).round() as u64;
    let keep_scene = spec.record.scene && door.is_some();
    let keep_history = spec.record.history || spec.record.scene;
    let mut scene_track =
        keep_scene.then(|| SceneTrack::with_capacity(model.nq(), history_len(steps)));
    let mut history = Vec::with_capacity(if keep_history { history_len(steps) } else { 0 });
    if spec.record.wbc_tick_times {
        figures
            .wbc_tick_seconds
            .reserve(chain.wbc_ticks_in(steps) as usize);
    }
    let mut preview_path: Vec<Pose> = Vec::with_capacity(256);
    let mut ghost_data = Data::new(model);
    let mut targets = IkTargets::default();
    let mut palm_target: Option<FrameTarget> = None;
    let mut push_now: Option<Vector3<f64>> = None;
    let mut gripper_closed = false;

    let first_scene = displayed_scene(
        0.0,
        &*plant,
        &frames,
        hand,
        false,
        door.as_ref().map(|d| (&t_world_door, d.get())),
        AssistState::Disengaged,
        None,
    );
    operator.begin(&first_scene);
    let mut settle = operator.settle_goals().map(SettleMeasure::new);

    let trial_started = Instant::now();
    let mut wall = WallTimes::default();
    let mut opened_at = None;
    let mut ticks_run = 0;
    for tick in 0..steps {
        let t = tick as f64 * plant_dt;
        if let (Some(camera), Some(door)) = (camera.as_mut(), door.as_ref()) {
            camera.observe(tick, &*plant, &door.get().leaf_pose, &mut perception_rng);
        }
        if chain.is_ik_tick(tick) {
            // The ghost's path as displayed (a copy: the autonomy steps below).
            preview_path.clear();
            let panel = autonomy
                .as_ref()
                .map_or(AssistState::Disengaged, Autonomy::state);
            let preview_shown = panel == AssistState::Previewing;
            if let Some(p) = autonomy
                .as_ref()
                .and_then(Autonomy::preview)
                .filter(|_| preview_shown)
            {
                preview_path.extend_from_slice(&p.palm_spline);
            }
            let scene = displayed_scene(
                t,
                &*plant,
                &frames,
                hand,
                gripper_closed,
                door.as_ref().map(|d| (&t_world_door, d.get())),
                panel,
                preview_shown.then_some(preview_path.as_slice()),
            );
            let palm_now = scene.palm;
            let object = camera.as_ref().and_then(DoorCamera::estimate);
            let ghost_q = chain.ghost_configuration();
            let (input, palm_command, gripper) = sealed(|| {
                let started = Instant::now();
                let command = operator.act(&scene);
                let acted = Instant::now();
                wall.operator_s += (acted - started).as_secs_f64();
                match (command, autonomy.as_mut()) {
                    (Command::Controllers(input), Some(autonomy)) => {
                        let command = autonomy.step(
                            tick,
                            &input,
                            &RobotView {
                                object: object.as_ref(),
                                palm: &palm_now,
                                ghost_q,
                            },
                        );
                        wall.assistance_s += acted.elapsed().as_secs_f64();
                        (
                            Some(input),
                            IkTargets::palm(hand, command.palm),
                            command.gripper,
                        )
                    }
                    // Without an assistance the controller's hand is the palm target.
                    (Command::Controllers(input), None) => (
                        Some(input),
                        IkTargets::palm(hand, FrameTarget::pose(&input.hand)),
                        input.gripper,
                    ),
                    (Command::Stream { targets, gripper }, _) => (None, targets, gripper),
                }
            });
            targets = palm_command;
            palm_target = targets.palm_of(hand).copied();
            match gripper {
                Some(GripperAction::Close) if !gripper_closed => {
                    plant.set_gripper(hand, GripperCommand::Closed);
                    gripper_closed = true;
                    attempts.close(t, plant.last_grasp_attempt(hand), &palm_now);
                }
                Some(GripperAction::Open) if gripper_closed => {
                    plant.set_gripper(hand, GripperCommand::Open);
                    gripper_closed = false;
                    attempts.open(t);
                }
                _ => {}
            }
            push_now = spec
                .push
                .filter(|p| (p.from_s..p.until_s).contains(&t))
                .map(|p| p.force);
            if tick.is_multiple_of(HISTORY_EVERY_TICKS) {
                let hand_input =
                    input.unwrap_or_else(|| crate::assist::OperatorInput::hand_only(palm_now));
                if let (Some(track), Some(door)) = (scene_track.as_mut(), door.as_ref()) {
                    let preview = autonomy
                        .as_ref()
                        .and_then(|a| a.preview().map(|p| (p, a.reference())));
                    track.push(
                        plant.configuration().as_slice(),
                        chain.ghost_configuration().as_slice(),
                        door.get(),
                        &hand_input,
                        preview,
                    );
                }
                if keep_history {
                    let state = door.as_ref().map(|d| *d.get());
                    history.push(TrialSample {
                        time_s: t,
                        hand: hand_input.hand,
                        palm_target: palm_target.map_or(palm_now, |p| p.to_pose()),
                        palm: palm_now,
                        ghost_palm: {
                            crate::robot::forward_kinematics(
                                model,
                                &mut ghost_data,
                                chain.ghost_configuration(),
                            );
                            crate::robot::update_frame_placement(model, &mut ghost_data, palm)
                                .to_isometry()
                        },
                        state: panel_after(autonomy.as_ref()),
                        gripper_closed,
                        lever_angle_rad: state.map_or(0.0, |s| s.handle_angle_rad),
                        leaf_angle_rad: state.map_or(0.0, |s| s.opening_angle_rad),
                        latched: state.is_some_and(|s| s.latched),
                        blend_weight: autonomy.as_ref().and_then(Autonomy::blend_weight),
                    });
                }
            }
        }
        let started = Instant::now();
        let known_wrench = match (spec.push, push_now) {
            (Some(push), Some(force)) if push.known_to_wbc => Some((
                frames.palms[push.side.index()],
                Force {
                    linear: force,
                    angular: Vector3::zeros(),
                },
            )),
            _ => None,
        };
        chain.control(
            model,
            &mut *plant,
            tick,
            t,
            &targets,
            known_wrench,
            &mut figures,
            spec.record.wbc_tick_times,
        )?;
        if let Some(push) = spec.push {
            match push_now {
                Some(force) => {
                    // Force at the palm: moment about the palm body's origin.
                    let palm_frame = frames.palms[push.side.index()];
                    let body = model.frames()[palm_frame].body;
                    let at = plant.frame_pose(palm_frame).translation.vector;
                    let origin = plant.body_pose(body).translation.vector;
                    plant.set_external_wrench(
                        body,
                        Force {
                            linear: force,
                            angular: (at - origin).cross(&force),
                        },
                    )?;
                }
                None => plant.clear_external_wrenches(),
            }
        }
        let controlled = Instant::now();
        plant.step();
        wall.plant_s += controlled.elapsed().as_secs_f64();
        wall.control_s += (controlled - started).as_secs_f64();
        ticks_run = tick + 1;

        // Metrics on the measured state after the step.
        let t = ticks_run as f64 * plant_dt;
        balance.record(model, &*plant, chain.support_polygon(), &mut figures);
        if let Some(settle) = settle.as_mut() {
            settle.record(t, &*plant, &frames);
        }
        let palm_after = plant.frame_pose(palm);
        if let Some(target) = palm_target {
            let reference = target.to_pose();
            let position_error =
                (palm_after.translation.vector - reference.translation.vector).norm();
            palm_tracking.max_position_error_m =
                palm_tracking.max_position_error_m.max(position_error);
            palm_tracking.max_orientation_error_rad = palm_tracking
                .max_orientation_error_rad
                .max(geodesic_angle(&palm_after.rotation, &reference.rotation));
            if plant.held_door(hand).is_some() {
                palm_tracking.max_position_error_grasped_m = palm_tracking
                    .max_position_error_grasped_m
                    .max(position_error);
            }
        }
        if let (Some(id), Some(truth), Some(door_figures)) =
            (door_id, door.as_mut(), door_figures.as_mut())
        {
            if let Some(state) = plant.door_state(id) {
                truth.set(state);
            }
            let state = truth.get();
            door_figures.max_opening_rad =
                door_figures.max_opening_rad.max(state.opening_angle_rad);
            door_figures.max_handle_angle_rad = door_figures
                .max_handle_angle_rad
                .max(state.handle_angle_rad);
            if !state.latched && door_figures.unlatched_at_s.is_none() {
                door_figures.unlatched_at_s = Some(t);
            }
            let opened = state.opening_angle_rad >= success_angle;
            attempts.observe(state, &palm_after, opened);
            if opened {
                door_figures.opened_at_s = Some(t);
                opened_at = Some(t);
                break;
            }
        }
        if figures.fell && spec.stop_on_fall {
            break;
        }
        if spec.stop_at_recognition && autonomy.as_ref().is_some_and(|a| a.recognized().is_some()) {
            break;
        }
    }
    let elapsed = ticks_run as f64 * plant_dt;
    figures.simulated_seconds = elapsed;
    figures.wall_seconds = trial_started.elapsed().as_secs_f64();
    wall.total_s = figures.wall_seconds;
    figures.real_time_factor = figures.simulated_seconds / figures.wall_seconds.max(1e-9);
    figures.wbc_failures = chain.wbc_failures();
    if let Some(settle) = &settle {
        settle.finish(
            model,
            &*plant,
            &frames,
            chain.ghost_configuration(),
            &mut figures,
        );
    }
    Ok(TrialOutcome {
        start_pose: start.name.clone(),
        seed: spec.seed,
        time_limit_s,
        hand,
        completed: opened_at.is_some(),
        time_on_task_s: opened_at.unwrap_or(if figures.fell { elapsed } else { time_limit_s }),
        fell: figures.fell,
        attempts: attempts.attempts,
        door: door_figures,
        palm: palm_tracking,
        assistance: autonomy.as_ref().map(|a| AssistanceRecord {
            events: a.events().to_vec(),
            log: a.log().to_vec(),
            preview_max_deviation_m: a.preview().map(|p| p.max_deviation_m),
            max_tracking_deviation_m: a.tracking_deviation_m().1,
            progress_at_end: a.progress(),
        }),
        history,
        scene: scene_track,
        figures,
        wall,
    })
}

/// History samples in `steps` base ticks.
fn history_len(steps: u64) -> usize {
    (steps / HISTORY_EVERY_TICKS + 1) as usize
}

/// The assistance's state after its step (disengaged without one).
fn panel_after(autonomy: Option<&Autonomy>) -> AssistState {
    autonomy.map_or(AssistState::Disengaged, Autonomy::state)
}
