//! [`run_trial`]: the one loop that steps a plant in a trial (module documentation of
//! [`super`]), over the world of one trial ([`Trial`]) and what it measures
//! ([`super::measure`]).

use std::time::Instant;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::camera::DoorCamera;
use super::chain::ControlChain;
use super::error::RunError;
use super::link::{Link, Message, RemoteView};
use super::measure::{Frames, Measures, Next, Sample};
use super::outcome::{AssistanceRecord, FaultKind, TrialFault, TrialOutcome};
use super::profile::TrialProfile;
use super::scene::{HISTORY_EVERY_TICKS, SceneTrack, TrialSample};
use super::setup::{InjectedFault, InjectedFaultKind, TrialSetup};
use super::spec::TrialSpec;
use super::truth::{GroundTruth, sealed};
use crate::assist::{
    AssistState, Autonomy, AutonomySettings, GripperAction, OperatorInput, RobotView,
};
use crate::control::{FrameTarget, IkTargets};
use crate::operator::{Command, DisplayedScene, Operator};
use crate::pose::Pose;
use crate::random::{derive_seed, standard_normal};
use crate::robot::{Force, HEAD_CAMERA, MissingFrame, Model, fingers_in_palm};
use crate::scenario::LinkSpec;
use crate::sim::{DoorId, DoorState, GripperCommand, Plant, Side, WorldObjectId, build_plant};

/// How long the whole-body QP may fail on every tick before the trial ends as a
/// [`FaultKind::QpFailing`] fault, s. The controller answers a failed tick with the last
/// torques (20 ms) and then a joint hold, which keeps the posture but not the balance; a
/// standing humanoid left unbalanced tips within about a second (the pendulum time
/// √(h/g) ≈ 0.3 s at a 0.9 m CoM height, a few of them to leave the support polygon), so after
/// 0.5 s the trial's course belongs to the hold, not to the operator or the assistance.
pub const QP_FAILING_LIMIT_S: f64 = 0.5;

/// Runs one trial of `setup` as `spec` says, driven by `operator`: the only loop in the crate
/// that steps a plant in a trial.
///
/// Per base tick: the head camera observes the door's marker (with the assistance); every
/// control tick the driver sees the [`DisplayedScene`] and acts, its controllers' input going
/// through the assistance (which passes the hand through in direct control) or its stream
/// setting the targets itself, and the gripper commands begin and end attempts; the chain
/// tracks the targets on the plant; after the step the metrics read the plant. The driver and
/// the assistance run [`sealed`] from the door's ground truth. The trial ends when the door is
/// open past the success angle, when the robot falls ([`TrialSpec::stop_on_fall`]), when the
/// simulation breaks down (a [`TrialFault`]: the plant's state diverged, or the control chain
/// returned an error; the outcome says which, and a study goes on), at
/// recognition ([`TrialSpec::stop_at_recognition`]) or at the time limit.
pub fn run_trial(
    setup: &TrialSetup,
    spec: &TrialSpec,
    operator: &mut dyn Operator,
) -> Result<TrialOutcome, RunError> {
    run_trial_observed(setup, spec, operator, &mut ())
}

/// Sees a trial as it runs (a live view): called after each history sample the trial keeps
/// ([`super::Recording::history`], 50 Hz), with the history and the scene track so far. An
/// observer reads; it cannot change the trial.
pub trait TrialObserver {
    fn sample(&mut self, history: &[TrialSample], scene: Option<&SceneTrack>);
}

/// No observer.
impl TrialObserver for () {
    fn sample(&mut self, _: &[TrialSample], _: Option<&SceneTrack>) {}
}

