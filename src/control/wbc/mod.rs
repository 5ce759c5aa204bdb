//! The whole-body momentum QP (DESIGN §6.2; paper §II-G; Koolen et al., "Design of a
//! momentum-based control framework and application to the humanoid robot Atlas", IJHR 2016):
//! at every controller tick, the joint and base accelerations `q̈` (nv) and the contact force
//! magnitudes `ρ` (4 friction-pyramid basis vectors at each of the 4 sole corners of each foot)
//! that best realize the desired momentum rate and task accelerations under the floating-base
//! dynamics, friction and the torque limits; then the joint torques by inverse dynamics.
//!
//! ```text
//! minimize   ½ Σ_k w_k ‖J_k q̈ + J̇_k v − a_k‖²                       (tasks, eq. below)
//!            + ½ w_G ‖(A_G q̈ + Ȧ_G v − ḣ_des) / m‖²                 (momentum rate)
//!            + ½ w_post ‖q̈_j − q̈_post‖² + ½ ε_q̈ ‖q̈‖² + ½ ε_ρ ‖ρ‖²
//! subject to M_base q̈ + h_base = Σ_c J_c,baseᵀ B_c ρ_c + τ_ext,base   (6 rows)
//!            J_sole q̈ + J̇_sole v = −k_foot J_sole v                  (12 rows, both feet)
//!            −τ_max ≤ M_j q̈ + h_j + d q̇_j − Σ_c J_c,jᵀ B_c ρ_c − τ_ext,j ≤ τ_max
//!            q̈_min ≤ q̈_j ≤ q̈_max,   ρ ≥ ρ_min
//! ```
//!
//! - Task accelerations are PD laws, `a = kp e + kd (ν_ref − J v)` with `e` the world-frame
//!   pose error (position difference; rotation vector `log(R_ref Rᵀ)`), `LocalWorldAligned`
//!   Jacobians and the drift `J̇ v` of [`crate::robot::frame_acceleration_drift`]. The palms
//!   and chest track the IK's targets ([`IkTargets`]); the joints track the IK's ghost robot
//!   (`q_g, q̇_g`) with `q̈_post = kp (q_g − q) + kd (q̇_g − q̇)` — the backbone: the ghost is
//!   already a consistent whole-body solution, the task rows only remove the residual.
//! - The momentum rate: linear `m (kp (c_g − c) + kd (ċ_g − ċ))` toward the ghost's centre of
//!   mass, angular `−k_L h_ang` (damping of the centroidal angular momentum).
//! - `B_c` holds the basis vectors `β = normalize(n ± μ t)` of the friction pyramid at corner
//!   c (n the sole normal, t its x and y axes), J_c the corner's linear `LocalWorldAligned`
//!   Jacobian, so contact forces stay inside the friction cone for any `ρ ≥ 0`.
//! - `q̈` bounds keep joints inside their position limits (braking within a horizon) and
//!   velocity limits (within one tick), and under an acceleration limit.
//!
//! The model is the plant's: [`WbcSettings::armature`] is added to M ([`Model::with_armature`])
//! and the torque adds the plant's viscous joint damping `d q̇`, so that the commanded torque
//! produces the planned acceleration on [`crate::sim::RapierPlant`].
//!
//! A failed solve (infeasible, iteration limit, bad data) is reported in
//! [`WbcOutput::status`] and answered by a safe hold: the last solved torques for up to
//! [`WbcSettings::hold_last_ticks`] consecutive failures, then (or when nothing was solved yet)
//! the gravity-compensating joint hold of [`JointHold`] toward the initial posture; torques are
//! always saturated at the effort limits. It never panics on a failed solve.
//!
//! The tick allocates nothing itself (all buffers live in [`WholeBodyController`]); Clarabel
//! allocates its own workspace in every solve (see [`super::qp::ClarabelQp`]). Vectors of the
//! wrong length panic, as in [`crate::robot`] (a programming error, not user input).

mod relaxed;
mod settings;

pub use relaxed::{MAX_FIXED_ACCELERATIONS, RelaxedWbcQp};
pub use settings::{WbcError, WbcSettings};

use std::time::Instant;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Rotation3, UnitQuaternion, Vector3, Vector6};

