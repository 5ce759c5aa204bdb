//! The IK QP ("kinematics streaming", DESIGN §6.2; paper §II-G): at every tick, the joint and
//! base velocity `q̇` (nv) that best moves the robot toward its task-space targets while the
//! feet stay put, the centre of mass stays over the shrunk support polygon and the joints
//! respect their position and velocity limits. Its output `(q ⊕ q̇ dt, q̇)` is the ghost robot
//! the whole-body controller tracks.
//!
//! ```text
//! minimize   Σ_tasks ½ w ‖J_task q̇ − ν_task‖² + ½ w_post ‖q̇_j − k_post (q_priv − q_j)‖²
//!            + ½ ε ‖q̇‖² + ½ w_T q̇ᵀ M(q) q̇
//! subject to J_sole q̇ = k_foot e_sole                       (each foot, 6 rows)
//!            n_kᵀ (c + J_com,xy q̇ dt) ≤ d_k − margin         (each support-polygon edge)
//!            max(−q̇_max, (q_min − q)/dt) ≤ q̇_j ≤ min(q̇_max, (q_max − q)/dt)
//! ```
//!
//! Task velocities are `ν = ν_ff + k_task e`, with `e` the world-frame pose error (position
//! difference; rotation vector `log(R_target Rᵀ)`) and the Jacobians `LocalWorldAligned`, so
//! both sides are the frame's twist at its origin in world axes.
//!
//! After the step, a minimum-norm Newton step on the base and legs puts the soles back on their
//! holds, removing the second-order drift of the linearized foot rows.
//!
//! A failed solve (infeasible constraints, iteration limit, bad data) is reported through
//! [`IkOutput::status`] and the output holds: previous q, zero q̇.
//!
//! The tick allocates nothing itself (all buffers live in [`IkSolver`]); Clarabel allocates
//! its own workspace in every solve (see [`super::qp::ClarabelQp`]). A q of the wrong length
//! panics, as in [`crate::robot`] (a programming error, not user input).

use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Matrix6xX, Rotation3, SMatrix, SVector, UnitQuaternion,
    Vector2, Vector3,
};

use super::qp::{ClarabelQp, QpProblem, QpSolution, QpSolver, QpStatus};
use crate::pose::so3_log;
use crate::robot::ReferenceFrame::LocalWorldAligned;
use crate::robot::{
    Data, FrameIndex, Model, Se3, compute_joint_jacobians, crba, difference, frame_jacobian,
    integrate, jacobian_center_of_mass, update_frame_placement,
};
use crate::sim::Side;

/// Frames the IK reads (names in `robots/nadia/nadia.urdf`).
pub const LEFT_PALM: &str = "LEFT_PALM";
pub const RIGHT_PALM: &str = "RIGHT_PALM";
pub const LEFT_FOREARM: &str = "LEFT_FOREARM";
pub const RIGHT_FOREARM: &str = "RIGHT_FOREARM";
pub const CHEST: &str = "CHEST";
pub const LEFT_SOLE: &str = "LEFT_SOLE";
pub const RIGHT_SOLE: &str = "RIGHT_SOLE";
/// Contact corners of each sole; their convex hull is the support polygon.
pub const SOLE_CORNERS: [&str; 8] = [
    "LEFT_SOLE_FRONT_LEFT",
    "LEFT_SOLE_FRONT_RIGHT",
    "LEFT_SOLE_BACK_LEFT",
    "LEFT_SOLE_BACK_RIGHT",
    "RIGHT_SOLE_FRONT_LEFT",
    "RIGHT_SOLE_FRONT_RIGHT",
    "RIGHT_SOLE_BACK_LEFT",
    "RIGHT_SOLE_BACK_RIGHT",
];

