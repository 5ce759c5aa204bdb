//! The autonomy loop (paper §II–III; DESIGN §5.5): what turns the operator's inputs and the
//! robot's own knowledge into the palm reference that the IK streams, through the
//! [`AssistanceInterface`].
//!
//! It reads only what a real system has: the operator's buttons, joystick tilt and tracked hand
//! pose ([`OperatorInput`]), perception's estimate of the object pose, and the robot's own state
//! ([`RobotView`]). Per control tick ([`Autonomy::step`]):
//!
//! - **Disengaged → Available**: an object estimate exists (the panel shows). Until execution
//!   the robot follows the operator's hand ("kinematics streaming").
//! - **Armed → Generating**: after the assist button, the [`MotionStartDetector`] watches the
//!   tracked hand; from the first sample beyond its threshold, the hand is sampled once per
//!   ProMP sample period. The ProMPs were learned from demonstrations trimmed by the same rule,
//!   so sample 0 of the observations is phase 0 of the models.
//! - **Generating → Previewing**: from `observation_fraction` of the shortest task's mean
//!   length on, each new sample runs [`predict`] in the estimated object frame (recognition,
//!   pace, conditioning on the prefix and on the goal). An ambiguous result is logged and the
//!   collection goes on, up to `max_observation_fraction`. A recognized task becomes the
//!   reference: from the robot's current command, handed over to the conditioned mean over
//!   `handover_samples` (IHMC: 10), its last `N_b` samples blended into the task's affordance
//!   template ([`BlendProfile`]), then the template's waypoints placed through the object
//!   estimate frozen at this moment (the virtual object stays where it was put). The preview is
//!   the IK solution along the whole reference: the ghost's joint trajectory and the palm
//!   spline it achieves. The robot holds still meanwhile; with
//!   [`AssistanceSpec::preview_plays_first`] the ghost plays it at the recorded pace and an
//!   accept counts only once it has played.
//! - **Executing / Affordance**: the joystick tilt advances the play head (proportionally,
//!   full tilt at the recorded pace, or play/pause: [`AutonomySettings::interface`]; zero:
//!   hold); the command interpolates the reference with a feed-forward velocity at
//!   the played pace, the template's gripper commands fire as the head passes their waypoints,
//!   and the deviation between the commanded palm and the robot's palm is tracked.
//! - **Reject** returns to collecting a fresh motion; **exit** returns to direct control.
//!
//! [`Autonomy::step`] allocates nothing except when a prediction is made (once per motion).

use nalgebra::{DVector, Vector3};

use super::affordance::{
    AffordanceTemplate, BindError, DoorKinematics, GripperAction, fingers_down_grip,
};
use super::blend::BlendProfile;
use super::interface::{
    AssistState, AssistanceInterface, AssistanceSpec, Event, ReferenceLength, Signal,
};
use super::predict::{PredictOptions, Prediction, Task, predict};
use crate::control::{
    ActiveSetQp, FrameTarget, IkError, IkSettings, IkSolver, IkTargets, MinimumJerkPose,
};
use crate::pose::{Pose, interpolate_pose, so3_log};
use crate::promp::error::PrompError;
use crate::promp::phase::observation_count;
use crate::promp::{Decision, MotionStartDetector};
use crate::robot::{Data, FrameIndex, Model, forward_kinematics, update_frame_placement};
use crate::sim::Side;

/// A task the assistance offers for the object, with the template its reference ends in.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkedTask {
    pub task: Task,
    /// `None`: the reference ends with the ProMP (a reach, a punch).
    pub template: Option<AffordanceTemplate>,
}

/// Settings of [`Autonomy`].
#[derive(Debug, Clone, PartialEq)]
pub struct AutonomySettings {
    pub motion_start: MotionStartDetector,
    /// Observed fraction of the shortest task's mean length before the first prediction.
    /// Default 1/3 (paper §IV-B: "about the first third").
    pub observation_fraction: f64,
    /// While recognition stays ambiguous, the collection goes on up to this fraction of the
    /// longest task's mean length, then stops (the operator may exit or reject). Default 0.8.
    pub max_observation_fraction: f64,
    pub predict: PredictOptions,
    pub blend: BlendProfile,
    /// Samples over which the reference moves from the robot's command to the conditioned
    /// mean. Default 10 (IHMC).
    pub handover_samples: usize,
    /// Seconds between [`Autonomy::step`] calls (the IK tick). Default 0.005.
    pub control_dt: f64,
    pub ik: IkSettings,
    /// The joystick's mode and whether the preview plays before it can be accepted.
    pub interface: AssistanceSpec,
}

