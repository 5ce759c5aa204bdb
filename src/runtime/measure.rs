//! What a trial measures and keeps ([`Measures`]): after every step the balance and limits,
//! the operated palm against its command, the door (opening, lever, latch, success), the
//! attempts and a scripted driver's settle goals; at the 50 Hz history ticks the history and
//! the MCAP scene track. Everything here reads the plant as ground truth, after the driver and
//! the assistance have acted.

use nalgebra::{DVector, UnitQuaternion, Vector2, Vector3};

use super::attempts::AttemptTracker;
use super::balance::BalanceTrace;
use super::metrics::{BalanceMonitor, TrialFigures, polygon_margin};
use super::outcome::{DoorFigures, PalmTracking};
use super::scene::{HISTORY_EVERY_TICKS, SceneTrack, TrialSample};
use crate::assist::{Autonomy, OperatorInput};
use crate::control::FrameTarget;
use crate::operator::SettleGoals;
use crate::pose::{Pose, geodesic_angle};
use crate::robot::{
    Data, FrameIndex, MissingFrame, Model, center_of_mass, frames_forward_kinematics,
    update_frame_placement,
};
use crate::sim::{DoorId, DoorState, Plant, Side};

/// The frames a trial shows its driver and measures.
pub(super) struct Frames {
    pub palms: [FrameIndex; 2],
    pub chest: FrameIndex,
    pub eye: Option<FrameIndex>,
}

impl Frames {
    pub fn new(model: &Model) -> Result<Frames, MissingFrame> {
        use crate::control::ik::{CHEST, palm_frame_name};
        let frame = |name: &'static str| model.frame_index(name).ok_or(MissingFrame(name));
        Ok(Frames {
            palms: [
                frame(palm_frame_name(Side::Left))?,
                frame(palm_frame_name(Side::Right))?,
            ],
            chest: frame(CHEST)?,
            eye: model.frame_index(crate::robot::HEAD_CAMERA),
        })
    }
}

/// Whether the trial goes on after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Next {
    Continue,
    /// The door opened past the success angle.
    Opened,
    /// The robot fell, and the trial stops on a fall.
    Fell,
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

/// What one sample of the history and the scene track holds besides the plant's state.
pub(super) struct Sample<'a> {
    pub time_s: f64,
    pub input: OperatorInput,
    pub palm: Pose,
    pub palm_target: Option<FrameTarget>,
    pub gripper_closed: bool,
    pub autonomy: Option<&'a Autonomy>,
    pub door: Option<&'a DoorState>,
    pub ghost_q: &'a DVector<f64>,
    /// The support polygon the balance is measured against (empty: not known yet).
    pub polygon: &'a [Vector2<f64>],
}

/// Everything a trial measures and keeps (module documentation).
pub(super) struct Measures {
    pub figures: TrialFigures,
    pub attempts: AttemptTracker,
    pub door: Option<DoorFigures>,
    pub palm: PalmTracking,
    pub history: Vec<TrialSample>,
    pub scene: Option<SceneTrack>,
    balance: BalanceMonitor,
    /// With the history: the feet's wrench between samples.
    trace: Option<BalanceTrace>,
    settle: Option<SettleMeasure>,
    keep_history: bool,
    success_angle: f64,
    stop_on_fall: bool,
    ghost_data: Data,
}