/// Settings of the IK QP. Defaults follow IHMC's kinematics streaming where DESIGN §6.2 gives a
/// value; the others are this project's choices, with the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSettings {
    /// Tick, s. Default 0.005 (200 Hz, IHMC's streaming rate).
    pub dt: f64,
    /// Weight of the palms' linear velocity tasks. Default 20 (IHMC).
    pub hand_linear_weight: f64,
    /// Weight of the palms' angular velocity tasks. Default 1 (IHMC).
    pub hand_angular_weight: f64,
    /// Weight of the forearm orientation tasks. Default 1, the angular reference weight.
    pub forearm_angular_weight: f64,
    /// Weight of the chest orientation task. Default 1, the angular reference weight.
    pub chest_angular_weight: f64,
    /// Error feedback gain of the task velocities, 1/s. Default 50: a 20 ms time constant
    /// (four ticks), so the ghost follows a streamed target closely without turning one noisy
    /// target sample into a velocity spike.
    pub task_gain: f64,
    /// Weight of the privileged posture. Default 0.05: three orders below the hand weights,
    /// so it only chooses among the motions the tasks leave free (it resolves the redundancy
    /// of 37 DoFs against at most 21 task rows) and barely biases the tasks themselves.
    pub posture_weight: f64,
    /// Gain pulling the joints toward the privileged posture, 1/s. Default 2 (a 0.5 s time
    /// constant: slower than the tasks, which it must not fight). The kinetic-energy term
    /// weighs the same joint rates, so the effective pull is slower still: an elbow covers
    /// 30 % of a 0.5 rad offset in 1 s (`tests/control/control_ik.rs`).
    pub posture_gain: f64,
    /// Weight of `‖q̇‖²`, which makes the Hessian positive definite. Default 1e-4.
    pub regularization: f64,
    /// Weight of the kinetic energy `½ q̇ᵀ M(q) q̇`. Default 10. Among the motions that meet
    /// the tasks it prefers the light distal links to the 99 kg body: with identity
    /// regularization alone, the floating base and the spine (held by no task) are as cheap
    /// as an elbow, and the ghost leans its whole body 0.4 rad back into a reach, pushing the
    /// CoM onto the polygon's edge. Measured on the reach of `tests/control/control_ik.rs`: chest
    /// tilt 0.45 rad at 0, 0.38 at 0.1, 0.22 at 1, 0.05 at 10, with palm errors ≤ 0.6 mm.
    pub kinetic_energy_weight: f64,
    /// Margin by which the support polygon is shrunk for the CoM, m. Default 0.045 (IHMC:
    /// 0.04–0.05 m).
    pub support_margin: f64,
    /// Gain correcting the feet back to their held placements, 1/s. Default 200 = 1/dt: the
    /// second-order drift of one integration step is undone at the next.
    pub foot_gain: f64,
    /// Fraction of each joint's URDF velocity limit the IK may use. Default 1.
    pub velocity_limit_fraction: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        IkSettings {
            dt: 0.005,
            hand_linear_weight: 20.0,
            hand_angular_weight: 1.0,
            forearm_angular_weight: 1.0,
            chest_angular_weight: 1.0,
            task_gain: 50.0,
            posture_weight: 0.05,
            posture_gain: 2.0,
            regularization: 1e-4,
            kinetic_energy_weight: 10.0,
            support_margin: 0.045,
            foot_gain: 200.0,
            velocity_limit_fraction: 1.0,
        }
    }
}

/// Why an [`IkSolver`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("the model has no frame `{0}`, which the IK needs")]
    MissingFrame(&'static str),
    #[error("privileged posture has {found} entries, expected one per actuated joint ({expected})")]
    PostureLength { expected: usize, found: usize },
    #[error("privileged posture of joint {joint} (model order) is not finite")]
    NonFinitePosture { joint: usize },
    #[error("IK setting `{field}` is {value}, expected {expected}")]
    InvalidSetting {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
}

/// A world-frame target for one frame. A missing part is not tracked.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameTarget {
    pub position: Option<Vector3<f64>>,
    pub orientation: Option<UnitQuaternion<f64>>,
    /// Feed-forward linear velocity of the frame origin, world axes, m/s.
    pub linear_velocity: Vector3<f64>,
    /// Feed-forward angular velocity, world axes, rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl FrameTarget {
    /// Position and orientation from a pose, no feed-forward.
    pub fn pose(pose: &Isometry3<f64>) -> FrameTarget {
        FrameTarget {
            position: Some(pose.translation.vector),
            orientation: Some(pose.rotation),
            ..FrameTarget::default()
        }
    }

    /// Orientation only, no feed-forward.
    pub fn orientation(orientation: UnitQuaternion<f64>) -> FrameTarget {
        FrameTarget {
            orientation: Some(orientation),
            ..FrameTarget::default()
        }
    }

    /// The target as a pose (an unset position is the origin, an unset orientation the
    /// identity).
    pub fn to_pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            self.position.unwrap_or_else(Vector3::zeros).into(),
            self.orientation.unwrap_or_default(),
        )
    }
}