impl Default for AutonomySettings {
    fn default() -> Self {
        AutonomySettings {
            motion_start: MotionStartDetector::default(),
            observation_fraction: 1.0 / 3.0,
            max_observation_fraction: 0.8,
            predict: PredictOptions::default(),
            blend: BlendProfile::paper(),
            handover_samples: 10,
            control_dt: 0.005,
            ik: IkSettings::default(),
            interface: AssistanceSpec::default(),
        }
    }
}

/// What the operator does at one control tick. Buttons are presses (edges), not levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorInput {
    /// The tracked controller pose mapped into the robot's world: the palm target of direct
    /// control, and what the assistance observes.
    pub hand: Pose,
    /// A gripper command from the controller's trigger (direct control only).
    pub gripper: Option<GripperAction>,
    pub assist_pressed: bool,
    pub accept: bool,
    pub reject: bool,
    pub exit: bool,
    /// Joystick tilt in [0, 1].
    pub tilt: f64,
}

impl OperatorInput {
    /// The hand at `hand`, nothing pressed, no tilt.
    pub fn hand_only(hand: Pose) -> OperatorInput {
        OperatorInput {
            hand,
            gripper: None,
            assist_pressed: false,
            accept: false,
            reject: false,
            exit: false,
            tilt: 0.0,
        }
    }
}

/// What the robot knows at one control tick.
#[derive(Debug, Clone, Copy)]
pub struct RobotView<'a> {
    /// Perception's current estimate of `T_world_object` (`None`: not seen).
    pub object: Option<&'a Pose>,
    /// The robot's palm, from its own measured state.
    pub palm: &'a Pose,
    /// The ghost robot's configuration (the preview starts from it).
    pub ghost_q: &'a DVector<f64>,
}

/// Where the palm command of a tick came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandSource {
    /// The operator's tracked hand (direct control).
    Operator,
    /// Held at the last command (while previewing, after the end, or before any command).
    Hold,
    /// The assistance's reference at the play head.
    Reference,
}

/// The output of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutonomyCommand {
    pub palm: FrameTarget,
    /// A gripper command to apply now.
    pub gripper: Option<GripperAction>,
    pub source: CommandSource,
}

/// The ghost's preview of a reference (paper §III: ghost robot and splines).
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    /// The IK configuration at each reference sample.
    pub joint_trajectory: Vec<DVector<f64>>,
    /// The palm pose the ghost reaches at each sample (the spline shown to the operator).
    pub palm_spline: Vec<Pose>,
    /// Largest distance between the spline and the reference, m (reachability).
    pub max_deviation_m: f64,
}

/// A recognized and conditioned task, as it was turned into the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Recognized {
    pub tick: u64,
    /// Index into the library.
    pub task: usize,
    /// Estimated pace (1: the demonstrations' mean).
    pub speed: f64,
    /// Observed samples it was predicted from.
    pub observed_samples: usize,
    /// `ln P(best) − ln P(second)` (infinite with one task).
    pub log_likelihood_gap: f64,
    /// The object estimate the reference was placed with.
    pub t_world_object: Pose,
}

/// One entry of the autonomy's log; the interface's transitions are kept by the interface.
#[derive(Debug, Clone, PartialEq)]
pub enum LogEntry {
    /// Recognition was ambiguous after `observed_samples`; the collection goes on.
    Ambiguous {
        tick: u64,
        observed_samples: usize,
        log_likelihood_gap: f64,
    },
    /// The collection reached its limit without a decision.
    GaveUp {
        tick: u64,
        observed_samples: usize,
    },
    Recognized(Recognized),
    /// The task's template does not fit the object; no reference was made.
    TemplateRejected {
        tick: u64,
        task: usize,
        reason: BindError,
    },
    /// Prediction failed (numerically); no reference was made.
    PredictionFailed {
        tick: u64,
        reason: String,
    },
    /// A gripper command of the template.
    Gripper {
        tick: u64,
        action: GripperAction,
    },
}

