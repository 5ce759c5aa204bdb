//! One measured trial (DESIGN §1, §8): a synthetic operator opens the scenario's door by DC or
//! DC-AA from a start pose, on the rapier plant, until the door is open past the scenario's
//! success angle, the robot falls or the time limit passes.
//!
//! Per base tick: the head camera sees the marker (perception, seeded noise, occlusion by the
//! door's boxes); every IK tick the runner draws the [`DisplayedScene`] from the plant (what the
//! VR headset shows), the [`SyntheticOperator`] acts on it, the [`Autonomy`] turns the operator's
//! input, perception's estimate and the robot's own palm into a palm target and gripper commands
//! (in DC it passes the operator's hand through: the operator never presses assist), the
//! [`ControlChain`] tracks the target. The operator and the autonomy run [`sealed`] from the
//! door's ground truth.
//!
//! **Attempts.** Every close of the gripper begins an attempt; opening it ends it. An attempt
//! that ended with the door still short of the success angle failed, and the metrics say how
//! (ground truth, read after the fact): the hand closed on nothing ([`FailureKind::MissedGrasp`]);
//! it held the lever but the latch never released ([`FailureKind::TurnedButLatched`]); it
//! closed on nothing and the hand was then pushed against the latched door anyway
//! ([`FailureKind::Both`]); it held the lever, the latch released, but the door was not pushed
//! open before the hand let go ([`FailureKind::NotPushedOpen`]). An attempt still under way when
//! the trial ends is not counted as failed.

use crate::assist::palm_targets;
use std::time::Instant;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::assisted_door::{AssistedDoorSetup, AssistedRunError, RunBench};
use super::door_opening::DoorRunError;
use super::scripted::TrialFigures;
use super::truth::{GroundTruth, sealed};
use crate::assist::{AssistState, Event, GripperAction, LogEntry, RobotView};
use crate::control::IkTargets;
use crate::operator::{
    DisplayedScene, Method, OperatorDoorModel, OperatorEvent, OperatorParams, SyntheticOperator,
};
use crate::pose::Pose;
use crate::random::derive_seed;
use crate::sim::{DoorState, GraspAttempt, GraspOutcome, GripperCommand};

/// History samples are kept every this many base ticks (50 Hz at 1 ms).
pub const HISTORY_EVERY_TICKS: u64 = 20;
/// The hand counts as pushed against the door once it has moved this far, in the leaf's
/// opening direction, from where the gripper closed, m.
pub const PUSHED_M: f64 = 0.03;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    pub start_pose: String,
    pub method: Method,
    /// The operator (one draw of a profile).
    pub operator: OperatorParams,
    /// Sets the perception noise and the operator's misjudgement, motor noise and times.
    pub seed: u64,
    /// Simulated seconds before the trial counts as not completed (default: the scenario's).
    pub time_limit_s: Option<f64>,
    /// Keep the time history (50 Hz) for recording.
    pub record_history: bool,
    /// Also keep what an MCAP recording draws ([`crate::record::SceneTrack`], one entry per
    /// history sample; implies `record_history`).
    pub record_scene: bool,
}

/// How a failed attempt failed (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FailureKind {
    MissedGrasp,
    TurnedButLatched,
    Both,
    NotPushedOpen,
}

impl FailureKind {
    pub const ALL: [FailureKind; 4] = [
        FailureKind::MissedGrasp,
        FailureKind::TurnedButLatched,
        FailureKind::Both,
        FailureKind::NotPushedOpen,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FailureKind::MissedGrasp => "missed grasp",
            FailureKind::TurnedButLatched => "turned but latched",
            FailureKind::Both => "both",
            FailureKind::NotPushedOpen => "not pushed open",
        }
    }
}