/// The targets of one tick. Palms take pose targets; forearms and chest take orientations
/// (their `position` is ignored).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IkTargets {
    pub left_palm: Option<FrameTarget>,
    pub right_palm: Option<FrameTarget>,
    pub left_forearm: Option<FrameTarget>,
    pub right_forearm: Option<FrameTarget>,
    pub chest: Option<FrameTarget>,
}

impl IkTargets {
    /// Targets with only `side`'s palm set.
    pub fn palm(side: Side, target: FrameTarget) -> IkTargets {
        let mut targets = IkTargets::default();
        *targets.palm_mut(side) = Some(target);
        targets
    }

    /// The target slot of `side`'s palm.
    pub fn palm_mut(&mut self, side: Side) -> &mut Option<FrameTarget> {
        match side {
            Side::Left => &mut self.left_palm,
            Side::Right => &mut self.right_palm,
        }
    }

    /// The target of `side`'s palm.
    pub fn palm_of(&self, side: Side) -> Option<&FrameTarget> {
        match side {
            Side::Left => self.left_palm.as_ref(),
            Side::Right => self.right_palm.as_ref(),
        }
    }
}

/// The palm frame of a hand (`LEFT_PALM` or `RIGHT_PALM`).
pub fn palm_frame_name(side: Side) -> &'static str {
    match side {
        Side::Left => LEFT_PALM,
        Side::Right => RIGHT_PALM,
    }
}

/// The result of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOutput {
    /// Desired configuration `q ⊕ q̇ dt` (the input q when held).
    pub q: DVector<f64>,
    /// Desired velocity (zero when held).
    pub v: DVector<f64>,
    /// Status of the QP; anything but [`QpStatus::has_solution`] means the output is a hold.
    pub status: QpStatus,
    /// Interior-point iterations of the solve.
    pub iterations: u32,
}

impl IkOutput {
    /// Whether this tick's output is the safe hold rather than a solution.
    pub fn is_hold(&self) -> bool {
        !self.status.has_solution()
    }
}

struct Frames {
    left_palm: FrameIndex,
    right_palm: FrameIndex,
    left_forearm: FrameIndex,
    right_forearm: FrameIndex,
    chest: FrameIndex,
    soles: [FrameIndex; 2],
    corners: [FrameIndex; 8],
}

/// At most one edge per sole corner.
const MAX_POLYGON_EDGES: usize = 8;
const FOOT_ROWS: usize = 12;

/// The placement of `frame`, with its LOCAL_WORLD_ALIGNED Jacobian written to `jacobian`
/// (the joint Jacobians in `data` must be current).
fn placement_and_jacobian(
    model: &Model,
    data: &mut Data,
    frame: FrameIndex,
    jacobian: &mut Matrix6xX<f64>,
) -> Se3 {
    frame_jacobian(model, data, frame, LocalWorldAligned, jacobian);
    data.o_m_f[frame]
}

/// The IK QP with its workspace; one per ghost robot. Generic over the [`QpSolver`].
pub struct IkSolver<S: QpSolver = ClarabelQp> {
    settings: IkSettings,
    solver: S,
    frames: Frames,
    data: Data,
    problem: QpProblem,
    solution: QpSolution,
    jacobian: Matrix6xX<f64>,
    /// Both soles' Jacobian (12 × nv), the Newton step and a copy of q for the foot projection.
    feet_jacobian: DMatrix<f64>,
    step: DVector<f64>,
    corrected: DVector<f64>,
    /// Placements the feet are held at (world).
    foot_holds: [Se3; 2],
    /// Privileged joint positions (n_joints).
    privileged: DVector<f64>,
    output: IkOutput,
    polygon: [Vector2<f64>; MAX_POLYGON_EDGES],
    polygon_len: usize,
}

impl IkSolver<ClarabelQp> {
    /// An IK with Clarabel and its default settings, feet held where they are at `q`, the
    /// privileged posture all joints at 0.
    pub fn new(model: &Model, settings: IkSettings, q: &DVector<f64>) -> Result<Self, IkError> {
        IkSolver::with_solver(model, settings, ClarabelQp::default(), q)
    }
}

fn frame(model: &Model, name: &'static str) -> Result<FrameIndex, IkError> {
    model.frame_index(name).ok_or(IkError::MissingFrame(name))
}