impl Measures {
    /// Measures from the plant's state now, for a trial of `steps` base ticks.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: &Model,
        plant: &dyn Plant,
        steps: u64,
        opening_direction: Vector3<f64>,
        success_angle: Option<f64>,
        keep: (bool, bool),
        stop_on_fall: bool,
    ) -> Result<Measures, MissingFrame> {
        let (keep_history, keep_scene) = keep;
        let samples = (steps / HISTORY_EVERY_TICKS + 1) as usize;
        Ok(Measures {
            figures: TrialFigures {
                min_com_margin: f64::INFINITY,
                ..TrialFigures::default()
            },
            attempts: AttemptTracker::new(opening_direction),
            door: success_angle.map(|_| DoorFigures::default()),
            palm: PalmTracking::default(),
            history: Vec::with_capacity(if keep_history { samples } else { 0 }),
            scene: keep_scene.then(|| SceneTrack::with_capacity(model.nq(), samples)),
            balance: BalanceMonitor::new(model, plant)?,
            trace: keep_history
                .then(|| BalanceTrace::new(model, plant))
                .transpose()?,
            settle: None,
            keep_history,
            success_angle: success_angle.unwrap_or(f64::INFINITY),
            stop_on_fall,
            ghost_data: Data::new(model),
        })
    }

    /// Measures a scripted driver's settle goals from now on.
    pub fn settle_on(&mut self, goals: Option<SettleGoals>) {
        self.settle = goals.map(SettleMeasure::new);
    }

    /// Keeps a history sample (and a scene sample with a door) at a 50 Hz control tick.
    pub fn sample(&mut self, model: &Model, plant: &dyn Plant, hand_palm: FrameIndex, s: Sample) {
        if let (Some(track), Some(door)) = (self.scene.as_mut(), s.door) {
            let preview = s
                .autonomy
                .and_then(|a| a.preview().map(|p| (p, a.reference())));
            track.push(
                plant.configuration().as_slice(),
                s.ghost_q.as_slice(),
                door,
                &s.input,
                preview,
            );
        }
        if !self.keep_history {
            return;
        }
        let mut balance = match self.trace.as_mut() {
            Some(trace) => trace.sample(model, plant, s.polygon),
            None => return,
        };
        // The ghost's kinematics, for its palm and its CoM.
        center_of_mass(model, &mut self.ghost_data, s.ghost_q);
        if !s.polygon.is_empty() {
            let c = self.ghost_data.com;
            balance.ghost_com_margin_m = polygon_margin(s.polygon, &Vector2::new(c.x, c.y));
        }
        let ghost_palm =
            update_frame_placement(model, &mut self.ghost_data, hand_palm).to_isometry();
        self.history.push(TrialSample {
            time_s: s.time_s,
            hand: s.input.hand,
            palm_target: s.palm_target.map_or(s.palm, |p| p.to_pose()),
            palm: s.palm,
            ghost_palm,
            state: s
                .autonomy
                .map_or(crate::assist::AssistState::Disengaged, Autonomy::state),
            gripper_closed: s.gripper_closed,
            lever_angle_rad: s.door.map_or(0.0, |d| d.handle_angle_rad),
            leaf_angle_rad: s.door.map_or(0.0, |d| d.opening_angle_rad),
            latched: s.door.is_some_and(|d| d.latched),
            blend_weight: s.autonomy.and_then(Autonomy::blend_weight),
            balance,
        });
    }

    /// Measures the plant after the step that ended at `t`: balance and limits, the settle
    /// goals, the operated palm against `palm_target`, the door and the attempts. `door`: the
    /// door's id and its ground truth, updated here.
    #[allow(clippy::too_many_arguments)]
    pub fn after_step(
        &mut self,
        t: f64,
        model: &Model,
        plant: &dyn Plant,
        frames: &Frames,
        hand: Side,
        palm_target: Option<&FrameTarget>,
        polygon: &[nalgebra::Vector2<f64>],
        door: Option<(DoorId, &mut super::truth::GroundTruth<DoorState>)>,
    ) -> Next {
        self.balance
            .record(model, plant, polygon, &mut self.figures);
        if let Some(trace) = self.trace.as_mut() {
            trace.after_step(plant, self.balance.com());
        }
        if let Some(settle) = self.settle.as_mut() {
            settle.record(t, plant, frames);
        }
        let palm = plant.frame_pose(frames.palms[hand.index()]);
        if let Some(target) = palm_target {
            let reference = target.to_pose();
            let position_error = (palm.translation.vector - reference.translation.vector).norm();
            self.palm.max_position_error_m = self.palm.max_position_error_m.max(position_error);
            self.palm.max_orientation_error_rad = self
                .palm
                .max_orientation_error_rad
                .max(geodesic_angle(&palm.rotation, &reference.rotation));
            if plant.held_door(hand).is_some() {
                self.palm.max_position_error_grasped_m =
                    self.palm.max_position_error_grasped_m.max(position_error);
            }
        }
        if let (Some((id, truth)), Some(figures)) = (door, self.door.as_mut()) {
            if let Some(state) = plant.door_state(id) {
                truth.set(state);
            }
            let state = truth.get();
            figures.max_opening_rad = figures.max_opening_rad.max(state.opening_angle_rad);
            figures.max_handle_angle_rad = figures.max_handle_angle_rad.max(state.handle_angle_rad);
            if !state.latched && figures.unlatched_at_s.is_none() {
                figures.unlatched_at_s = Some(t);
            }
            let opened = state.opening_angle_rad >= self.success_angle;
            self.attempts.observe(state, &palm, opened);
            if opened {
                figures.opened_at_s = Some(t);
                return Next::Opened;
            }
        }
        if self.figures.fell && self.stop_on_fall {
            return Next::Fell;
        }
        Next::Continue
    }

    /// The settle figures at the end of the trial.
    pub fn finish(
        &mut self,
        model: &Model,
        plant: &dyn Plant,
        frames: &Frames,
        ghost_q: &DVector<f64>,
    ) {
        if let Some(settle) = &self.settle {
            settle.finish(model, plant, frames, ghost_q, &mut self.figures);
        }
    }
}