/// [`run_trial`], showing each kept sample to `observer`.
pub fn run_trial_observed(
    setup: &TrialSetup,
    spec: &TrialSpec,
    operator: &mut dyn Operator,
    observer: &mut dyn TrialObserver,
) -> Result<TrialOutcome, RunError> {
    let mut trial = Trial::build(setup, spec)?;
    let mut first = trial.link.shown().clone();
    trial.fill_view(&mut first);
    operator.begin(&trial.first_scene(&first));
    trial.measures.settle_on(operator.settle_goals());
    let started = Instant::now();
    let mut opened_at = None;
    let mut fault = None;
    let mut ticks_run = 0;
    let mut observed_s = 0.0;
    for tick in 0..trial.steps {
        let tick_start = Instant::now();
        let t = tick as f64 * trial.dt;
        trial.holding = trial.plant.held_door(trial.hand).is_some();
        trial.observe(tick);
        if trial.chain.is_ik_tick(tick) {
            let kept = trial.measures.history.len();
            trial.control_tick(tick, t, operator);
            if trial.measures.history.len() > kept {
                let watched = Instant::now();
                observer.sample(&trial.measures.history, trial.measures.scene.as_ref());
                // A live view's pacing is not the trial's time.
                observed_s += watched.elapsed().as_secs_f64();
            }
        }
        if let Err(e) = trial.step(tick, t) {
            fault = Some(TrialFault {
                kind: FaultKind::ControllerFailed,
                at_s: t,
                detail: e.to_string(),
            });
            break;
        }
        ticks_run = tick + 1;
        let t = ticks_run as f64 * trial.dt;
        // Before the metrics read it: a diverged state is not a fall or an opening.
        if let Some(detail) = trial.plant.divergence() {
            fault = Some(TrialFault {
                kind: FaultKind::Diverged,
                at_s: t,
                detail,
            });
            break;
        }
        let failing_s = trial.chain.wbc_failing_for_s();
        if failing_s > QP_FAILING_LIMIT_S {
            fault = Some(TrialFault {
                kind: FaultKind::QpFailing,
                at_s: t,
                detail: format!(
                    "the whole-body QP failed on every tick for {failing_s:.3} s (last: {:?})",
                    trial.measures.figures.last_wbc_failure
                ),
            });
            break;
        }
        let next = trial.measure(t);
        let wall = trial.profile.phase_mut(trial.holding);
        wall.simulated_s += trial.dt;
        wall.total_s += tick_start.elapsed().as_secs_f64() - observed_s;
        observed_s = 0.0;
        match next {
            Next::Opened => {
                opened_at = Some(t);
                break;
            }
            Next::Fell => break,
            Next::Continue => {}
        }
        if spec.stop_at_recognition
            && trial
                .autonomy
                .as_ref()
                .is_some_and(|a| a.recognized().is_some())
        {
            break;
        }
    }
    Ok(trial.finish(ticks_run, opened_at, fault, started))
}

/// The world of one trial: the plant and what acts on it, the ground truth, the commands held
/// between control ticks, and the measures.
struct Trial<'a> {
    spec: &'a TrialSpec,
    model: &'a Model,
    start_pose: String,
    frames: Frames,
    hand: Side,
    dt: f64,
    steps: u64,
    plant: Box<dyn Plant>,
    chain: ControlChain,
    camera: Option<DoorCamera>,
    autonomy: Option<Autonomy>,
    perception_rng: ChaCha8Rng,
    door: Option<(DoorId, GroundTruth<DoorState>)>,
    t_world_door: Pose,
    /// Between the operator's station and the robot.
    link: Link,
    /// Where the display draws each hand (left, right) relative to where it is: the link's
    /// registration error, drawn once for the trial.
    registration: [Vector3<f64>; 2],
    /// The commands that last reached the robot, held until the next.
    targets: IkTargets,
    palm_target: Option<FrameTarget>,
    push: Option<Vector3<f64>>,
    gripper_closed: bool,
    /// The preview path as displayed (a copy: the autonomy steps while the driver looks).
    preview_path: Vec<Pose>,
    measures: Measures,
    /// The settings' [`InjectedFault`], if any.
    injected_fault: Option<InjectedFault>,
    /// Whether the operated hand held a door's handle when this tick began (the phase of the
    /// profile).
    holding: bool,
    profile: TrialProfile,
}