fn check(field: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), IkError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(IkError::InvalidSetting {
            field,
            value,
            expected,
        })
    }
}

impl IkSettings {
    /// Every setting finite; dt and the velocity fraction positive, the rest non-negative.
    pub fn validate(&self) -> Result<(), IkError> {
        let s = self;
        check("dt", s.dt, s.dt > 0.0, "a finite value > 0")?;
        for (field, value) in [
            ("hand_linear_weight", s.hand_linear_weight),
            ("hand_angular_weight", s.hand_angular_weight),
            ("forearm_angular_weight", s.forearm_angular_weight),
            ("chest_angular_weight", s.chest_angular_weight),
            ("task_gain", s.task_gain),
            ("posture_weight", s.posture_weight),
            ("posture_gain", s.posture_gain),
            ("kinetic_energy_weight", s.kinetic_energy_weight),
            ("support_margin", s.support_margin),
            ("foot_gain", s.foot_gain),
        ] {
            check(field, value, value >= 0.0, "a finite value ≥ 0")?;
        }
        check(
            "regularization",
            s.regularization,
            s.regularization > 0.0,
            "a finite value > 0",
        )?;
        check(
            "velocity_limit_fraction",
            s.velocity_limit_fraction,
            s.velocity_limit_fraction > 0.0,
            "a finite value > 0",
        )
    }
}

fn rotation_of(se3: &Se3) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(se3.rotation))
}

/// World rotation vector taking `current` to `target`: `log(R_target R_currentᵀ)`.
fn orientation_error(target: &UnitQuaternion<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    let current = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*current));
    so3_log(&(target * current.inverse()))
}

impl<S: QpSolver> IkSolver<S> {
    /// An IK solving with `solver`, feet held where they are at `q`, privileged posture all
    /// joints at 0.
    pub fn with_solver(
        model: &Model,
        settings: IkSettings,
        solver: S,
        q: &DVector<f64>,
    ) -> Result<Self, IkError> {
        settings.validate()?;
        let mut corners = [0; 8];
        for (slot, name) in corners.iter_mut().zip(SOLE_CORNERS) {
            *slot = frame(model, name)?;
        }
        let frames = Frames {
            left_palm: frame(model, LEFT_PALM)?,
            right_palm: frame(model, RIGHT_PALM)?,
            left_forearm: frame(model, LEFT_FOREARM)?,
            right_forearm: frame(model, RIGHT_FOREARM)?,
            chest: frame(model, CHEST)?,
            soles: [frame(model, LEFT_SOLE)?, frame(model, RIGHT_SOLE)?],
            corners,
        };
        let nv = model.nv();
        let mut ik = IkSolver {
            settings,
            solver,
            frames,
            data: Data::new(model),
            problem: QpProblem::new(nv, FOOT_ROWS, MAX_POLYGON_EDGES),
            solution: QpSolution::new(nv),
            jacobian: Matrix6xX::zeros(nv),
            feet_jacobian: DMatrix::zeros(FOOT_ROWS, nv),
            step: DVector::zeros(nv),
            corrected: q.clone(),
            foot_holds: [Se3::identity(); 2],
            privileged: DVector::zeros(model.n_joints()),
            output: IkOutput {
                q: q.clone(),
                v: DVector::zeros(nv),
                status: QpStatus::Unsolved,
                iterations: 0,
            },
            polygon: [Vector2::zeros(); MAX_POLYGON_EDGES],
            polygon_len: 0,
        };
        ik.hold_feet_where_they_are(model, q);
        Ok(ik)
    }

    pub fn settings(&self) -> &IkSettings {
        &self.settings
    }

    /// The QP of the last tick, as handed to the solver (for cross-checking other solvers and
    /// for benchmarks).
    pub fn problem(&self) -> &QpProblem {
        &self.problem
    }

    /// The last tick's output.
    pub fn output(&self) -> &IkOutput {
        &self.output
    }

    /// Holds both soles at their placements at configuration `q`.
    pub fn hold_feet_where_they_are(&mut self, model: &Model, q: &DVector<f64>) {
        crate::robot::forward_kinematics(model, &mut self.data, q);
        for side in 0..2 {
            self.foot_holds[side] =
                update_frame_placement(model, &mut self.data, self.frames.soles[side]);
        }
    }