/// One close-to-open of the gripper.
#[derive(Debug, Clone, PartialEq)]
pub struct Attempt {
    pub closed_at_s: f64,
    /// `None`: still closed when the trial ended.
    pub opened_at_s: Option<f64>,
    /// The close attached the hand to the lever.
    pub grasped: bool,
    /// How far the palm was from the lever's grip region when it closed: distance (m) and
    /// angle of the grasp axis to the lever (rad).
    pub grasp_offset: Option<(f64, f64)>,
    /// Largest lever turn during the attempt, rad.
    pub max_lever_rad: f64,
    /// The latch released during the attempt.
    pub unlatched: bool,
    /// The hand was pushed at least [`PUSHED_M`] in the opening direction.
    pub pushed: bool,
    /// The door opened past the success angle during it.
    pub opened_door: bool,
    /// How it failed (`None`: it opened the door or was still under way at the end).
    pub failure: Option<FailureKind>,
}

/// One sample of the time history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialSample {
    pub time_s: f64,
    /// The operator's tracked hand.
    pub hand: Pose,
    /// The palm the robot was commanded to.
    pub palm_target: Pose,
    /// The robot's measured palm.
    pub palm: Pose,
    /// The ghost robot's palm (the IK's output, which the whole-body controller tracks).
    pub ghost_palm: Pose,
    pub state: AssistState,
    pub gripper_closed: bool,
    pub lever_angle_rad: f64,
    pub leaf_angle_rad: f64,
    pub latched: bool,
    /// The blending weight at the play head ([`crate::assist::Autonomy::blend_weight`]).
    pub blend_weight: Option<f64>,
}

/// What one trial did (times in simulated s from its start).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    pub start_pose: String,
    pub method: Method,
    pub seed: u64,
    pub time_limit_s: f64,
    /// The door opened past the success angle within the limit.
    pub completed: bool,
    /// When it did; the time limit (or the fall) otherwise.
    pub time_on_task_s: f64,
    pub attempts: Vec<Attempt>,
    pub fell: bool,
    /// The operator fell back from DC-AA to DC.
    pub fell_back_to_dc: bool,
    pub max_opening_rad: f64,
    pub operator_log: Vec<OperatorEvent>,
    pub assistance_events: Vec<Event>,
    pub assistance_log: Vec<LogEntry>,
    pub history: Vec<TrialSample>,
    /// With [`TrialSpec::record_scene`]: the scene per history sample.
    pub scene: Option<crate::record::SceneTrack>,
    pub figures: TrialFigures,
    /// Where the wall-clock time went (measurement only: not deterministic, never written to
    /// a results file).
    pub wall: WallTimes,
}

/// Wall-clock seconds a trial spent in each part of its loop.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WallTimes {
    /// The rapier plant's steps.
    pub plant_s: f64,
    /// The control chain: IK at 200 Hz and the whole-body QP at 500 Hz.
    pub control_s: f64,
    /// The assistance: the autonomy's step (recognition, conditioning, blending, template).
    pub assistance_s: f64,
    /// The synthetic operator's `act`.
    pub operator_s: f64,
    /// Everything: the four above plus perception, the displayed scene, metrics and history.
    pub total_s: f64,
}

impl std::ops::AddAssign for WallTimes {
    fn add_assign(&mut self, other: WallTimes) {
        self.plant_s += other.plant_s;
        self.control_s += other.control_s;
        self.assistance_s += other.assistance_s;
        self.operator_s += other.operator_s;
        self.total_s += other.total_s;
    }
}

impl TrialOutcome {
    /// Attempts that failed.
    pub fn failed_attempts(&self) -> usize {
        self.attempts.iter().filter(|a| a.failure.is_some()).count()
    }

    /// Failed attempts of one kind.
    pub fn failures_of(&self, kind: FailureKind) -> usize {
        self.attempts
            .iter()
            .filter(|a| a.failure == Some(kind))
            .count()
    }