use super::hold::{JointHold, JointHoldGains};
use super::ik::{
    CHEST, FrameTarget, IkTargets, LEFT_PALM, LEFT_SOLE, RIGHT_PALM, RIGHT_SOLE, SOLE_CORNERS,
};
use super::qp::{ClarabelQp, QpProblem, QpSolution, QpSolver, QpStatus};
use crate::pose::so3_log;
use crate::robot::ReferenceFrame::LocalWorldAligned;
use crate::robot::{
    Data, Force, FrameIndex, Model, ReferenceFrame, ccrba_with_drift, center_of_mass_with_velocity,
    crba, frame_acceleration_drift, frame_jacobian, nonlinear_effects, rnea,
};

/// Contact points (sole corners) and basis vectors per point.
const CONTACT_POINTS: usize = 8;
const BASIS_PER_POINT: usize = 4;
const N_RHO: usize = CONTACT_POINTS * BASIS_PER_POINT;
/// Floating-base dynamics rows + both soles' rows.
const N_EQ: usize = 6 + 12;
/// The equality rows that see ρ: the floating-base dynamics.
const N_BASE_ROWS: usize = 6;

/// What the whole-body controller tracks at one tick.
#[derive(Debug, Clone, Copy)]
pub struct WbcReferences<'a> {
    /// The ghost robot's configuration (nq) and velocity (nv), from the IK.
    pub ghost_q: &'a DVector<f64>,
    pub ghost_v: &'a DVector<f64>,
    /// The task targets the IK was given (palms, chest; forearms are left to the posture).
    pub targets: &'a IkTargets,
}

/// How the torques of a tick were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WbcCommand {
    /// Inverse dynamics of this tick's QP solution.
    Solved,
    /// The QP failed; the torques of the last solved tick are held.
    HoldLast,
    /// The QP failed and none had been solved yet, or it has failed for longer than
    /// [`WbcSettings::hold_last_ticks`]: the gravity-compensating joint hold toward the
    /// initial posture.
    JointHold,
}

/// The result of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct WbcOutput {
    /// Joint torques to command (n_joints), within the effort limits.
    pub tau: DVector<f64>,
    /// Planned accelerations (nv; zero when holding).
    pub qdd: DVector<f64>,
    /// Planned contact force of each sole corner (world, N; zero when holding), in
    /// [`SOLE_CORNERS`] order.
    pub contact_forces: [Vector3<f64>; CONTACT_POINTS],
    /// Largest `|τ_j| / τ_max,j` of the torques before the final saturation (≤ 1 up to the
    /// solver tolerance when solved: the torque rows hold).
    pub effort_ratio: f64,
    /// Status of the QP.
    pub status: QpStatus,
    /// Whether the solution came from the full QP (always, unless
    /// [`WbcSettings::lazy_constraints`] found the set-aside rows inactive).
    pub full_qp_solved: bool,
    pub command: WbcCommand,
    /// Interior-point iterations of the solve.
    pub iterations: u32,
}

/// Wall time of the phases of one tick, s: for profiles, kept beside the output (which is
/// deterministic) rather than in it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WbcTickTimes {
    /// Building the QP: kinematics, dynamics, tasks and contacts.
    pub assembly_s: f64,
    /// The QP without the torque rows and the check of its solution (0 without
    /// [`WbcSettings::lazy_constraints`]).
    pub relaxed_s: f64,
    /// The full QP (0 when the relaxed solution held).
    pub full_s: f64,
    /// Torques from the solution by inverse dynamics, or the hold.
    pub torques_s: f64,
}

impl WbcTickTimes {
    /// The whole tick.
    pub fn total_s(&self) -> f64 {
        self.assembly_s + self.relaxed_s + self.full_s + self.torques_s
    }
}

impl std::ops::AddAssign for WbcTickTimes {
    fn add_assign(&mut self, other: WbcTickTimes) {
        self.assembly_s += other.assembly_s;
        self.relaxed_s += other.relaxed_s;
        self.full_s += other.full_s;
        self.torques_s += other.torques_s;
    }
}

struct Frames {
    left_palm: FrameIndex,
    right_palm: FrameIndex,
    chest: FrameIndex,
    soles: [FrameIndex; 2],
    corners: [FrameIndex; CONTACT_POINTS],
}