/// Why an [`Autonomy`] could not be built.
#[derive(Debug, thiserror::Error)]
pub enum AutonomyError {
    #[error("the assistance needs at least one task")]
    NoTasks,
    #[error("task `{task}`: {source}")]
    Task {
        task: String,
        #[source]
        source: PrompError,
    },
    #[error("the tasks' sample periods differ ({0} s and {1} s)")]
    MixedSamplePeriods(f64, f64),
    #[error("{field}: {reason}")]
    Setting { field: &'static str, reason: String },
    #[error(transparent)]
    Ik(#[from] IkError),
}

/// The autonomy loop (module documentation).
pub struct Autonomy {
    interface: AssistanceInterface,
    tasks: Vec<Task>,
    /// The template of each task.
    templates: Vec<Option<AffordanceTemplate>>,
    door: DoorKinematics,
    hand: Side,
    palm_frame: FrameIndex,
    fingers_in_palm: Vector3<f64>,
    settings: AutonomySettings,
    model: Model,
    data: Data,
    preview_ik: IkSolver<ActiveSetQp>,
    sample_period: f64,
    ticks_per_sample: u64,
    first_prediction_samples: usize,
    max_samples: usize,
    /// Calls of [`Autonomy::step`] so far (the sampling clock; `tick` only labels the log).
    steps: u64,
    /// The hand pose motion start is measured from (`None`: not watching).
    motion_origin: Option<Pose>,
    /// The step at which the current collection started.
    motion_started_at: Option<u64>,
    observed: Vec<Pose>,
    collecting: bool,
    reference: Vec<Pose>,
    gripper_at: Vec<(usize, GripperAction)>,
    next_gripper: usize,
    preview: Option<Preview>,
    recognized: Option<Recognized>,
    last_command: Option<Pose>,
    /// The operator's hand at the previous step (its velocity feeds the direct-control target).
    previous_hand: Option<Pose>,
    tracking_deviation_m: f64,
    max_tracking_deviation_m: f64,
    log: Vec<LogEntry>,
}

impl Autonomy {
    /// The assistance for one object (`door`: its model, in its own frame) and the palm of
    /// `hand` (`palm_frame` of `model`); `fingers_in_palm` orients the templates' grip
    /// ([`fingers_down_grip`]); `q0` is the robot's configuration at the start.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: &Model,
        tasks: Vec<LinkedTask>,
        door: DoorKinematics,
        hand: Side,
        palm_frame: FrameIndex,
        fingers_in_palm: Vector3<f64>,
        settings: AutonomySettings,
        q0: &DVector<f64>,
    ) -> Result<Autonomy, AutonomyError> {
        let first = tasks.first().ok_or(AutonomyError::NoTasks)?;
        for t in &tasks {
            if t.task.hand.layout() != crate::promp::ValueLayout::Pose {
                return Err(AutonomyError::Task {
                    task: t.task.name.clone(),
                    source: PrompError::InvalidArgument {
                        what: "hand ProMP".into(),
                        reason: "must have the pose layout".into(),
                    },
                });
            }
        }
        let sample_period = first.task.hand.promp().sample_period();
        for t in &tasks {
            let p = t.task.hand.promp().sample_period();
            if p != sample_period {
                return Err(AutonomyError::MixedSamplePeriods(sample_period, p));
            }
        }
        let positive = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(AutonomyError::Setting {
                    field,
                    reason: format!("{value} is not a positive finite number"),
                })
            }
        };
        positive("control_dt", settings.control_dt)?;
        positive("observation_fraction", settings.observation_fraction)?;
        positive(
            "max_observation_fraction",
            settings.max_observation_fraction,
        )?;
        settings
            .blend
            .validate()
            .map_err(|e| AutonomyError::Setting {
                field: "blend",
                reason: e.to_string(),
            })?;
        let ticks_per_sample = ((sample_period / settings.control_dt).round() as u64).max(1);
        let lengths = tasks.iter().map(|t| t.task.hand.promp().mean_length());
        let shortest = lengths.clone().min().unwrap_or(1);
        let longest = lengths.max().unwrap_or(1);
        let first_prediction_samples =
            observation_count(shortest, settings.observation_fraction).max(2);
        let max_samples = observation_count(longest, settings.max_observation_fraction)
            .max(first_prediction_samples);
        let ik_settings = IkSettings {
            dt: settings.control_dt,
            ..settings.ik.clone()
        };
        let preview_ik = IkSolver::with_solver(model, ik_settings, ActiveSetQp::default(), q0)?;
        Ok(Autonomy {
            interface: AssistanceInterface::with_options(settings.interface),
            door,
            hand,
            palm_frame,
            fingers_in_palm,
            model: model.clone(),
            data: Data::new(model),
            preview_ik,
            sample_period,
            ticks_per_sample,
            first_prediction_samples,
            max_samples,
            steps: 0,
            motion_origin: None,
            motion_started_at: None,
            observed: Vec::with_capacity(max_samples + 1),
            collecting: false,
            reference: Vec::new(),
            gripper_at: Vec::new(),
            next_gripper: 0,
            preview: None,
            recognized: None,
            last_command: None,
            previous_hand: None,
            tracking_deviation_m: 0.0,
            max_tracking_deviation_m: 0.0,
            log: Vec::with_capacity(64),
            templates: tasks.iter().map(|t| t.template.clone()).collect(),
            tasks: tasks.into_iter().map(|t| t.task).collect(),
            settings,
        })
    }

    pub fn state(&self) -> AssistState {
        self.interface.state()
    }

    pub fn interface(&self) -> &AssistanceInterface {
        &self.interface
    }

    /// The interface's transitions so far.
    pub fn events(&self) -> &[Event] {
        self.interface.events()
    }

    pub fn log(&self) -> &[LogEntry] {
        &self.log
    }

    /// The tasks, in library order.
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }

    /// The hand the assistance commands.
    pub fn hand(&self) -> Side {
        self.hand
    }

    /// Fraction of the reference played.
    pub fn progress(&self) -> f64 {
        self.interface.progress()
    }

    /// The blending weight α (paper eq. 9) where the play head is: 0 on the ProMP part before
    /// its blended tail, rising over the tail's `N_b` samples, 1 on the template. `None` while
    /// no reference is played or when it has no template part (nothing was blended into).
    pub fn blend_weight(&self) -> Option<f64> {
        let length = self.interface.reference()?;
        let head = self.interface.reference_index()?;
        if length.template_samples == 0 {
            return None;
        }
        let last = length.promp_samples.saturating_sub(1);
        let span = self.settings.blend.samples.min(last);
        let start = (last - span) as f64;
        Some(if span == 0 || head >= last as f64 {
            1.0
        } else {
            self.settings
                .blend
                .alpha(((head - start) / span as f64).max(0.0))
        })
    }

    /// The current reference (empty before a prediction).
    pub fn reference(&self) -> &[Pose] {
        &self.reference
    }

    pub fn preview(&self) -> Option<&Preview> {
        self.preview.as_ref()
    }

    /// While previewing, the fraction of the preview shown so far
    /// ([`AssistanceInterface::preview_shown`]).
    pub fn preview_shown(&self) -> Option<f64> {
        self.interface.preview_shown()
    }

    /// The last recognition that became a reference.
    pub fn recognized(&self) -> Option<&Recognized> {
        self.recognized.as_ref()
    }

    /// The hand poses observed since motion start (the current collection).
    pub fn observed(&self) -> &[Pose] {
        &self.observed
    }

    /// Distance between the commanded palm and the robot's palm at the last executing tick,
    /// and the largest so far (the yellow ghost's deviation), m.
    pub fn tracking_deviation_m(&self) -> (f64, f64) {
        (self.tracking_deviation_m, self.max_tracking_deviation_m)
    }

    /// One control tick (module documentation); call it every `control_dt`. `tick` labels the
    /// events and the log (any clock: the plant's base tick, say).
    pub fn step(
        &mut self,
        tick: u64,
        input: &OperatorInput,
        robot: &RobotView<'_>,
    ) -> AutonomyCommand {
        self.steps += 1;
        if input.exit {
            let _ = self.interface.signal(tick, Signal::Exit);
            self.reset_collection();
        }
        self.object_signals(tick, robot.object);
        if input.assist_pressed
            && self
                .interface
                .signal(tick, Signal::AssistPressed)
                .is_ok_and(|e| e.is_some())
        {
            self.motion_origin = Some(input.hand);
        }
        match self.interface.state() {
            AssistState::Armed => self.watch_motion_start(tick, &input.hand),
            AssistState::Generating => self.collect(tick, input, robot),
            AssistState::Previewing => {
                self.interface.advance_preview();
                if input.reject {
                    let _ = self.interface.signal(tick, Signal::Reject);
                    self.reset_collection();
                    self.motion_origin = Some(input.hand);
                } else if input.accept {
                    let _ = self.interface.signal(tick, Signal::Accept);
                }
            }
            _ => {}
        }
        if matches!(
            self.interface.state(),
            AssistState::Executing | AssistState::Affordance
        ) {
            self.interface.advance(tick, input.tilt);
        }
        self.command(tick, input, robot)
    }

    /// The panel shows while the object is seen and the assistance is not engaged (again after
    /// an exit); losing the object hides it.
    fn object_signals(&mut self, tick: u64, object: Option<&Pose>) {
        let seen = object.is_some();
        let disengaged = self.interface.state() == AssistState::Disengaged;
        if seen && (disengaged || !self.interface.object_seen()) {
            let _ = self.interface.signal(tick, Signal::ObjectDetected);
        } else if !seen && self.interface.object_seen() {
            let _ = self.interface.signal(tick, Signal::ObjectLost);
        }
    }

    fn reset_collection(&mut self) {
        self.motion_origin = None;
        self.motion_started_at = None;
        self.observed.clear();
        self.collecting = false;
    }

    /// Armed: the first tick the hand is farther than the threshold from where it was when the
    /// button was pressed starts the motion (and is observation 0).
    fn watch_motion_start(&mut self, tick: u64, hand: &Pose) {
        if self.start_detected(hand) {
            let _ = self.interface.signal(tick, Signal::MotionStarted);
            self.begin_collection(hand);
        }
    }

    fn start_detected(&self, hand: &Pose) -> bool {
        self.motion_origin.is_some_and(|origin| {
            (hand.translation.vector - origin.translation.vector).norm()
                > self.settings.motion_start.displacement_threshold
        })
    }

    fn begin_collection(&mut self, hand: &Pose) {
        self.motion_started_at = Some(self.steps);
        self.observed.clear();
        self.observed.push(*hand);
        self.collecting = true;
    }

    /// Generating: sample the hand once per sample period and predict when enough is seen.
    fn collect(&mut self, tick: u64, input: &OperatorInput, robot: &RobotView<'_>) {
        let Some(started) = self.motion_started_at else {
            // After a reject: wait for a fresh motion.
            if self.start_detected(&input.hand) {
                self.begin_collection(&input.hand);
            }
            return;
        };
        let since = self.steps - started;
        if !self.collecting || since == 0 || !since.is_multiple_of(self.ticks_per_sample) {
            return;
        }
        self.observed.push(input.hand);
        if self.observed.len() < self.first_prediction_samples {
            return;
        }
        let Some(object) = robot.object.copied() else {
            return;
        };
        match predict(&self.tasks, &self.observed, &object, &self.settings.predict) {
            Ok(Prediction::Ambiguous { recognition }) => {
                let _ = self.interface.signal(tick, Signal::Ambiguous);
                self.log.push(LogEntry::Ambiguous {
                    tick,
                    observed_samples: self.observed.len(),
                    log_likelihood_gap: log_likelihood_gap(&recognition),
                });
                if self.observed.len() >= self.max_samples {
                    self.collecting = false;
                    self.log.push(LogEntry::GaveUp {
                        tick,
                        observed_samples: self.observed.len(),
                    });
                }
            }
            Ok(Prediction::Task(predicted)) => {
                let start = self.last_command.unwrap_or(input.hand);
                let waypoints = match &self.templates[predicted.task] {
                    None => Vec::new(),
                    Some(template) => match template.to_world(&self.door, &object) {
                        Ok(w) => fingers_down_grip(&w, &self.fingers_in_palm),
                        Err(reason) => {
                            self.log.push(LogEntry::TemplateRejected {
                                tick,
                                task: predicted.task,
                                reason,
                            });
                            self.collecting = false;
                            return;
                        }
                    },
                };
                let promp = &predicted.world_poses[predicted.current_index..];
                let length = self.build_reference(&start, promp, &waypoints);
                self.preview = Some(self.compute_preview(robot.ghost_q));
                let recognized = Recognized {
                    tick,
                    task: predicted.task,
                    speed: predicted.speed,
                    observed_samples: self.observed.len(),
                    log_likelihood_gap: log_likelihood_gap(&predicted.recognition),
                    t_world_object: object,
                };
                self.log.push(LogEntry::Recognized(recognized.clone()));
                self.recognized = Some(recognized);
                self.collecting = false;
                let _ = self.interface.signal(tick, Signal::PredictionReady(length));
            }
            Err(e) => {
                self.log.push(LogEntry::PredictionFailed {
                    tick,
                    reason: e.to_string(),
                });
                self.collecting = false;
            }
        }
    }

    /// The reference: handover from `start`, the conditioned mean `promp` (from the sample
    /// of the last observation), its tail blended into the first waypoint, then the waypoints.
    fn build_reference(
        &mut self,
        start: &Pose,
        promp: &[Pose],
        waypoints: &[super::affordance::WorldWaypoint],
    ) -> ReferenceLength {
        self.reference.clear();
        self.reference.push(*start);
        let handover = self.settings.handover_samples.max(1) as f64;
        for (k, pose) in promp.iter().enumerate().skip(1) {
            let w = (k as f64 / handover).min(1.0);
            self.reference.push(interpolate_pose(start, pose, w));
        }
        if self.reference.len() < 2 {
            self.reference.push(*start);
        }
        self.gripper_at.clear();
        self.next_gripper = 0;
        let promp_samples = self.reference.len();
        if let Some(first) = waypoints.first() {
            self.settings
                .blend
                .blend_tail(&mut self.reference, &first.pose);
            if let Some(action) = first.gripper {
                self.gripper_at.push((promp_samples - 1, action));
            }
            for pair in waypoints.windows(2) {
                let segment = MinimumJerkPose {
                    start: pair[0].pose,
                    end: pair[1].pose,
                    duration: pair[1].duration_s,
                };
                let n = ((pair[1].duration_s / self.sample_period).round() as usize).max(1);
                let dt = pair[1].duration_s / n as f64;
                for j in 1..=n {
                    self.reference.push(segment.sample(j as f64 * dt).pose);
                }
                if let Some(action) = pair[1].gripper {
                    self.gripper_at.push((self.reference.len() - 1, action));
                }
            }
        }
        ReferenceLength {
            promp_samples,
            template_samples: self.reference.len() - promp_samples,
            samples_per_tick: self.settings.control_dt / self.sample_period,
        }
    }

    /// The IK along the reference from the ghost's configuration, `ticks_per_sample` IK ticks
    /// per sample toward the linearly interpolated target.
    fn compute_preview(&mut self, ghost_q: &DVector<f64>) -> Preview {
        let mut q = ghost_q.clone();
        self.preview_ik.hold_feet_where_they_are(&self.model, &q);
        let mut joint_trajectory = Vec::with_capacity(self.reference.len());
        let mut palm_spline = Vec::with_capacity(self.reference.len());
        let mut max_deviation_m: f64 = 0.0;
        let n = self.ticks_per_sample;
        for k in 0..self.reference.len() {
            let from = self.reference[k.saturating_sub(1)];
            let to = self.reference[k];
            let steps = if k == 0 { 1 } else { n };
            for s in 1..=steps {
                let target = interpolate_pose(&from, &to, s as f64 / steps as f64);
                let targets = self.targets_for(FrameTarget::pose(&target));
                let output = self.preview_ik.solve_tick(&self.model, &q, &targets);
                q.copy_from(&output.q);
            }
            forward_kinematics(&self.model, &mut self.data, &q);
            let palm =
                update_frame_placement(&self.model, &mut self.data, self.palm_frame).to_isometry();
            max_deviation_m =
                max_deviation_m.max((palm.translation.vector - to.translation.vector).norm());
            joint_trajectory.push(q.clone());
            palm_spline.push(palm);
        }
        Preview {
            joint_trajectory,
            palm_spline,
            max_deviation_m,
        }
    }

    fn targets_for(&self, target: FrameTarget) -> IkTargets {
        IkTargets::palm(self.hand, target)
    }

    /// The palm command of this tick.
    fn command(
        &mut self,
        tick: u64,
        input: &OperatorInput,
        robot: &RobotView<'_>,
    ) -> AutonomyCommand {
        let state = self.interface.state();
        let (palm, gripper, source) = match state {
            AssistState::Disengaged
            | AssistState::Available
            | AssistState::Armed
            | AssistState::Generating => (
                self.operator_target(&input.hand),
                input.gripper,
                CommandSource::Operator,
            ),
            AssistState::Previewing => {
                let hold = self.last_command.unwrap_or(input.hand);
                (FrameTarget::pose(&hold), None, CommandSource::Hold)
            }
            AssistState::Executing | AssistState::Affordance | AssistState::Done => {
                let index = self.interface.reference_index().unwrap_or(0.0);
                let target = self.sample_reference(index, input.tilt);
                let gripper = self.due_gripper(tick, index);
                let commanded = target.to_pose();
                self.tracking_deviation_m =
                    (robot.palm.translation.vector - commanded.translation.vector).norm();
                self.max_tracking_deviation_m =
                    self.max_tracking_deviation_m.max(self.tracking_deviation_m);
                let source = if state == AssistState::Done {
                    CommandSource::Hold
                } else {
                    CommandSource::Reference
                };
                (target, gripper, source)
            }
        };
        self.last_command = Some(palm.to_pose());
        self.previous_hand = Some(input.hand);
        AutonomyCommand {
            palm,
            gripper,
            source,
        }
    }

    /// Direct control: the hand's pose with its backward-difference velocity fed forward
    /// (without it the whole-body controller damps the palm toward rest and lags the hand).
    fn operator_target(&self, hand: &Pose) -> FrameTarget {
        let mut target = FrameTarget::pose(hand);
        if let Some(previous) = &self.previous_hand {
            let dt = self.settings.control_dt;
            target.linear_velocity = (hand.translation.vector - previous.translation.vector) / dt;
            target.angular_velocity = so3_log(&(hand.rotation * previous.rotation.inverse())) / dt;
        }
        target
    }

    /// The reference at fractional `index`, with the feed-forward velocity of playing it at
    /// `tilt`.
    fn sample_reference(&self, index: f64, tilt: f64) -> FrameTarget {
        let last = self.reference.len().saturating_sub(1);
        let i = (index.floor() as usize).min(last);
        let j = (i + 1).min(last);
        let frac = (index - i as f64).clamp(0.0, 1.0);
        let (a, b) = (&self.reference[i], &self.reference[j]);
        let pose = interpolate_pose(a, b, frac);
        let moving = self.interface.state() != AssistState::Done && i != j;
        let rate = if moving {
            self.interface.options().joystick.rate(tilt) / self.sample_period
        } else {
            0.0
        };
        FrameTarget {
            position: Some(pose.translation.vector),
            orientation: Some(pose.rotation),
            linear_velocity: (b.translation.vector - a.translation.vector) * rate,
            angular_velocity: so3_log(&(b.rotation * a.rotation.inverse())) * rate,
        }
    }

    fn due_gripper(&mut self, tick: u64, index: f64) -> Option<GripperAction> {
        let mut due = None;
        while let Some(&(at, action)) = self.gripper_at.get(self.next_gripper) {
            if index + 1e-9 < at as f64 {
                break;
            }
            self.next_gripper += 1;
            self.log.push(LogEntry::Gripper { tick, action });
            due = Some(action);
        }
        due
    }
}

fn log_likelihood_gap(recognition: &crate::promp::Recognition) -> f64 {
    let mut lls: Vec<f64> = recognition
        .scores
        .iter()
        .map(|s| s.log_likelihood)
        .collect();
    lls.sort_by(|a, b| b.total_cmp(a));
    match (&recognition.decision, lls.as_slice()) {
        (_, [best, second, ..]) => best - second,
        (Decision::Task(_), _) => f64::INFINITY,
        _ => 0.0,
    }
}