    /// The outcome as aligned text lines (the CLI's `trial` output).
    pub fn render(&self) -> String {
        let mut s = String::new();
        s += &format!(
            "trial                       start `{}`, {}, seed {}\n",
            self.start_pose,
            self.method.name(),
            self.seed
        );
        s += &format!(
            "completed                   {} in {:.3} s (limit {:.0} s){}\n",
            self.completed,
            self.time_on_task_s,
            self.time_limit_s,
            if self.fell { ", robot fell" } else { "" }
        );
        s += &format!(
            "attempts / failed           {} / {}{}\n",
            self.attempts.len(),
            self.failed_attempts(),
            if self.fell_back_to_dc {
                " (fell back to DC)"
            } else {
                ""
            }
        );
        for (i, a) in self.attempts.iter().enumerate() {
            s += &format!(
                "  attempt {:<2}                closed {:.2} s, opened {}, grasped {} (off {}), lever max {:.3} rad, unlatched {}, pushed {} → {}\n",
                i + 1,
                a.closed_at_s,
                a.opened_at_s
                    .map_or("never".to_string(), |t| format!("{t:.2} s")),
                a.grasped,
                a.grasp_offset.map_or("-".to_string(), |(d, r)| format!(
                    "{:.1} mm, {r:.2} rad",
                    d * 1e3
                )),
                a.max_lever_rad,
                a.unlatched,
                a.pushed,
                match (a.failure, a.opened_door) {
                    (Some(k), _) => k.name(),
                    (None, true) => "opened the door",
                    (None, false) => "under way at the end",
                }
            );
        }
        s += &format!(
            "max opening                 {:.3} rad\n",
            self.max_opening_rad
        );
        s += "operator log               ";
        for e in &self.operator_log {
            s += &format!(" {:.2} {:?};", e.time_s, e.action);
        }
        s += "\nassistance events          ";
        for e in &self.assistance_events {
            s += &format!(" {:.2} {:?};", e.tick as f64 * 1e-3, e.to);
        }
        s += "\nassistance log             ";
        for e in &self.assistance_log {
            s += &format!(" {};", log_entry_summary(e));
        }
        s += "\n";
        s += &self.figures.render();
        s
    }
}

impl TrialOutcome {
    /// The time history as CSV (one row per [`HISTORY_EVERY_TICKS`]; poses as position and
    /// `[x, y, z, w]` quaternion).
    pub fn history_csv(&self) -> String {
        let mut s = String::from(
            "time_s,state,gripper_closed,lever_rad,leaf_rad,latched,\
             hand_x,hand_y,hand_z,hand_qx,hand_qy,hand_qz,hand_qw,\
             target_x,target_y,target_z,target_qx,target_qy,target_qz,target_qw,\
             palm_x,palm_y,palm_z,palm_qx,palm_qy,palm_qz,palm_qw,\
             ghost_x,ghost_y,ghost_z,ghost_qx,ghost_qy,ghost_qz,ghost_qw\n",
        );
        let pose = |p: &Pose| {
            let q = crate::pose::quaternion_to_xyzw(&p.rotation);
            let v = p.translation.vector;
            format!(
                "{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                v.x, v.y, v.z, q[0], q[1], q[2], q[3]
            )
        };
        for h in &self.history {
            s += &format!(
                "{:.3},{:?},{},{:.6},{:.6},{},{},{},{},{}\n",
                h.time_s,
                h.state,
                h.gripper_closed,
                h.lever_angle_rad,
                h.leaf_angle_rad,
                h.latched,
                pose(&h.hand),
                pose(&h.palm_target),
                pose(&h.palm),
                pose(&h.ghost_palm)
            );
        }
        s
    }
}

/// The attempt bookkeeping of the metrics (ground truth).
struct AttemptTracker {
    attempts: Vec<Attempt>,
    closed_palm: Option<Vector3<f64>>,
    opening_direction: Vector3<f64>,
}

impl AttemptTracker {
    fn close(&mut self, t: f64, grasp: Option<GraspAttempt>, palm: &Pose) {
        let offset = grasp.and_then(|g| match g.outcome {
            GraspOutcome::Attached { offset, .. } => Some(offset),
            GraspOutcome::Missed { nearest } => nearest.map(|(_, o)| o),
        });
        self.attempts.push(Attempt {
            closed_at_s: t,
            opened_at_s: None,
            grasped: grasp.is_some_and(|g| g.attached()),
            grasp_offset: offset.map(|o| (o.distance_m, o.angle_rad)),
            max_lever_rad: 0.0,
            unlatched: false,
            pushed: false,
            opened_door: false,
            failure: None,
        });
        self.closed_palm = Some(palm.translation.vector);
    }

