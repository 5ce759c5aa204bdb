//! The control chain of a trial (DESIGN §6.2): the IK QP streams the ghost robot at 200 Hz,
//! the whole-body QP turns it into torques at 500 Hz on the plant's 1 kHz steps.
//!
//! Between IK ticks the WBC tracks the ghost moving on at the IK's velocity from the
//! configuration the IK started from (`q_g(t) = q_k ⊕ q̇_k (t − t_k)`), so the posture reference
//! is continuous instead of a staircase that leads by one IK tick.

use std::time::Instant;

use nalgebra::{DVector, Vector2};

use super::error::RunError;
use super::metrics::TrialFigures;
use super::profile::WallTimes;
use crate::control::ik::{LEFT_PALM, RIGHT_PALM};
use crate::control::{
    ActiveSetQp, IkSettings, IkSolver, IkTargets, QpStatus, WbcCommand, WbcReferences, WbcSettings,
    WholeBodyController,
};
use crate::robot::{
    Data, Force, FrameIndex, MissingFrame, Model, forward_kinematics, integrate,
    update_frame_placement,
};
use crate::sim::Plant;

/// The chain of a trial: the IK streaming the ghost robot, the WBC tracking it on the plant
/// (module documentation).
///
/// Both QPs use the warm-started active-set solver ([`ActiveSetQp`]): 9–15× faster than Clarabel
/// on these problems and allocation-free, and checked against Clarabel on every IK and WBC
/// problem of `tests/control/control_active_set.rs`.
pub struct ControlChain {
    ik: IkSolver<ActiveSetQp>,
    wbc: WholeBodyController<ActiveSetQp>,
    ik_every: u64,
    wbc_every: u64,
    /// Ghost: the IK's last start configuration and velocity, and the interpolated reference.
    ghost_from: DVector<f64>,
    ghost_v: DVector<f64>,
    ghost_q: DVector<f64>,
    ghost_time: f64,
    targets: IkTargets,
    /// The IK's support polygon (empty before its first tick).
    polygon: Vec<Vector2<f64>>,
    /// When set, the WBC's palm tasks track the ghost's palms (FK of the ghost configuration)
    /// instead of the IK's targets, so that they never pull ahead of the posture backbone.
    palms_from_ghost: Option<GhostPalms>,
}

/// Scratch for [`ControlChain::palms_from_ghost`].
struct GhostPalms {
    data: Data,
    frames: [FrameIndex; 2],
    targets: IkTargets,
}

impl GhostPalms {
    fn new(model: &Model) -> Result<GhostPalms, MissingFrame> {
        let frame = |name: &'static str| model.frame_index(name).ok_or(MissingFrame(name));
        Ok(GhostPalms {
            data: Data::new(model),
            frames: [frame(LEFT_PALM)?, frame(RIGHT_PALM)?],
            targets: IkTargets::default(),
        })
    }

    /// `targets` with each palm's pose replaced by the ghost's.
    fn retarget(
        &mut self,
        model: &Model,
        ghost_q: &DVector<f64>,
        targets: &IkTargets,
    ) -> &IkTargets {
        self.targets = *targets;
        forward_kinematics(model, &mut self.data, ghost_q);
        for (slot, frame) in [&mut self.targets.left_palm, &mut self.targets.right_palm]
            .into_iter()
            .zip(self.frames)
        {
            if let Some(target) = slot.as_mut() {
                let pose = update_frame_placement(model, &mut self.data, frame).to_isometry();
                target.position = Some(pose.translation.vector);
                target.orientation = Some(pose.rotation);
            }
        }
        &self.targets
    }
}

impl ControlChain {
    pub fn new(
        model: &Model,
        ik: IkSettings,
        wbc: WbcSettings,
        q0: &DVector<f64>,
        plant_dt: f64,
    ) -> Result<ControlChain, RunError> {
        let ik_every = ((ik.dt / plant_dt).round() as u64).max(1);
        let wbc_every = ((wbc.dt / plant_dt).round() as u64).max(1);
        Ok(ControlChain {
            ik: IkSolver::with_solver(model, ik, ActiveSetQp::default(), q0)?,
            wbc: WholeBodyController::with_solver(model, wbc, ActiveSetQp::default(), q0)?,
            ik_every,
            wbc_every,
            ghost_from: q0.clone(),
            ghost_v: DVector::zeros(model.nv()),
            ghost_q: q0.clone(),
            ghost_time: 0.0,
            targets: IkTargets::default(),
            polygon: Vec::new(),
            palms_from_ghost: None,
        })
    }

    /// Makes the joints of `q` the IK's privileged posture (default: all zero), e.g. to keep a
    /// head turned toward the work.
    pub fn set_privileged_posture(&mut self, q: &DVector<f64>) -> Result<(), RunError> {
        let joints: Vec<f64> = q.iter().skip(7).copied().collect();
        self.ik.set_privileged_posture(&joints)?;
        Ok(())
    }