/// An external wrench the controller knows about (a feed-forward in the dynamics rows).
#[derive(Debug, Clone, Copy)]
struct KnownWrench {
    frame: FrameIndex,
    /// World axes, moment about the frame origin.
    wrench: Force,
}

/// The whole-body momentum QP with its workspace. Generic over the [`QpSolver`] of the full QP;
/// the relaxed QP of [`WbcSettings::lazy_constraints`] has its own, [`RelaxedWbcQp`].
pub struct WholeBodyController<S: QpSolver = ClarabelQp> {
    settings: WbcSettings,
    /// The model with the plant's armature.
    model: Model,
    solver: S,
    frames: Frames,
    data: Data,
    problem: QpProblem,
    /// The solver of the same QP without the torque rows and joint acceleration bounds (see
    /// [`WbcSettings::lazy_constraints`]).
    relaxed: RelaxedWbcQp,
    /// The q̈ bounds the last full-QP solve ended on (index, lower?), if at most
    /// [`MAX_FIXED_ACCELERATIONS`]: the next ticks' relaxed QP holds them first.
    held_bounds: Vec<(usize, bool)>,
    solution: QpSolution,
    jacobian: Matrix6xX<f64>,
    /// Column i: generalized force of a unit ρ_i, `J_cᵀ β_i` (nv × 32).
    contact_map: DMatrix<f64>,
    /// Basis vectors (world) of each ρ.
    basis: [Vector3<f64>; N_RHO],
    /// Generalized force of the known external wrench, nv.
    external: DVector<f64>,
    known_wrench: Option<KnownWrench>,
    /// Inverse-dynamics scratch.
    qdd: DVector<f64>,
    /// Scratch: an objective row (nv), the torque rows' `C x` (n_joints).
    objective_row: Vec<f64>,
    torque_rows: Vec<f64>,
    output: WbcOutput,
    times: WbcTickTimes,
    has_solved: bool,
    hold: JointHold,
    failures: u64,
    consecutive_failures: u32,
}

fn frame(model: &Model, name: &'static str) -> Result<FrameIndex, WbcError> {
    model.frame_index(name).ok_or(WbcError::MissingFrame(name))
}

impl WholeBodyController<ClarabelQp> {
    /// A controller with Clarabel at its default settings; `q0` is the posture of the safe
    /// joint hold.
    pub fn new(model: &Model, settings: WbcSettings, q0: &DVector<f64>) -> Result<Self, WbcError> {
        WholeBodyController::with_solver(model, settings, ClarabelQp::default(), q0)
    }
}

/// Position error of the hold PD at which it reaches a joint's effort limit, rad, and its
/// damping ratio: the rule of the plant's stand test (`tests/world/sim_stand.rs`).
const HOLD_SATURATION_ERROR: f64 = 0.1;
const HOLD_DAMPING_RATIO: f64 = 1.0;