impl<'a> Trial<'a> {
    /// The robot at its start pose with everything that acts on it (the module docs of
    /// [`super::setup`] say how each kind of world stands it there).
    fn build(setup: &'a TrialSetup, spec: &'a TrialSpec) -> Result<Trial<'a>, RunError> {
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
        let (plant, ids) = build_plant(
            model.clone(),
            &setup.urdf_text,
            settings.plant.clone(),
            &q0,
            &setup.objects,
        )?;
        let no_door = || RunError::NoDoor {
            path: setup.source.clone(),
        };
        let door = match &setup.door {
            Some(door) => match ids.get(door.index) {
                Some(WorldObjectId::Door(id)) => {
                    let state = plant.door_state(*id).ok_or_else(no_door)?;
                    Some((*id, GroundTruth::new(state)))
                }
                _ => return Err(no_door()),
            },
            None => None,
        };
        let (camera, autonomy) = match (&setup.assistance, &setup.door) {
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
                        // A world from a scenario has its interface from the scenario's
                        // `[assistance]` table (the default when the table is absent).
                        interface: setup
                            .scenario
                            .as_ref()
                            .map_or(settings.autonomy.interface, |s| s.assistance),
                        ..settings.autonomy.clone()
                    },
                    &q0,
                )?;
                (Some(camera), Some(autonomy))
            }
            _ => (None, None),
        };
        let dt = plant.dt();
        let mut chain =
            ControlChain::new(model, settings.ik.clone(), settings.wbc.clone(), &q0, dt)?;
        if autonomy.is_some() {
            // The operator keeps looking at the door: the gaze is the posture the IK returns to.
            chain.set_privileged_posture(&q0)?;
            // The whole-body controller's palm task tracks the ghost's palm, not the operator's
            // hand: when the IK lags a fast, rotating reach (up to 0.15 m here), a palm task
            // pulling ahead of the posture backbone tipped the robot backward from the centre.
            chain.track_ghost_palms(model)?;
        }
        let t_world_door = setup
            .door
            .as_ref()
            .map_or_else(Pose::identity, |d| d.geometry.door_pose);
        let opening_direction = setup.door.as_ref().map_or_else(Vector3::zeros, |d| {
            let k = &d.kinematics;
            let moved = k.grasp_in_object(0.1, 0.0).translation.vector
                - k.grasp_in_object(0.0, 0.0).translation.vector;
            t_world_door.rotation * moved.normalize()
        });
        let steps = (time_limit_s / dt).round() as u64;
        let keep_history = spec.record.history || spec.record.scene;
        let keep_scene = spec.record.scene && door.is_some();
        let mut measures = Measures::new(
            model,
            &*plant,
            steps,
            opening_direction,
            setup.door.as_ref().map(|d| d.success_angle_rad),
            (keep_history, keep_scene),
            spec.stop_on_fall,
        )?;
        if spec.record.wbc_tick_times {
            measures
                .figures
                .wbc_tick_seconds
                .reserve(chain.wbc_ticks_in(steps) as usize);
        }
        let seed = derive_seed(spec.seed, &[start_index as u64, 0]);
        let link_spec = setup
            .scenario
            .as_ref()
            .map_or(LinkSpec::INSTANT, |s| s.link);
        let blank_view = RemoteView::blank(chain.ghost_configuration().clone());
        let link = Link::new(&link_spec, dt, chain.ik_every(), blank_view);
        // Its own stream, drawn only when there is an error to draw: the other streams stay
        // as they were.
        let registration = if link_spec.registration_error_sd_m > 0.0 {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[3]));
            let mut draw = || {
                Vector3::from_fn(|_, _| standard_normal(&mut rng))
                    * link_spec.registration_error_sd_m
            };
            [draw(), draw()]
        } else {
            [Vector3::zeros(); 2]
        };
        Ok(Trial {
            spec,
            model,
            start_pose: start.name.clone(),
            frames,
            hand,
            dt,
            steps,
            plant,
            chain,
            camera,
            autonomy,
            perception_rng: ChaCha8Rng::seed_from_u64(seed),
            door,
            t_world_door,
            link,
            registration,
            targets: IkTargets::default(),
            palm_target: None,
            push: None,
            gripper_closed: false,
            preview_path: Vec::with_capacity(256),
            measures,
            injected_fault: settings.injected_fault,
            holding: false,
            profile: TrialProfile::default(),
        })
    }

    /// What the station would show of the robot and the door now: the plant's robot, the
    /// door as the ground truth has it, the head camera's estimate, the ghost robot.
    fn fill_view(&self, view: &mut RemoteView) {
        fill_view(
            view,
            &*self.plant,
            &self.frames,
            self.door.as_ref().map(|(_, truth)| truth.get()),
            self.camera.as_ref(),
            self.gripper_closed,
            self.chain.ghost_configuration(),
        );
    }

    /// What [`Operator::begin`] is shown: the robot and the door now, the hands where they
    /// are (the system anchors the controllers' mapping to the real hands when streaming
    /// starts; the registration error shows from the first control tick on), no panel.
    fn first_scene(&self, view: &RemoteView) -> DisplayedScene<'static> {
        let unregistered = [Vector3::zeros(); 2];
        let panel = AssistState::Disengaged;
        displayed_scene(
            view,
            &unregistered,
            self.hand,
            &self.door_drawn(),
            0.0,
            panel,
            None,
        )
    }

    /// The door's frame as drawn (the origin without a door).
    fn door_drawn(&self) -> Pose {
        if self.door.is_some() {
            self.t_world_door
        } else {
            Pose::identity()
        }
    }

    /// The head camera's frame of this base tick, if it takes one.
    fn observe(&mut self, tick: u64) {
        if let (Some(camera), Some((_, truth))) = (self.camera.as_mut(), self.door.as_ref()) {
            let started = Instant::now();
            camera.observe(
                tick,
                &*self.plant,
                &truth.get().leaf_pose,
                &mut self.perception_rng,
            );
            self.profile.phase_mut(self.holding).perception_s += started.elapsed().as_secs_f64();
        }
    }

    /// One control tick: the driver sees the scene and acts, sealed from ground truth with the
    /// assistance; the commands are held until the next control tick; the gripper begins and
    /// ends attempts; a history sample is kept at 50 Hz.
    fn control_tick(&mut self, tick: u64, t: f64, operator: &mut dyn Operator) {
        let seen = Instant::now();
        let hand = self.hand;
        let palm_now = self.plant.frame_pose(self.frames.palms[hand.index()]);
        let (plant, frames, camera) = (&*self.plant, &self.frames, self.camera.as_ref());
        let door_state = self.door.as_ref().map(|(_, truth)| truth.get());
        let (gripper_closed, ghost_now) = (self.gripper_closed, self.chain.ghost_configuration());
        let door_drawn = self.door_drawn();
        let view = self.link.capture(tick, |view| {
            fill_view(
                view,
                plant,
                frames,
                door_state,
                camera,
                gripper_closed,
                ghost_now,
            )
        });
        let panel = self
            .autonomy
            .as_ref()
            .map_or(AssistState::Disengaged, Autonomy::state);
        let preview_shown = panel == AssistState::Previewing;
        let mut preview_path = std::mem::take(&mut self.preview_path);
        preview_path.clear();
        if let Some(p) = self
            .autonomy
            .as_ref()
            .and_then(Autonomy::preview)
            .filter(|_| preview_shown)
        {
            preview_path.extend_from_slice(&p.palm_spline);
        }
        let scene = displayed_scene(
            view,
            &self.registration,
            hand,
            &door_drawn,
            t,
            panel,
            preview_shown.then(|| {
                let shown = self
                    .autonomy
                    .as_ref()
                    .and_then(Autonomy::preview_shown)
                    .unwrap_or(1.0);
                (preview_path.as_slice(), shown)
            }),
        );
        // The assistance reads the robot's state, not the drawing of it.
        let (object, palm_seen, ghost_q) = (view.object, view.palms[hand.index()], &view.ghost_q);
        let wall = self.profile.phase_mut(self.holding);
        wall.perception_s += seen.elapsed().as_secs_f64();
        let autonomy = &mut self.autonomy;
        let (input, targets, gripper) = sealed(|| {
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
                            palm: &palm_seen,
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
        self.preview_path = preview_path;
        self.link.send(tick, targets, gripper);
        while let Some(message) = self.link.receive(tick) {
            match message {
                Message::Targets(targets) => {
                    self.targets = targets;
                    self.palm_target = targets.palm_of(hand).copied();
                }
                Message::Gripper(action) => self.apply_gripper(Some(action), t, &palm_now),
            }
        }
        self.push = self
            .spec
            .push
            .filter(|p| (p.from_s..p.until_s).contains(&t))
            .map(|p| p.force);
        if tick.is_multiple_of(HISTORY_EVERY_TICKS) {
            let started = Instant::now();
            let sample = Sample {
                time_s: t,
                input: input.unwrap_or_else(|| OperatorInput::hand_only(palm_now)),
                palm: palm_now,
                palm_target: self.palm_target,
                gripper_closed: self.gripper_closed,
                autonomy: self.autonomy.as_ref(),
                door: self.door.as_ref().map(|(_, truth)| truth.get()),
                ghost_q: self.chain.ghost_configuration(),
                polygon: self.chain.support_polygon(),
            };
            let palm = self.frames.palms[hand.index()];
            self.measures.sample(self.model, &*self.plant, palm, sample);
            self.profile.phase_mut(self.holding).recording_s += started.elapsed().as_secs_f64();
        }
    }

    /// A gripper command: a close begins an attempt, an open ends it.
    fn apply_gripper(&mut self, gripper: Option<GripperAction>, t: f64, palm_now: &Pose) {
        let hand = self.hand;
        match gripper {
            Some(GripperAction::Close) if !self.gripper_closed => {
                self.plant.set_gripper(hand, GripperCommand::Closed);
                self.gripper_closed = true;
                let grasp = self.plant.last_grasp_attempt(hand);
                self.measures.attempts.close(t, grasp, palm_now);
            }
            Some(GripperAction::Open) if self.gripper_closed => {
                self.plant.set_gripper(hand, GripperCommand::Open);
                self.gripper_closed = false;
                self.measures.attempts.open(t);
            }
            _ => {}
        }
    }

    /// The chain's work before base tick `tick` at `t` (with the push, if any) and the step.
    fn step(&mut self, tick: u64, t: f64) -> Result<(), RunError> {
        let started = Instant::now();
        let injected = self
            .injected_fault
            .filter(|f| f.seed == self.spec.seed && t >= f.at_s)
            .map(|f| f.kind);
        let known_wrench = match (self.spec.push, self.push) {
            _ if injected == Some(InjectedFaultKind::QpFailure) => Some((
                self.frames.palms[self.hand.index()],
                Force {
                    linear: Vector3::repeat(f64::NAN),
                    angular: Vector3::zeros(),
                },
            )),
            (Some(push), Some(force)) if push.known_to_wbc => Some((
                self.frames.palms[push.side.index()],
                Force {
                    linear: force,
                    angular: Vector3::zeros(),
                },
            )),
            _ => None,
        };
        self.chain.control(
            self.model,
            &mut *self.plant,
            tick,
            t,
            &self.targets,
            known_wrench,
            &mut self.measures.figures,
            self.profile.phase_mut(self.holding),
            self.spec.record.wbc_tick_times,
        )?;
        if let Some(push) = self.spec.push {
            match self.push {
                Some(force) => {
                    // Force at the palm: moment about the palm body's origin.
                    let palm = self.frames.palms[push.side.index()];
                    let body = self.model.frames()[palm].body;
                    let at = self.plant.frame_pose(palm).translation.vector;
                    let origin = self.plant.body_pose(body).translation.vector;
                    self.plant.set_external_wrench(
                        body,
                        Force {
                            linear: force,
                            angular: (at - origin).cross(&force),
                        },
                    )?;
                }
                None => self.plant.clear_external_wrenches(),
            }
        }
        if injected == Some(InjectedFaultKind::Divergence) {
            let up = Force {
                linear: Vector3::new(0.0, 0.0, InjectedFault::FORCE_N),
                angular: Vector3::zeros(),
            };
            self.plant.set_external_wrench(0, up)?;
        }
        let controlled = Instant::now();
        self.plant.step();
        let wall = self.profile.phase_mut(self.holding);
        wall.plant_s += controlled.elapsed().as_secs_f64();
        wall.control_s += (controlled - started).as_secs_f64();
        Ok(())
    }

    /// The metrics after the step that ended at `t`.
    fn measure(&mut self, t: f64) -> Next {
        let started = Instant::now();
        let next = self.measures.after_step(
            t,
            self.model,
            &*self.plant,
            &self.frames,
            self.hand,
            self.palm_target.as_ref(),
            self.chain.support_polygon(),
            self.door.as_mut().map(|(id, truth)| (*id, truth)),
        );
        self.profile.phase_mut(self.holding).metrics_s += started.elapsed().as_secs_f64();
        next
    }

    /// The outcome after `ticks_run` base ticks (`opened_at`: when the door opened).
    fn finish(
        mut self,
        ticks_run: u64,
        opened_at: Option<f64>,
        fault: Option<TrialFault>,
        started: Instant,
    ) -> TrialOutcome {
        let elapsed = ticks_run as f64 * self.dt;
        let time_limit_s = self.spec.time_limit_s;
        let figures = &mut self.measures.figures;
        figures.simulated_seconds = elapsed;
        figures.wall_seconds = started.elapsed().as_secs_f64();
        figures.real_time_factor = figures.simulated_seconds / figures.wall_seconds.max(1e-9);
        figures.wbc_failures = self.chain.wbc_failures();
        self.measures.finish(
            self.model,
            &*self.plant,
            &self.frames,
            self.chain.ghost_configuration(),
        );
        let measures = self.measures;
        let fell = measures.figures.fell;
        TrialOutcome {
            start_pose: self.start_pose,
            seed: self.spec.seed,
            time_limit_s,
            hand: self.hand,
            completed: opened_at.is_some(),
            time_on_task_s: opened_at.unwrap_or(if fell || fault.is_some() {
                elapsed
            } else {
                time_limit_s
            }),
            fell,
            fault,
            attempts: measures.attempts.attempts,
            door: measures.door,
            palm: measures.palm,
            assistance: self.autonomy.as_ref().map(|a| AssistanceRecord {
                events: a.events().to_vec(),
                log: a.log().to_vec(),
                preview_max_deviation_m: a.preview().map(|p| p.max_deviation_m),
                max_tracking_deviation_m: a.tracking_deviation_m().1,
                progress_at_end: a.progress(),
            }),
            history: measures.history,
            scene: measures.scene,
            figures: measures.figures,
            profile: self.profile,
        }
    }
}

/// Fills `view` with what the station would show now (module documentation of
/// [`super::link`]): the plant's robot (the eye from the head camera, or the pelvis without
/// one), the door's `state`, the head camera's estimate, the hand's grip and the ghost.
fn fill_view(
    view: &mut RemoteView,
    plant: &dyn Plant,
    frames: &Frames,
    door: Option<&DoorState>,
    camera: Option<&DoorCamera>,
    gripper_closed: bool,
    ghost_q: &nalgebra::DVector<f64>,
) {
    view.palms = frames.palms.map(|f| plant.frame_pose(f));
    view.eye = frames.eye.map_or_else(
        || plant.body_pose(0).translation.vector,
        |f| plant.frame_pose(f).translation.vector,
    );
    view.chest = plant.frame_pose(frames.chest);
    view.gripper_closed = gripper_closed;
    (view.lever_angle_rad, view.leaf_angle_rad) =
        door.map_or((0.0, 0.0), |d| (d.handle_angle_rad, d.opening_angle_rad));
    view.object = camera.and_then(DoorCamera::estimate);
    view.ghost_q.copy_from(ghost_q);
}

/// The display at `t`: `view` of the robot and the door, its hands drawn offset by
/// `registration`, `hand` the operated one, the door's frame `door`, the panel and the preview
/// with the fraction of it shown.
fn displayed_scene<'p>(
    view: &RemoteView,
    registration: &[Vector3<f64>; 2],
    hand: Side,
    door: &Pose,
    t: f64,
    panel: AssistState,
    preview: Option<(&'p [Pose], f64)>,
) -> DisplayedScene<'p> {
    let mut palms = view.palms;
    // Skipped without an error: −0 + 0 is +0, and an instant display keeps every bit.
    for (palm, offset) in palms.iter_mut().zip(registration) {
        if *offset != Vector3::zeros() {
            palm.translation.vector += offset;
        }
    }
    DisplayedScene {
        time_s: t,
        eye: view.eye,
        palm: palms[hand.index()],
        palms,
        chest: view.chest,
        gripper_closed: view.gripper_closed,
        door: *door,
        lever_angle_rad: view.lever_angle_rad,
        leaf_angle_rad: view.leaf_angle_rad,
        panel,
        preview: preview.map(|(path, _)| path),
        preview_shown: preview.map_or(1.0, |(_, shown)| shown),
    }
}