    /// Holds the soles at the given world placements (left, right).
    pub fn hold_feet_at(&mut self, left: &Isometry3<f64>, right: &Isometry3<f64>) {
        self.foot_holds = [Se3::from_isometry(left), Se3::from_isometry(right)];
    }

    /// Sets the privileged joint positions (one per actuated joint, in model order); on an
    /// error nothing changes.
    pub fn set_privileged_posture(&mut self, joint_positions: &[f64]) -> Result<(), IkError> {
        if joint_positions.len() != self.privileged.len() {
            return Err(IkError::PostureLength {
                expected: self.privileged.len(),
                found: joint_positions.len(),
            });
        }
        if let Some(joint) = joint_positions.iter().position(|x| !x.is_finite()) {
            return Err(IkError::NonFinitePosture { joint });
        }
        self.privileged.copy_from_slice(joint_positions);
        Ok(())
    }

    /// The support polygon (convex hull of the sole corners, counter-clockwise) of the last
    /// tick, before shrinking.
    pub fn support_polygon(&self) -> &[Vector2<f64>] {
        &self.polygon[..self.polygon_len]
    }

    /// One tick from configuration `q` (nq) toward `targets`; the result is also kept in
    /// [`IkSolver::output`].
    pub fn solve_tick(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        targets: &IkTargets,
    ) -> &IkOutput {
        self.assemble(model, q, targets);
        let status = self.solver.solve(&self.problem, &mut self.solution);
        self.output.status = status;
        self.output.iterations = self.solution.iterations;
        if status.has_solution() {
            // The interior-point solution can overshoot a bound by the solver tolerance;
            // clamping onto the box makes the limits hold exactly.
            let x = &self.solution.x;
            for i in 0..x.len() {
                self.output.v[i] = x[i].clamp(self.problem.x_lower[i], self.problem.x_upper[i]);
            }
            integrate(
                model,
                q,
                &self.output.v,
                self.settings.dt,
                &mut self.output.q,
            );
            self.project_feet_onto_holds(model, q);
        } else {
            self.output.q.copy_from(q);
            self.output.v.fill(0.0);
        }
        &self.output
    }

    /// The pose error `[linear; angular]` of sole `side` from its hold, with its
    /// LOCAL_WORLD_ALIGNED Jacobian left in `self.jacobian` (joint Jacobians must be current).
    fn sole_error(&mut self, model: &Model, side: usize) -> SVector<f64, 6> {
        let frame = self.frames.soles[side];
        let placement = placement_and_jacobian(model, &mut self.data, frame, &mut self.jacobian);
        let hold = &self.foot_holds[side];
        let linear = hold.translation - placement.translation;
        let angular = orientation_error(&rotation_of(hold), &placement.rotation);
        SVector::<f64, 6>::new(
            linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
        )
    }

    /// Minimum-norm Newton step that puts both soles back on their holds after the step.
    ///
    /// The foot rows of the QP are exact only to first order: integrating `q ⊕ q̇ dt` leaves
    /// a second-order drift of the soles (≈ 1e-6 m per tick at 0.3 rad/s of pelvis rotation).
    /// `δ = Jᵀ (J Jᵀ + λ I)⁻¹ e` with `J` the two soles' 12 × nv Jacobian at the new
    /// configuration and `e` their errors cancels it to second order again. Only the base and
    /// leg columns of `J` are non-zero, so the arms are untouched (and joints on a limit are
    /// left out); λ = 1e-12 keeps the step
    /// bounded with straight (singular) knees, where a relative vertical drift of the feet is
    /// left to the next tick's foot rows. `q̇` is recomputed from the corrected configuration.
    fn project_feet_onto_holds(&mut self, model: &Model, q: &DVector<f64>) {
        let dt = self.settings.dt;
        compute_joint_jacobians(model, &mut self.data, &self.output.q);
        let mut error = SVector::<f64, 12>::zeros();
        for side in 0..2 {
            let sole = self.sole_error(model, side);
            error.fixed_rows_mut::<6>(6 * side).copy_from(&sole);
            self.feet_jacobian
                .rows_mut(6 * side, 6)
                .copy_from(&self.jacobian);
        }
        // A joint on a position limit cannot take part in the step; the others (and the base)
        // absorb its share.
        for (j, joint) in model.joints().iter().enumerate() {
            let position = self.output.q[7 + j];
            if position <= joint.lower_limit + 1e-9 || position >= joint.upper_limit - 1e-9 {
                self.feet_jacobian.column_mut(6 + j).fill(0.0);
            }
        }
        let mut gram = SMatrix::<f64, 12, 12>::identity() * 1e-12;
        for r in 0..12 {
            for c in 0..12 {
                gram[(r, c)] += self.feet_jacobian.row(r).dot(&self.feet_jacobian.row(c));
            }
        }
        let Some(cholesky) = gram.cholesky() else {
            return;
        };
        let y = cholesky.solve(&error);
        if !y.iter().all(|x| x.is_finite()) {
            return;
        }
        self.step.gemv_tr(1.0, &self.feet_jacobian, &y, 0.0);
        self.corrected.copy_from(&self.output.q);
        integrate(model, &self.corrected, &self.step, 1.0, &mut self.output.q);
        for (j, joint) in model.joints().iter().enumerate() {
            self.output.q[7 + j] = self.output.q[7 + j].clamp(joint.lower_limit, joint.upper_limit);
        }
        difference(model, q, &self.output.q, &mut self.output.v);
        self.output.v /= dt;
        for (j, joint) in model.joints().iter().enumerate() {
            let v_max = joint.velocity_limit * self.settings.velocity_limit_fraction;
            self.output.v[6 + j] = self.output.v[6 + j].clamp(-v_max, v_max);
        }
    }