impl<S: QpSolver> WholeBodyController<S> {
    /// A controller solving with `solver` for `model` (its armature is replaced by
    /// [`WbcSettings::armature`]); `q0` is the posture of the safe joint hold.
    pub fn with_solver(
        model: &Model,
        settings: WbcSettings,
        solver: S,
        q0: &DVector<f64>,
    ) -> Result<Self, WbcError> {
        settings.validate()?;
        let model = model
            .clone()
            .with_armature(&vec![settings.armature; model.n_joints()])?;
        let mut corners = [0; CONTACT_POINTS];
        for (slot, name) in corners.iter_mut().zip(SOLE_CORNERS) {
            *slot = frame(&model, name)?;
        }
        let frames = Frames {
            left_palm: frame(&model, LEFT_PALM)?,
            right_palm: frame(&model, RIGHT_PALM)?,
            chest: frame(&model, CHEST)?,
            soles: [frame(&model, LEFT_SOLE)?, frame(&model, RIGHT_SOLE)?],
            corners,
        };
        // The hold's gains see the armature through `from_effort_limits`, so it gets the
        // model without it.
        let plain = model.clone().with_armature(&vec![0.0; model.n_joints()])?;
        let gains = JointHoldGains::from_effort_limits(
            &plain,
            q0,
            settings.armature,
            HOLD_SATURATION_ERROR,
            HOLD_DAMPING_RATIO,
        )?;
        let hold = JointHold::new(&plain, q0.clone(), gains, [LEFT_SOLE, RIGHT_SOLE])?;
        let nv = model.nv();
        let n = model.n_joints();
        Ok(WholeBodyController {
            frames,
            data: Data::new(&model),
            problem: QpProblem::new(nv + N_RHO, N_EQ, n),
            relaxed: RelaxedWbcQp::new(nv, N_RHO, N_EQ, N_BASE_ROWS),
            held_bounds: Vec::with_capacity(MAX_FIXED_ACCELERATIONS),
            solution: QpSolution::new(nv + N_RHO),
            jacobian: Matrix6xX::zeros(nv),
            contact_map: DMatrix::zeros(nv, N_RHO),
            basis: [Vector3::zeros(); N_RHO],
            external: DVector::zeros(nv),
            known_wrench: None,
            qdd: DVector::zeros(nv),
            objective_row: vec![0.0; nv],
            torque_rows: vec![0.0; n],
            output: WbcOutput {
                tau: DVector::zeros(n),
                qdd: DVector::zeros(nv),
                contact_forces: [Vector3::zeros(); CONTACT_POINTS],
                status: QpStatus::Unsolved,
                effort_ratio: 0.0,
                full_qp_solved: false,
                command: WbcCommand::JointHold,
                iterations: 0,
            },
            times: WbcTickTimes::default(),
            has_solved: false,
            hold,
            failures: 0,
            consecutive_failures: 0,
            settings,
            model,
            solver,
        })
    }

    pub fn settings(&self) -> &WbcSettings {
        &self.settings
    }

    /// The QP solver (to change its settings between ticks, or to inspect it).
    pub fn solver_mut(&mut self) -> &mut S {
        &mut self.solver
    }

    /// The controller's model (the plant's armature included).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The full QP of the last tick (for cross-checking other solvers and for benchmarks). With
    /// [`WbcSettings::lazy_constraints`] the solver first sees it without the torque rows and
    /// the joint acceleration bounds.
    pub fn problem(&self) -> &QpProblem {
        &self.problem
    }

    /// The last tick's output.
    pub fn output(&self) -> &WbcOutput {
        &self.output
    }

    /// Where the last tick's wall time went.
    pub fn tick_times(&self) -> WbcTickTimes {
        self.times
    }

    /// Ticks whose QP failed since construction.
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// Ticks whose QP failed since the last solved one (0 when the last tick solved).
    pub fn consecutive_failures(&self) -> u32 {
        self.consecutive_failures
    }
    /// Tells the controller about an external wrench on a frame (world axes, moment about the
    /// frame origin), compensated as a feed-forward in the dynamics; `None` forgets it. An
    /// unknown push is left to the feedback.
    pub fn set_known_external_wrench(&mut self, wrench: Option<(FrameIndex, Force)>) {
        self.known_wrench = wrench.map(|(frame, wrench)| KnownWrench { frame, wrench });
    }