    fn observe(&mut self, door: &DoorState, palm: &Pose, opened: bool) {
        let (Some(a), Some(closed)) = (self.attempts.last_mut(), self.closed_palm) else {
            return;
        };
        if a.opened_at_s.is_some() {
            return;
        }
        a.max_lever_rad = a.max_lever_rad.max(door.handle_angle_rad);
        a.unlatched |= !door.latched;
        a.pushed |= (palm.translation.vector - closed).dot(&self.opening_direction) >= PUSHED_M;
        a.opened_door |= opened;
    }

    fn open(&mut self, t: f64) {
        if let Some(a) = self.attempts.last_mut().filter(|a| a.opened_at_s.is_none()) {
            a.opened_at_s = Some(t);
            if !a.opened_door {
                a.failure = Some(match (a.grasped, a.unlatched, a.pushed) {
                    (false, _, true) => FailureKind::Both,
                    (false, _, false) => FailureKind::MissedGrasp,
                    (true, false, _) => FailureKind::TurnedButLatched,
                    (true, true, _) => FailureKind::NotPushedOpen,
                });
            }
        }
        self.closed_palm = None;
    }
}

impl AssistedDoorSetup {
    /// Runs one trial (module documentation).
    pub fn run_trial(&self, spec: &TrialSpec) -> Result<TrialOutcome, AssistedRunError> {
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
        } = self.bench(&spec.start_pose)?;
        let time_limit_s = spec.time_limit_s.unwrap_or(self.scenario.time.limit_s);
        if !(time_limit_s.is_finite() && time_limit_s > 0.0) {
            return Err(DoorRunError::TimeLimit(time_limit_s).into());
        }
        let model = &self.model;
        let hand = self.library.hand;
        let t_world_door = self.geometry.door_pose;
        let plant_dt = plant.dt();
        let key = start_index as u64;
        let mut perception_rng = ChaCha8Rng::seed_from_u64(derive_seed(spec.seed, &[key, 0]));
        let door_model = OperatorDoorModel::new(&self.kinematics, &self.template, &fingers)
            .ok_or(super::door_tasks::DoorTaskError::EmptyTemplate)?;
        let mut operator = SyntheticOperator::new(
            spec.operator,
            door_model,
            spec.method,
            plant.frame_pose(palm),
            derive_seed(spec.seed, &[key, 2]),
        );
        let success_angle = self
            .scenario
            .success
            .door_open_angle_rad
            .unwrap_or(f64::INFINITY);
        let opening_direction = {
            let k = &self.kinematics;
            let moved = k.grasp_in_object(0.1, 0.0).translation.vector
                - k.grasp_in_object(0.0, 0.0).translation.vector;
            t_world_door.rotation * moved.normalize()
        };
        let mut attempts = AttemptTracker {
            attempts: Vec::new(),
            closed_palm: None,
            opening_direction,
        };
        let mut figures = TrialFigures {
            min_com_margin: f64::INFINITY,
            ..TrialFigures::default()
        };
        let mut door = GroundTruth::new(plant.door_state(door_id).ok_or(DoorRunError::NoDoor {
            path: self.scenario_path.clone(),
        })?);
        let steps = (time_limit_s / plant_dt).round() as u64;
        let keep_history = spec.record_history || spec.record_scene;
        let mut scene_track = spec.record_scene.then(|| {
            crate::record::SceneTrack::with_capacity(
                model.nq(),
                steps as usize / HISTORY_EVERY_TICKS as usize + 1,
            )
        });
        let mut history = Vec::with_capacity(if keep_history {
            (steps / HISTORY_EVERY_TICKS + 1) as usize
        } else {
            0
        });
        let mut targets = IkTargets::default();
        let mut preview_path: Vec<Pose> = Vec::with_capacity(256);
        let mut ghost_data = crate::robot::Data::new(model);
        let mut gripper_closed = false;
        let mut input = crate::assist::OperatorInput::hand_only(plant.frame_pose(palm));
        let mut opened_at = None;
        let mut max_opening: f64 = 0.0;
        let trial_started = Instant::now();
        let mut wall = WallTimes::default();
        let mut ticks_run = 0;
        for tick in 0..steps {
            let t = tick as f64 * plant_dt;
            camera.observe(tick, &*plant, &door.get().leaf_pose, &mut perception_rng);
            if chain.is_ik_tick(tick) {
                let palm_now = plant.frame_pose(palm);
                // The ghost's path as displayed (a copy: the autonomy steps below).
                preview_path.clear();
                let preview_shown = autonomy.state() == AssistState::Previewing;
                if let Some(p) = autonomy.preview().filter(|_| preview_shown) {
                    preview_path.extend_from_slice(&p.palm_spline);
                }
                let state = door.get();
                let scene = DisplayedScene {
                    time_s: t,
                    eye: plant.frame_pose(camera.frame()).translation.vector,
                    palm: palm_now,
                    gripper_closed,
                    door: t_world_door,
                    lever_angle_rad: state.handle_angle_rad,
                    leaf_angle_rad: state.opening_angle_rad,
                    panel: autonomy.state(),
                    preview: preview_shown.then_some(preview_path.as_slice()),
                };
                let object = camera.estimate();
                let ghost_q = chain.ghost_configuration();
                let command = sealed(|| {
                    let started = Instant::now();
                    input = operator.act(&scene);
                    let acted = Instant::now();
                    wall.operator_s += (acted - started).as_secs_f64();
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
                    command
                });
                targets = palm_targets(hand, command.palm);
                match command.gripper {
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
                if let Some(track) = scene_track
                    .as_mut()
                    .filter(|_| tick.is_multiple_of(HISTORY_EVERY_TICKS))
                {
                    let preview = autonomy.preview().map(|p| (p, autonomy.reference()));
                    track.push(
                        plant.configuration().as_slice(),
                        chain.ghost_configuration().as_slice(),
                        door.get(),
                        &input,
                        preview,
                    );
                }
                if keep_history && tick.is_multiple_of(HISTORY_EVERY_TICKS) {
                    let state = door.get();
                    history.push(TrialSample {
                        time_s: t,
                        hand: input.hand,
                        palm_target: command.palm.to_pose(),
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
                        state: autonomy.state(),
                        gripper_closed,
                        lever_angle_rad: state.handle_angle_rad,
                        leaf_angle_rad: state.opening_angle_rad,
                        latched: state.latched,
                        blend_weight: autonomy.blend_weight(),
                    });
                }
            }
            let started = Instant::now();
            chain.control(
                model,
                &mut *plant,
                tick,
                t,
                &targets,
                None,
                &mut figures,
                false,
            )?;
            let controlled = Instant::now();
            plant.step();
            wall.plant_s += controlled.elapsed().as_secs_f64();
            wall.control_s += (controlled - started).as_secs_f64();
            ticks_run = tick + 1;
            balance.record(model, &*plant, &chain.polygon, &mut figures);
            if let Some(state) = plant.door_state(door_id) {
                door.set(state);
            }
            let state = door.get();
            max_opening = max_opening.max(state.opening_angle_rad);
            let opened = state.opening_angle_rad >= success_angle;
            attempts.observe(state, &plant.frame_pose(palm), opened);
            if opened {
                opened_at = Some(ticks_run as f64 * plant_dt);
                break;
            }
            if figures.fell {
                break;
            }
        }
        let elapsed = ticks_run as f64 * plant_dt;
        figures.simulated_seconds = elapsed;
        figures.wall_seconds = trial_started.elapsed().as_secs_f64();
        wall.total_s = figures.wall_seconds;
        figures.real_time_factor = figures.simulated_seconds / figures.wall_seconds.max(1e-9);
        figures.wbc_failures = chain.wbc_failures();
        let fell_back_to_dc = spec.method == Method::Assisted && operator.in_direct_control();
        Ok(TrialOutcome {
            start_pose: start.name.clone(),
            method: spec.method,
            seed: spec.seed,
            time_limit_s,
            completed: opened_at.is_some(),
            time_on_task_s: opened_at.unwrap_or(if figures.fell { elapsed } else { time_limit_s }),
            attempts: attempts.attempts,
            fell: figures.fell,
            fell_back_to_dc,
            max_opening_rad: max_opening,
            operator_log: operator.log().to_vec(),
            assistance_events: autonomy.events().to_vec(),
            assistance_log: autonomy.log().to_vec(),
            history,
            scene: scene_track,
            figures,
            wall,
        })
    }
}