    fn assemble(&mut self, model: &Model, q: &DVector<f64>, targets: &IkTargets) {
        let s = &self.settings;
        let dt = s.dt;
        self.problem.clear();
        jacobian_center_of_mass(model, &mut self.data, q);
        compute_joint_jacobians(model, &mut self.data, q);

        // Task objectives: ½ w ‖J q̇ − ν‖² adds w JᵀJ to P and −w Jᵀν to q.
        let tasks = [
            (
                self.frames.left_palm,
                targets.left_palm,
                s.hand_linear_weight,
                s.hand_angular_weight,
            ),
            (
                self.frames.right_palm,
                targets.right_palm,
                s.hand_linear_weight,
                s.hand_angular_weight,
            ),
            (
                self.frames.left_forearm,
                targets.left_forearm,
                0.0,
                s.forearm_angular_weight,
            ),
            (
                self.frames.right_forearm,
                targets.right_forearm,
                0.0,
                s.forearm_angular_weight,
            ),
            (
                self.frames.chest,
                targets.chest,
                0.0,
                s.chest_angular_weight,
            ),
        ];
        for (frame, target, linear_weight, angular_weight) in tasks {
            let Some(target) = target else { continue };
            let placement =
                placement_and_jacobian(model, &mut self.data, frame, &mut self.jacobian);
            if let Some(position) = target.position.filter(|_| linear_weight > 0.0) {
                let nu = target.linear_velocity + (position - placement.translation) * s.task_gain;
                add_least_squares(&mut self.problem, &self.jacobian, 0, linear_weight, &nu);
            }
            if let Some(orientation) = target.orientation.filter(|_| angular_weight > 0.0) {
                let error = orientation_error(&orientation, &placement.rotation);
                let nu = target.angular_velocity + error * s.task_gain;
                add_least_squares(&mut self.problem, &self.jacobian, 3, angular_weight, &nu);
            }
        }

        // Privileged posture and regularization.
        let nv = model.nv();
        for i in 0..nv {
            self.problem.p[(i, i)] += s.regularization;
        }
        if s.kinetic_energy_weight > 0.0 {
            // Kinetic energy ½ q̇ᵀ M q̇ (Featherstone eq. 6.1 via the CRBA).
            crba(model, &mut self.data, q);
            let w = s.kinetic_energy_weight;
            self.problem.p.zip_apply(&self.data.m, |p, m| *p += w * m);
        }
        for j in 0..model.n_joints() {
            let rate = s.posture_gain * (self.privileged[j] - q[7 + j]);
            self.problem.p[(6 + j, 6 + j)] += s.posture_weight;
            self.problem.q[6 + j] -= s.posture_weight * rate;
        }

        // Feet held: J_sole q̇ = k_foot e_sole.
        for side in 0..2 {
            let sole = self.sole_error(model, side) * self.settings.foot_gain;
            let rows = 6 * side;
            self.problem
                .a_eq
                .rows_mut(rows, 6)
                .copy_from(&self.jacobian);
            self.problem.b_eq.rows_mut(rows, 6).copy_from(&sole);
        }

        // CoM over the shrunk support polygon, one row per edge: nᵀ(c + J_com q̇ dt) ≤ d − margin.
        let mut corners = [Vector2::zeros(); 8];
        for (corner, &frame) in corners.iter_mut().zip(&self.frames.corners) {
            let p = update_frame_placement(model, &mut self.data, frame).translation;
            *corner = Vector2::new(p.x, p.y);
        }
        self.polygon_len = convex_hull(&mut corners, &mut self.polygon);
        let com = Vector2::new(self.data.com.x, self.data.com.y);
        for k in 0..self.polygon_len {
            let a = self.polygon[k];
            let b = self.polygon[(k + 1) % self.polygon_len];
            let edge = b - a;
            let length = edge.norm();
            if length < 1e-9 {
                continue;
            }
            // Outward normal of a counter-clockwise polygon.
            let normal = Vector2::new(edge.y, -edge.x) / length;
            for col in 0..nv {
                self.problem.c[(k, col)] = (normal.x * self.data.jcom[(0, col)]
                    + normal.y * self.data.jcom[(1, col)])
                    * dt;
            }
            self.problem.u[k] = normal.dot(&(a - com)) - self.settings.support_margin;
        }

        // Joint position limits through q + q̇ dt, and velocity limits.
        for (j, joint) in model.joints().iter().enumerate() {
            let v_max = joint.velocity_limit * self.settings.velocity_limit_fraction;
            let position = q[7 + j];
            self.problem.x_lower[6 + j] = (-v_max).max((joint.lower_limit - position) / dt);
            self.problem.x_upper[6 + j] = v_max.min((joint.upper_limit - position) / dt);
        }
    }
}