    /// One tick from the measured state `(q, v)` toward `references`; the result is also kept
    /// in [`WholeBodyController::output`].
    pub fn compute_torques(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        references: &WbcReferences,
    ) -> &WbcOutput {
        let started = Instant::now();
        self.assemble(q, v, references);
        let assembled = Instant::now();
        let mut status = QpStatus::Unsolved;
        let mut solved_relaxed = false;
        if self.settings.lazy_constraints {
            // The QP without its torque rows and q̈ bounds; the ρ bounds stay (they are active
            // at unloaded corners).
            if self.settings.hold_active_bounds && !self.held_bounds.is_empty() {
                // A joint resting on a limit keeps its q̈ bound active tick after tick: with it
                // held, the relaxed QP is the full QP's minimizer when the bounds still pull
                // and the rest holds (its KKT conditions), without the fallback.
                status = self.relaxed.solve_relaxation_fixing(
                    &self.problem,
                    &self.held_bounds,
                    &mut self.solution,
                );
                solved_relaxed = status.has_solution()
                    && self.relaxed.fixed_bounds_hold()
                    && satisfies_constraints(
                        &self.problem,
                        &self.solution.x,
                        &mut self.torque_rows,
                    );
            }
            if !solved_relaxed {
                status = self
                    .relaxed
                    .solve_relaxation(&self.problem, &mut self.solution);
                solved_relaxed = status.has_solution()
                    && satisfies_constraints(
                        &self.problem,
                        &self.solution.x,
                        &mut self.torque_rows,
                    );
                if solved_relaxed {
                    self.held_bounds.clear();
                }
            }
        }
        let relaxed = Instant::now();
        if !solved_relaxed {
            status = self.solver.solve(&self.problem, &mut self.solution);
            if self.settings.hold_active_bounds {
                self.remember_held_bounds(status);
            }
        }
        let solved = Instant::now();
        self.output.full_qp_solved = !solved_relaxed;
        self.output.status = status;
        self.output.iterations = self.solution.iterations;
        let n = self.model.n_joints();
        let nv = self.model.nv();
        if status.has_solution() && self.solution.x.iter().all(|x| x.is_finite()) {
            // Torques by inverse dynamics of the solution: τ = RNEA(q, v, q̈) − Σ J_cᵀ f − τ_ext
            // (+ the plant's damping, which it subtracts again).
            self.qdd.copy_from(&self.solution.x.rows(0, nv));
            rnea(&self.model, &mut self.data, q, v, &self.qdd);
            for j in 0..n {
                let mut tau = self.data.tau[6 + j] - self.external[6 + j]
                    + self.settings.joint_damping * v[6 + j];
                for r in 0..N_RHO {
                    tau -= self.contact_map[(6 + j, r)] * self.solution.x[nv + r].max(0.0);
                }
                self.output.tau[j] = tau;
            }
            self.output.qdd.copy_from(&self.qdd);
            for (c, force) in self.output.contact_forces.iter_mut().enumerate() {
                *force = Vector3::zeros();
                for i in 0..BASIS_PER_POINT {
                    let r = BASIS_PER_POINT * c + i;
                    *force += self.basis[r] * self.solution.x[nv + r].max(0.0);
                }
            }
            self.output.command = WbcCommand::Solved;
            self.has_solved = true;
            self.consecutive_failures = 0;
        } else {
            self.failures += 1;
            self.consecutive_failures = self.consecutive_failures.saturating_add(1);
            self.output.qdd.fill(0.0);
            self.output.contact_forces = [Vector3::zeros(); CONTACT_POINTS];
            if self.has_solved && self.consecutive_failures <= self.settings.hold_last_ticks {
                // `output.tau` still holds the last solved torques.
                self.output.command = WbcCommand::HoldLast;
            } else {
                let tau = self.hold.torques(&self.model, q, v);
                self.output.tau.copy_from(tau);
                self.output.command = WbcCommand::JointHold;
            }
        }
        self.output.effort_ratio = 0.0;
        for (tau, joint) in self.output.tau.iter_mut().zip(self.model.joints()) {
            let limit = joint.effort_limit;
            self.output.effort_ratio = self.output.effort_ratio.max(tau.abs() / limit);
            *tau = if tau.is_finite() {
                tau.clamp(-limit, limit)
            } else {
                0.0
            };
        }
        self.times = WbcTickTimes {
            assembly_s: (assembled - started).as_secs_f64(),
            relaxed_s: (relaxed - assembled).as_secs_f64(),
            full_s: (solved - relaxed).as_secs_f64(),
            torques_s: solved.elapsed().as_secs_f64(),
        };
        &self.output
    }

    /// The q̈ bounds the full QP's solution sits on (relative 1e-9), kept when there are at
    /// most [`MAX_FIXED_ACCELERATIONS`].
    fn remember_held_bounds(&mut self, status: QpStatus) {
        self.held_bounds.clear();
        if !status.has_solution() {
            return;
        }
        let (x, problem) = (&self.solution.x, &self.problem);
        let on = |value: f64, bound: f64| {
            bound.is_finite() && (value - bound).abs() <= 1e-9 * (1.0 + bound.abs())
        };
        for i in 6..self.model.nv() {
            let held = if on(x[i], problem.x_lower[i]) {
                Some(true)
            } else if on(x[i], problem.x_upper[i]) {
                Some(false)
            } else {
                None
            };
            if let Some(lower) = held {
                if self.held_bounds.len() == MAX_FIXED_ACCELERATIONS {
                    self.held_bounds.clear();
                    return;
                }
                self.held_bounds.push((i, lower));
            }
        }
    }