/// One line of the assistance's log.
fn log_entry_summary(entry: &LogEntry) -> String {
    match entry {
        LogEntry::Recognized(r) => format!(
            "{:.2} recognized task {} from {} samples (lead {:.1})",
            r.tick as f64 * 1e-3,
            r.task,
            r.observed_samples,
            r.log_likelihood_gap
        ),
        other => format!("{other:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shut(handle: f64, latched: bool, opening: f64) -> DoorState {
        DoorState {
            opening_angle_rad: opening,
            opening_rate_rad_per_s: 0.0,
            handle_angle_rad: handle,
            handle_rate_rad_per_s: 0.0,
            latched,
            leaf_pose: Pose::identity(),
            handle_pose: Pose::identity(),
            grip_start: nalgebra::Point3::origin(),
            grip_end: nalgebra::Point3::origin(),
            grasp_pose: Pose::identity(),
            marker_pose: Pose::identity(),
        }
    }

    fn tracker() -> AttemptTracker {
        AttemptTracker {
            attempts: Vec::new(),
            closed_palm: None,
            opening_direction: Vector3::x(),
        }
    }

    fn grasp(attached: bool) -> Option<GraspAttempt> {
        let offset = crate::sim::GraspOffset {
            distance_m: if attached { 0.005 } else { 0.04 },
            angle_rad: 0.1,
        };
        Some(GraspAttempt {
            tick: 0,
            outcome: if attached {
                GraspOutcome::Attached {
                    door: crate::sim::DoorId(0),
                    offset,
                }
            } else {
                GraspOutcome::Missed {
                    nearest: Some((crate::sim::DoorId(0), offset)),
                }
            },
        })
    }

    /// Runs one attempt: closes (attached or not), sees each door state with the palm moved
    /// by `push` along the opening direction, opens.
    fn attempt(attached: bool, states: &[DoorState], push: f64, opened: bool) -> Attempt {
        let mut t = tracker();
        t.close(1.0, grasp(attached), &Pose::identity());
        for s in states {
            t.observe(s, &Pose::translation(push, 0.0, 0.0), opened);
        }
        t.open(2.0);
        t.attempts.pop().expect("one attempt")
    }

    #[test]
    fn failed_attempts_are_classified_by_what_the_plant_saw() {
        let latched = shut(0.0, true, 0.0);
        let turned_latched = shut(0.45, true, 0.0);
        let unlatched = shut(0.6, false, 0.0);
        let a = attempt(false, &[latched], 0.0, false);
        assert_eq!(a.failure, Some(FailureKind::MissedGrasp));
        assert_eq!(a.grasp_offset, Some((0.04, 0.1)));
        let a = attempt(false, &[latched], PUSHED_M + 0.01, false);
        assert_eq!(a.failure, Some(FailureKind::Both));
        let a = attempt(true, &[turned_latched], PUSHED_M + 0.01, false);
        assert_eq!(a.failure, Some(FailureKind::TurnedButLatched));
        assert!((a.max_lever_rad - 0.45).abs() < 1e-15);
        let a = attempt(true, &[turned_latched, unlatched], 0.0, false);
        assert_eq!(a.failure, Some(FailureKind::NotPushedOpen));
        let a = attempt(true, &[unlatched], PUSHED_M + 0.01, true);
        assert_eq!(a.failure, None);
        assert!(a.opened_door);
    }

    #[test]
    fn an_attempt_under_way_at_the_end_is_not_a_failure() {
        let mut t = tracker();
        t.close(1.0, grasp(false), &Pose::identity());
        t.observe(&shut(0.0, true, 0.0), &Pose::identity(), false);
        assert_eq!(t.attempts[0].failure, None);
        assert_eq!(t.attempts[0].opened_at_s, None);
    }
}