/// Adds `½ w ‖J[rows..rows+3] x − ν‖²` to the problem's cost.
fn add_least_squares(
    problem: &mut QpProblem,
    jacobian: &Matrix6xX<f64>,
    first_row: usize,
    weight: f64,
    nu: &Vector3<f64>,
) {
    let rows = jacobian.fixed_rows::<3>(first_row);
    problem.p.gemm_tr(weight, &rows, &rows, 1.0);
    problem.q.gemv_tr(-weight, &rows, nu, 1.0);
}

/// Convex hull of `points` (Andrew's monotone chain), counter-clockwise into `hull`, without
/// collinear points; returns the number of vertices. `points` is sorted in place.
fn convex_hull(
    points: &mut [Vector2<f64>; 8],
    hull: &mut [Vector2<f64>; MAX_POLYGON_EDGES],
) -> usize {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    // Lower then upper chain; at most 2n points in the scratch.
    let mut chain = [Vector2::zeros(); 16];
    let mut len = 0;
    for p in points.iter() {
        while len >= 2 && cross(&chain[len - 2], &chain[len - 1], p) <= 0.0 {
            len -= 1;
        }
        chain[len] = *p;
        len += 1;
    }
    let lower = len + 1;
    for p in points.iter().rev().skip(1) {
        while len >= lower && cross(&chain[len - 2], &chain[len - 1], p) <= 0.0 {
            len -= 1;
        }
        chain[len] = *p;
        len += 1;
    }
    // The last point repeats the first.
    let n = (len - 1).min(MAX_POLYGON_EDGES);
    hull[..n].copy_from_slice(&chain[..n]);
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convex_hull_of_two_rectangles_is_their_bounding_rectangle() {
        let mut points = [
            Vector2::new(0.2, 0.15),
            Vector2::new(0.2, 0.02),
            Vector2::new(-0.06, 0.15),
            Vector2::new(-0.06, 0.02),
            Vector2::new(0.2, -0.02),
            Vector2::new(0.2, -0.15),
            Vector2::new(-0.06, -0.02),
            Vector2::new(-0.06, -0.15),
        ];
        let mut hull = [Vector2::zeros(); MAX_POLYGON_EDGES];
        let n = convex_hull(&mut points, &mut hull);
        assert_eq!(n, 4);
        assert_eq!(
            &hull[..4],
            &[
                Vector2::new(-0.06, -0.15),
                Vector2::new(0.2, -0.15),
                Vector2::new(0.2, 0.15),
                Vector2::new(-0.06, 0.15)
            ]
        );
    }
}