    fn assemble(&mut self, q: &DVector<f64>, v: &DVector<f64>, references: &WbcReferences) {
        let model = &self.model;
        let s = &self.settings;
        let nv = model.nv();
        let data = &mut self.data;
        let problem = &mut self.problem;
        let objective_row = &mut self.objective_row;
        problem.clear();

        // The ghost's centre of mass and its velocity.
        center_of_mass_with_velocity(model, data, references.ghost_q, references.ghost_v);
        let (ghost_com, ghost_vcom) = (data.com, data.vcom);
        // h(q, v), then A_G, Ȧ_G v and the body drifts (which frame_acceleration_drift reads),
        // then M and the joint Jacobians (each call runs its own forward kinematics; crba
        // leaves data.v and data.a alone).
        nonlinear_effects(model, data, q, v);
        ccrba_with_drift(model, data, q, v);
        let (com, vcom, mass) = (data.com, data.vcom, data.mass);
        let (ag, dag_v, hg) = (&data.ag, data.dag_v, data.hg);

        // Momentum rate: ½ w ‖(A_G q̈ + Ȧ_G v − ḣ_des)/m‖², per row.
        let com_acc = (ghost_com - com) * s.com_kp + (ghost_vcom - vcom) * s.com_kd;
        for r in 0..6 {
            let (weight, target) = if r < 3 {
                (s.linear_momentum_weight, com_acc[r])
            } else {
                let h_ang = hg[r] / mass;
                (s.angular_momentum_weight, -s.angular_momentum_gain * h_ang)
            };
            if weight == 0.0 {
                continue;
            }
            add_row_objective(
                problem,
                nv,
                |c| ag[(r, c)] / mass,
                weight,
                target - dag_v[r] / mass,
                objective_row,
            );
        }

        crba(model, data, q);

        // Palm and chest tasks: ½ w ‖J q̈ + J̇ v − a_des‖² in LocalWorldAligned.
        let palm = |frame, target| {
            (
                frame,
                target,
                Vector3::repeat(s.hand_linear_weight),
                Vector3::repeat(s.hand_angular_weight),
                s.hand_kp,
                s.hand_kd,
            )
        };
        let tasks: [Task; 3] = [
            palm(self.frames.left_palm, references.targets.left_palm),
            palm(self.frames.right_palm, references.targets.right_palm),
            (
                self.frames.chest,
                references.targets.chest,
                Vector3::zeros(),
                s.chest_angular_weights,
                s.chest_kp,
                s.chest_kd,
            ),
        ];
        for (frame, target, linear_weights, angular_weights, kp, kd) in tasks {
            let Some(target) = target else { continue };
            frame_jacobian(model, data, frame, LocalWorldAligned, &mut self.jacobian);
            let drift = frame_acceleration_drift(model, data, frame);
            let placement = data.o_m_f[frame];
            let twist = &self.jacobian * v;
            let jacobian = &self.jacobian;
            if let Some(position) = target.position {
                for r in 0..3 {
                    if linear_weights[r] == 0.0 {
                        continue;
                    }
                    let a = kp * (position[r] - placement.translation[r])
                        + kd * (target.linear_velocity[r] - twist[r]);
                    add_row_objective(
                        problem,
                        nv,
                        |c| jacobian[(r, c)],
                        linear_weights[r],
                        a - drift[r],
                        objective_row,
                    );
                }
            }
            if let Some(orientation) = target.orientation {
                let error = orientation_error(&orientation, &placement.rotation);
                for r in 0..3 {
                    if angular_weights[r] == 0.0 {
                        continue;
                    }
                    let a = kp * error[r] + kd * (target.angular_velocity[r] - twist[3 + r]);
                    add_row_objective(
                        problem,
                        nv,
                        |c| jacobian[(3 + r, c)],
                        angular_weights[r],
                        a - drift[3 + r],
                        objective_row,
                    );
                }
            }
        }

        // Joint posture toward the ghost, regularization.
        for j in 0..model.n_joints() {
            let i = 6 + j;
            let target = s.posture_kp * (references.ghost_q[7 + j] - q[7 + j])
                + s.posture_kd * (references.ghost_v[i] - v[i]);
            problem.p[(i, i)] += s.posture_weight;
            problem.q[i] -= s.posture_weight * target;
        }
        for i in 0..nv {
            problem.p[(i, i)] += s.acceleration_weight;
        }
        for r in 0..N_RHO {
            problem.p[(nv + r, nv + r)] += s.rho_weight;
            problem.x_lower[nv + r] = s.rho_min;
        }

        // Feet held: J_sole q̈ = −J̇_sole v − k J_sole v (rows 6..18).
        for side in 0..2 {
            let frame = self.frames.soles[side];
            frame_jacobian(model, data, frame, LocalWorldAligned, &mut self.jacobian);
            let drift = frame_acceleration_drift(model, data, frame);
            let twist = &self.jacobian * v;
            let rows = 6 + 6 * side;
            problem
                .a_eq
                .view_mut((rows, 0), (6, nv))
                .copy_from(&self.jacobian);
            for r in 0..6 {
                problem.b_eq[rows + r] = -drift[r] - s.foot_damping * twist[r];
            }
        }

        // Contact map J_cᵀ β for every basis vector of every corner.
        let mu = s.friction_coefficient;
        for (c, &corner) in self.frames.corners.iter().enumerate() {
            frame_jacobian(
                model,
                data,
                corner,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jacobian,
            );
            let axes = data.o_m_f[corner].rotation;
            let (normal, t1, t2) = (
                axes.column(2).into_owned(),
                axes.column(0).into_owned(),
                axes.column(1).into_owned(),
            );
            let tangents = [t1, -t1, t2, -t2];
            for (i, tangent) in tangents.iter().enumerate() {
                let r = BASIS_PER_POINT * c + i;
                let beta = (normal + tangent * mu).normalize();
                self.basis[r] = beta;
                let linear = self.jacobian.fixed_rows::<3>(0);
                let mut column = self.contact_map.column_mut(r);
                column.gemv_tr(1.0, &linear, &beta, 0.0);
            }
        }

        // Known external wrench: τ_ext = J_fᵀ w.
        self.external.fill(0.0);
        if let Some(known) = self.known_wrench {
            frame_jacobian(
                model,
                data,
                known.frame,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jacobian,
            );
            let w = Vector6::new(
                known.wrench.linear.x,
                known.wrench.linear.y,
                known.wrench.linear.z,
                known.wrench.angular.x,
                known.wrench.angular.y,
                known.wrench.angular.z,
            );
            self.external.gemv_tr(1.0, &self.jacobian, &w, 0.0);
        }

        // Floating-base dynamics (rows 0..6): M_base q̈ − Σ J_c,baseᵀ B ρ = τ_ext,base − h_base.
        problem
            .a_eq
            .view_mut((0, 0), (6, nv))
            .copy_from(&data.m.view((0, 0), (6, nv)));
        for r in 0..6 {
            for k in 0..N_RHO {
                problem.a_eq[(r, nv + k)] = -self.contact_map[(r, k)];
            }
        }
        for r in 0..6 {
            problem.b_eq[r] = self.external[r] - data.nle[r];
        }

        // Torque rows: τ_j = M_j q̈ + h_j + d q̇_j − Σ J_c,jᵀ B ρ − τ_ext,j within ±τ_max.
        // Column by column (both matrices are column-major): C's column is the joint rows of
        // M's, resp. of the contact map's, negated.
        let n_joints = model.n_joints();
        let (m, map) = (data.m.as_slice(), self.contact_map.as_slice());
        for (col, c_column) in problem
            .c
            .as_mut_slice()
            .chunks_exact_mut(n_joints)
            .enumerate()
        {
            if col < nv {
                c_column.copy_from_slice(&m[col * nv + 6..(col + 1) * nv]);
            } else {
                let from = &map[(col - nv) * nv + 6..(col - nv + 1) * nv];
                for (to, value) in c_column.iter_mut().zip(from) {
                    *to = -value;
                }
            }
        }
        for (j, joint) in model.joints().iter().enumerate() {
            let i = 6 + j;
            let offset = data.nle[i] + s.joint_damping * v[i] - self.external[i];
            let limit = joint.effort_limit * s.torque_limit_fraction;
            problem.l[j] = -limit - offset;
            problem.u[j] = limit - offset;
        }

        // Acceleration bounds: acceleration limit, velocity limit within a tick, position
        // limits within the horizon.
        let horizon = s.limit_horizon;
        for (j, joint) in model.joints().iter().enumerate() {
            let i = 6 + j;
            let (position, rate) = (q[7 + j], v[i]);
            let v_max = joint.velocity_limit * s.velocity_limit_fraction;
            let brake = 2.0 / (horizon * horizon);
            let mut lower = (-s.max_joint_acceleration)
                .max((-v_max - rate) / s.dt)
                .max(brake * (joint.lower_limit - position - rate * horizon));
            let mut upper = s
                .max_joint_acceleration
                .min((v_max - rate) / s.dt)
                .min(brake * (joint.upper_limit - position - rate * horizon));
            if lower > upper {
                // Past a limit already (or moving too fast toward it): the position bound wins,
                // widened to an interval the interior-point method can work in.
                let middle = 0.5 * (lower + upper);
                lower = middle - 1.0;
                upper = middle + 1.0;
            }
            problem.x_lower[i] = lower;
            problem.x_upper[i] = upper;
        }

        // The objectives filled the upper triangle; mirror it so that P is symmetric for any
        // solver.
        problem.p.fill_lower_triangle_with_upper_triangle();
    }
}