    /// Makes the WBC's palm tasks track the ghost's palms (forward kinematics of the ghost
    /// configuration) instead of the IK's targets, so that they never pull ahead of the posture
    /// backbone.
    pub fn track_ghost_palms(&mut self, model: &Model) -> Result<(), MissingFrame> {
        self.palms_from_ghost = Some(GhostPalms::new(model)?);
        Ok(())
    }

    /// The IK's support polygon (empty before its first tick).
    pub fn support_polygon(&self) -> &[Vector2<f64>] {
        &self.polygon
    }

    /// Whether plant tick `tick` starts an IK tick (when [`ControlChain::control`] asks for
    /// new targets).
    pub fn is_ik_tick(&self, tick: u64) -> bool {
        tick.is_multiple_of(self.ik_every)
    }

    /// Plant ticks per IK (control) tick.
    pub fn ik_every(&self) -> u64 {
        self.ik_every
    }

    /// WBC ticks in `steps` plant ticks.
    pub fn wbc_ticks_in(&self, steps: u64) -> u64 {
        steps.div_ceil(self.wbc_every)
    }

    /// The ghost robot's configuration (the WBC's posture reference).
    pub fn ghost_configuration(&self) -> &DVector<f64> {
        &self.ghost_q
    }

    /// The chain's work before plant tick `tick` at time `t`: on IK ticks a new IK solve for
    /// `targets`, on WBC ticks new torques on the plant (with `known_wrench` fed forward).
    /// Counts into `figures` and times its IK and WBC ticks into `wall`; records each WBC
    /// tick's wall time when `record_tick_times`.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        model: &Model,
        plant: &mut dyn Plant,
        tick: u64,
        t: f64,
        targets: &IkTargets,
        known_wrench: Option<(FrameIndex, Force)>,
        figures: &mut TrialFigures,
        wall: &mut WallTimes,
        record_tick_times: bool,
    ) -> Result<(), RunError> {
        if tick.is_multiple_of(self.ik_every) {
            self.targets = *targets;
            self.ghost_from.copy_from(&self.ghost_q);
            let ik_start = Instant::now();
            let output = self.ik.solve_tick(model, &self.ghost_from, &self.targets);
            wall.ik_s += ik_start.elapsed().as_secs_f64();
            if output.is_hold() {
                figures.ik_failures += 1;
            }
            self.ghost_v.copy_from(&output.v);
            self.ghost_time = t;
            if self.polygon.is_empty() {
                self.polygon.extend_from_slice(self.ik.support_polygon());
            }
        }
        if tick.is_multiple_of(self.wbc_every) {
            integrate(
                model,
                &self.ghost_from,
                &self.ghost_v,
                t - self.ghost_time,
                &mut self.ghost_q,
            );
            self.wbc.set_known_external_wrench(known_wrench);
            let targets = match self.palms_from_ghost.as_mut() {
                Some(ghost) => ghost.retarget(model, &self.ghost_q, &self.targets),
                None => &self.targets,
            };
            let references = WbcReferences {
                ghost_q: &self.ghost_q,
                ghost_v: &self.ghost_v,
                targets,
            };
            let tick_start = Instant::now();
            let output =
                self.wbc
                    .compute_torques(plant.configuration(), plant.velocity(), &references);
            let tick_seconds = tick_start.elapsed().as_secs_f64();
            figures.wbc_wall_seconds += tick_seconds;
            wall.wbc_ticks += 1;
            wall.wbc_full_qp_ticks += u64::from(output.full_qp_solved);
            if record_tick_times {
                figures.wbc_tick_seconds.push(tick_seconds);
            }
            figures.wbc_ticks += 1;
            figures.wbc_full_qp_solves += u64::from(output.full_qp_solved);
            figures.wbc_max_iterations = figures.wbc_max_iterations.max(output.iterations);
            figures.wbc_almost_solved += u64::from(output.status == QpStatus::AlmostSolved);
            if !output.status.has_solution() {
                figures.last_wbc_failure = Some(output.status);
            }
            figures.wbc_joint_hold_ticks += u64::from(output.command == WbcCommand::JointHold);
            figures.max_effort_ratio = figures.max_effort_ratio.max(output.effort_ratio);
            plant.set_joint_torques(&output.tau)?;
            wall.wbc += self.wbc.tick_times();
        }
        Ok(())
    }

    /// The WBC's failed solves so far.
    pub fn wbc_failures(&self) -> u64 {
        self.wbc.failures()
    }

    /// Simulated time over which every WBC tick has failed, up to now, s (0 after a solved
    /// tick).
    pub fn wbc_failing_for_s(&self) -> f64 {
        f64::from(self.wbc.consecutive_failures()) * self.wbc.settings().dt
    }
}