/// Whether `l ≤ C x ≤ u` and `x_lower ≤ x ≤ x_upper` hold for every row; `cx` is scratch
/// (n_in). `C x` is formed a column at a time (contiguous in the column-major C), each row's
/// products summed in column order as a row-by-row dot product would.
fn satisfies_constraints(problem: &QpProblem, x: &DVector<f64>, cx: &mut [f64]) -> bool {
    let m = problem.c.nrows();
    let cx = &mut cx[..m];
    cx.fill(0.0);
    for (column, &x_c) in problem.c.as_slice().chunks_exact(m.max(1)).zip(x.iter()) {
        for (value, &c) in cx.iter_mut().zip(column) {
            *value += c * x_c;
        }
    }
    let rows = (0..m).all(|r| cx[r] >= problem.l[r] && cx[r] <= problem.u[r]);
    let bounds = (0..x.len()).all(|i| x[i] >= problem.x_lower[i] && x[i] <= problem.x_upper[i]);
    rows && bounds
}

/// One frame task: frame, target, linear and angular weights per world axis, kp, kd.
type Task = (
    FrameIndex,
    Option<FrameTarget>,
    Vector3<f64>,
    Vector3<f64>,
    f64,
    f64,
);

/// Adds `½ w (aᵀ x − b)²` over the first `nv` variables, with `a_c = row(c)`; `a` is scratch
/// (nv). The row is read once into `a`, and P's upper triangle is updated a column at a time,
/// on contiguous memory: each entry still receives `(w a_c) a_d`, so the sums are the ones of
/// an entry-by-entry update (a zero term is skipped or adds a zero, which leaves an entry
/// that started at +0 unchanged).
fn add_row_objective(
    problem: &mut QpProblem,
    nv: usize,
    row: impl Fn(usize) -> f64,
    weight: f64,
    target: f64,
    a: &mut [f64],
) {
    let a = &mut a[..nv];
    for (c, a_c) in a.iter_mut().enumerate() {
        *a_c = row(c);
    }
    for (q_c, &a_c) in problem.q.iter_mut().zip(a.iter()) {
        if a_c != 0.0 {
            *q_c -= weight * a_c * target;
        }
    }
    let n = problem.p.nrows();
    let p = problem.p.as_mut_slice();
    for (d, &a_d) in a.iter().enumerate() {
        if a_d == 0.0 {
            continue;
        }
        let column = &mut p[d * n..d * n + d + 1];
        for (entry, &a_c) in column.iter_mut().zip(a.iter()) {
            *entry += weight * a_c * a_d;
        }
    }
}

/// World rotation vector taking `current` to `target`: `log(R_target R_currentᵀ)`.
fn orientation_error(target: &UnitQuaternion<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    let current = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*current));
    so3_log(&(target * current.inverse()))
}
