//! Scripted developer runs of the whole control chain on the rapier plant (issue 4): the IK
//! QP streams the ghost robot at 200 Hz, the whole-body QP turns it into torques at 500 Hz,
//! plant ([`crate::sim::RapierPlant`] by default, [`PlantConfig::backend`]) steps at 1 kHz. Each [`Script`] sets the targets over time (and a push);
//! [`run_script`] returns the tracking and balance [`TrialFigures`], measured on the plant at
//! every tick.
//!
//! Between IK ticks the WBC tracks the ghost moving on at the IK's velocity from the
//! configuration the IK started from (`q_g(t) = q_k ⊕ q̇_k (t − t_k)`), so the posture reference
//! is continuous instead of a staircase that leads by one IK tick.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::control::ik::{CHEST, LEFT_PALM, RIGHT_PALM, SOLE_CORNERS};
use crate::control::{
    ActiveSetQp, FrameTarget, IkError, IkSettings, IkSolver, IkTargets, MinimumJerkPose, QpStatus,
    WbcCommand, WbcError, WbcReferences, WbcSettings, WholeBodyController,
};
use crate::pose::geodesic_angle;
use crate::robot::{
    Data, Force, FrameIndex, Model, UrdfError, center_of_mass, frames_forward_kinematics, integrate,
};
use crate::sim::{Plant, PlantConfig, PlantError, build_plant};

/// Pelvis height of the nominal standing pose, soles at z = 0 (robots/nadia/README.md).
pub const NOMINAL_PELVIS_HEIGHT: f64 = 1.001;
/// Time from which the palm errors are measured, s (the reaches end at 1.5 s).
pub const SETTLED_FROM: f64 = 2.0;
/// A sole corner higher than this above its start has lifted, m.
pub const LIFT_THRESHOLD: f64 = 1e-3;
/// A pelvis this much below its start means the robot fell, m.
pub const FALL_DROP: f64 = 0.2;

/// Duration of the reaches, s (issue 4).
const REACH_DURATION: f64 = 1.5;
/// Reach goal of each palm: 0.35 m forward of the pelvis on the arm's side at handle height.
const REACH_FORWARD: f64 = 0.35;
const REACH_SIDEWAYS: f64 = 0.25;
const REACH_HEIGHT: f64 = 1.0;
/// The push: 40 N horizontal (backward, as a door pushing against the hand) on the right palm
/// from 2 s to 4 s, after the reach.
const PUSH_FORCE: f64 = 40.0;
const PUSH_START: f64 = 2.0;
const PUSH_END: f64 = 4.0;
/// The punch: left palm 0.4 m forward in 0.4 s from 0.2 s, the chest yawing 0.15 rad to the
/// right to put the shoulder into it.
const PUNCH_DISTANCE: f64 = 0.4;
const PUNCH_DURATION: f64 = 0.4;
const PUNCH_START: f64 = 0.2;
const PUNCH_CHEST_YAW: f64 = -0.15;

/// The scripted runs of `teleassist trial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Script {
    /// Stand still from the nominal pose.
    Stand,
    /// Right palm to the reach goal along a minimum-jerk reference over 1.5 s.
    Reach,
    /// Both palms to their reach goals at once.
    ReachBoth,
    /// The reach, then 40 N backward on the right palm for 2 s.
    Push,
    /// Left palm 0.4 m forward in 0.4 s with a chest orientation target.
    Punch,
}

impl Script {
    pub const ALL: [Script; 5] = [
        Script::Stand,
        Script::Reach,
        Script::ReachBoth,
        Script::Push,
        Script::Punch,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Script::Stand => "stand",
            Script::Reach => "reach",
            Script::ReachBoth => "reach-both",
            Script::Push => "push",
            Script::Punch => "punch",
        }
    }

    /// Default duration, s: long enough to settle after the motion and be measured.
    pub fn default_duration(self) -> f64 {
        match self {
            Script::Stand => 10.0,
            Script::Reach | Script::ReachBoth => 4.0,
            Script::Push => 5.0,
            Script::Punch => 2.0,
        }
    }
}

impl std::str::FromStr for Script {
    type Err = String;
    fn from_str(s: &str) -> Result<Script, String> {
        Script::ALL
            .into_iter()
            .find(|script| script.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown script `{s}`, expected one of stand, reach, reach-both, push, punch"
                )
            })
    }
}

/// Everything a run can be configured with (default: the script's duration, every
/// component at its defaults, the push unknown to the WBC).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialOptions {
    /// Simulated seconds (default: [`Script::default_duration`]).
    pub duration: Option<f64>,
    pub ik: IkSettings,
    pub wbc: WbcSettings,
    pub plant: PlantConfig,
    /// Whether the WBC is told about the push (a feed-forward); default false: the push is an
    /// unknown disturbance left to the feedback.
    pub push_known: bool,
    /// Record the wall time of every WBC tick in [`TrialFigures::wbc_tick_seconds`] (for the
    /// benchmark's percentiles).
    pub record_wbc_tick_times: bool,
}

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("IK: {0}")]
    Ik(#[from] IkError),
    #[error("whole-body controller: {0}")]
    Wbc(#[from] WbcError),
    #[error("duration {0} s: expected a finite positive number of seconds")]
    Duration(f64),
    #[error("the model has no frame `{0}`, which the scripts need")]
    MissingFrame(&'static str),
}

/// Tracking and balance figures of one run (positions in m, angles in rad, torques as
/// fractions of the effort limits). Each is measured on the plant at every 1 ms tick.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialFigures {
    pub script: Option<Script>,
    pub simulated_seconds: f64,
    /// Palm position error to its goal from [`SETTLED_FROM`] on (max and RMS over the tracked
    /// palms); `None` without palm targets or shorter runs.
    pub palm_position_error_max: Option<f64>,
    pub palm_position_error_rms: Option<f64>,
    pub palm_orientation_error_max: Option<f64>,
    pub palm_orientation_error_rms: Option<f64>,
    /// Largest horizontal distance of the CoM from its start.
    pub com_drift: f64,
    /// Smallest distance of the CoM's ground projection to the support polygon's boundary
    /// (the initial soles' hull; negative: outside).
    pub min_com_margin: f64,
    /// Largest |pelvis height − start|.
    pub pelvis_height_change: f64,
    /// Largest horizontal displacement of a sole corner from its start.
    pub foot_slip: f64,
    /// Largest rise of a sole corner above its start.
    pub foot_lift: f64,
    /// Whether the pelvis dropped more than [`FALL_DROP`].
    pub fell: bool,
    /// Chest orientation error to its target at the end (`None` without a chest target).
    pub chest_orientation_error_end: Option<f64>,
    /// The same for the IK's ghost robot: the part of the chest error the WBC inherits.
    pub ghost_chest_orientation_error_end: Option<f64>,
    /// Largest |τ|/limit the WBC asked for (before saturation).
    pub max_effort_ratio: f64,
    /// Largest excursion of a joint beyond its position limits (0: none).
    pub max_position_limit_violation: f64,
    /// Largest |q̇|/limit.
    pub max_velocity_ratio: f64,
    /// WBC ticks whose QP failed, and IK ticks.
    pub wbc_failures: u64,
    pub ik_failures: u64,
    /// Status of the last failed WBC solve, if any.
    pub last_wbc_failure: Option<QpStatus>,
    /// WBC ticks answered by the joint hold (failures beyond the hold-last window).
    pub wbc_joint_hold_ticks: u64,
    pub wbc_ticks: u64,
    /// Most interior-point iterations of a WBC tick (both solves of a lazy tick counted as the
    /// last one's).
    pub wbc_max_iterations: u32,
    /// WBC ticks whose solve met only Clarabel's reduced tolerances (`AlmostSolved`, applied).
    pub wbc_almost_solved: u64,
    /// WBC ticks that needed the full QP (a set-aside limit was active).
    pub wbc_full_qp_solves: u64,
    /// Wall time of the WBC ticks (assembly + solve + inverse dynamics) and of the whole run, s.
    pub wbc_wall_seconds: f64,
    /// Wall time of each WBC tick, s (only with [`TrialOptions::record_wbc_tick_times`]).
    pub wbc_tick_seconds: Vec<f64>,
    pub wall_seconds: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
}

impl TrialFigures {
    /// The figures as aligned text lines.
    pub fn render(&self) -> String {
        let opt = |x: Option<f64>, scale: f64, unit: &str| match x {
            Some(v) => format!("{:.3} {unit}", v * scale),
            None => "—".to_string(),
        };
        let mut s = String::new();
        let name = self.script.map_or("custom", Script::name);
        s += &format!(
            "script                      {name} ({:.2} s simulated)\n",
            self.simulated_seconds
        );
        s += &format!(
            "palm position error ≥ 2 s   max {}  rms {}\n",
            opt(self.palm_position_error_max, 1e3, "mm"),
            opt(self.palm_position_error_rms, 1e3, "mm")
        );
        s += &format!(
            "palm orientation error ≥ 2 s max {}  rms {}\n",
            opt(self.palm_orientation_error_max, 1.0, "rad"),
            opt(self.palm_orientation_error_rms, 1.0, "rad")
        );
        s += &format!(
            "CoM horizontal drift        {:.3} mm\n",
            self.com_drift * 1e3
        );
        s += &format!(
            "min CoM margin to polygon   {:.1} mm\n",
            self.min_com_margin * 1e3
        );
        s += &format!(
            "pelvis height change        {:.3} mm\n",
            self.pelvis_height_change * 1e3
        );
        s += &format!(
            "foot slip / lift            {:.3} mm / {:.3} mm\n",
            self.foot_slip * 1e3,
            self.foot_lift * 1e3
        );
        s += &format!("fell                        {}\n", self.fell);
        s += &format!(
            "chest orientation error end {} (ghost {})\n",
            opt(self.chest_orientation_error_end, 1.0, "rad"),
            opt(self.ghost_chest_orientation_error_end, 1.0, "rad")
        );
        s += &format!("max |τ|/limit               {:.3}\n", self.max_effort_ratio);
        s += &format!(
            "joint position violation    {:.2e} rad\n",
            self.max_position_limit_violation
        );
        s += &format!(
            "max |q̇|/limit               {:.3}\n",
            self.max_velocity_ratio
        );
        s += &format!(
            "QP failures                 WBC {} of {} (last {:?}, {} in joint hold), IK {}\n",
            self.wbc_failures,
            self.wbc_ticks,
            self.last_wbc_failure,
            self.wbc_joint_hold_ticks,
            self.ik_failures
        );
        s += &format!(
            "full-QP solves              {} of {} WBC ticks (≤ {} solver iterations a tick, {} almost solved)\n",
            self.wbc_full_qp_solves,
            self.wbc_ticks,
            self.wbc_max_iterations,
            self.wbc_almost_solved
        );
        s += &format!(
            "WBC tick (mean)             {:.0} µs\n",
            self.wbc_wall_seconds / (self.wbc_ticks.max(1) as f64) * 1e6
        );
        s += &format!(
            "wall time                   {:.2} s (real-time factor {:.2})\n",
            self.wall_seconds, self.real_time_factor
        );
        s
    }
}

/// `robots/nadia/nadia.urdf` of this repository.
pub fn nadia_urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/nadia/nadia.urdf")
}

/// The nominal standing configuration (robots/nadia/README.md).
pub fn nominal_configuration(model: &Model) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    q[2] = NOMINAL_PELVIS_HEIGHT;
    q
}

/// What the script asks of the chain at one time.
#[derive(Debug, Clone, Copy, Default)]
struct Setpoint {
    targets: IkTargets,
    /// External force on the right palm (world, N).
    push: Option<Vector3<f64>>,
}

/// The time-varying targets of a script, from the start poses of the tracked frames.
struct Plan {
    script: Script,
    left: MinimumJerkPose,
    right: MinimumJerkPose,
    chest: UnitQuaternion<f64>,
}

fn reach_goal(start: &Isometry3<f64>, side: f64) -> Isometry3<f64> {
    // Hand pitched forward, palm still facing medially (tests/control_ik.rs).
    let pitch_forward =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    Isometry3::from_parts(
        Translation3::new(REACH_FORWARD, REACH_SIDEWAYS * side, REACH_HEIGHT),
        pitch_forward * start.rotation,
    )
}

impl Plan {
    fn new(
        script: Script,
        left: Isometry3<f64>,
        right: Isometry3<f64>,
        chest: UnitQuaternion<f64>,
    ) -> Plan {
        let hold = |pose: Isometry3<f64>| MinimumJerkPose {
            start: pose,
            end: pose,
            duration: 0.0,
        };
        let reach = |pose: Isometry3<f64>, side: f64| MinimumJerkPose {
            start: pose,
            end: reach_goal(&pose, side),
            duration: REACH_DURATION,
        };
        let (left_move, right_move, chest) = match script {
            Script::Stand => (hold(left), hold(right), chest),
            Script::Reach | Script::Push => (hold(left), reach(right, -1.0), chest),
            Script::ReachBoth => (reach(left, 1.0), reach(right, -1.0), chest),
            Script::Punch => {
                let mut end = left;
                end.translation.vector.x += PUNCH_DISTANCE;
                (
                    MinimumJerkPose {
                        start: left,
                        end,
                        duration: PUNCH_DURATION,
                    },
                    hold(right),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PUNCH_CHEST_YAW) * chest,
                )
            }
        };
        Plan {
            script,
            left: left_move,
            right: right_move,
            chest,
        }
    }

    /// Which palms are tracked (and measured), and whether the chest is.
    fn tracked(&self) -> ([bool; 2], bool) {
        match self.script {
            Script::Stand => ([false, false], false),
            Script::Reach | Script::Push => ([false, true], false),
            Script::ReachBoth => ([true, true], false),
            Script::Punch => ([true, false], true),
        }
    }

    fn goal(&self, side: usize) -> Isometry3<f64> {
        [self.left.end, self.right.end][side]
    }

    fn setpoint(&self, t: f64) -> Setpoint {
        let sample = |m: &MinimumJerkPose, t: f64| {
            let s = m.sample(t);
            FrameTarget {
                position: Some(s.pose.translation.vector),
                orientation: Some(s.pose.rotation),
                linear_velocity: s.linear_velocity,
                angular_velocity: s.angular_velocity,
            }
        };
        let ([left, right], chest) = self.tracked();
        let t_move = if self.script == Script::Punch {
            t - PUNCH_START
        } else {
            t
        };
        let targets = IkTargets {
            left_palm: left.then(|| sample(&self.left, t_move)),
            right_palm: right.then(|| sample(&self.right, t_move)),
            chest: chest.then(|| FrameTarget::orientation(self.chest)),
            ..IkTargets::default()
        };
        let push = (self.script == Script::Push && (PUSH_START..PUSH_END).contains(&t))
            .then(|| Vector3::new(-PUSH_FORCE, 0.0, 0.0));
        Setpoint { targets, push }
    }
}

/// Signed distance of `p` to the boundary of the counter-clockwise convex polygon (positive
/// inside).
fn polygon_margin(polygon: &[Vector2<f64>], p: &Vector2<f64>) -> f64 {
    let mut margin = f64::INFINITY;
    for k in 0..polygon.len() {
        let a = polygon[k];
        let b = polygon[(k + 1) % polygon.len()];
        let edge = b - a;
        let length = edge.norm();
        if length < 1e-9 {
            continue;
        }
        let inward = Vector2::new(-edge.y, edge.x) / length;
        margin = margin.min(inward.dot(&(p - a)));
    }
    margin
}

/// The chain of a run: the IK streaming the ghost robot, the WBC tracking it on the plant
/// (module documentation). Shared by the scripted runs and the door opening
/// ([`crate::study::door_opening`]).
///
/// Both QPs use the warm-started active-set solver ([`ActiveSetQp`]): 9–15× faster than Clarabel
/// on these problems and allocation-free, and checked against Clarabel on every IK and WBC
/// problem of `tests/control_active_set.rs`.
pub(crate) struct ControlChain {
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
    pub(crate) polygon: Vec<Vector2<f64>>,
    /// When set, the WBC's palm tasks track the ghost's palms (FK of the ghost configuration)
    /// instead of the IK's targets, so that they never pull ahead of the posture backbone.
    pub(crate) palms_from_ghost: Option<GhostPalms>,
}

/// Scratch for [`ControlChain::palms_from_ghost`].
pub(crate) struct GhostPalms {
    data: Data,
    frames: [FrameIndex; 2],
    targets: IkTargets,
}

impl GhostPalms {
    pub(crate) fn new(model: &Model) -> Result<GhostPalms, TrialError> {
        let frame = |name: &'static str| {
            model
                .frame_index(name)
                .ok_or(TrialError::MissingFrame(name))
        };
        Ok(GhostPalms {
            data: Data::new(model),
            frames: [
                frame(crate::control::ik::LEFT_PALM)?,
                frame(crate::control::ik::RIGHT_PALM)?,
            ],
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
        crate::robot::forward_kinematics(model, &mut self.data, ghost_q);
        for (slot, frame) in [&mut self.targets.left_palm, &mut self.targets.right_palm]
            .into_iter()
            .zip(self.frames)
        {
            if let Some(target) = slot.as_mut() {
                let pose = crate::robot::update_frame_placement(model, &mut self.data, frame)
                    .to_isometry();
                target.position = Some(pose.translation.vector);
                target.orientation = Some(pose.rotation);
            }
        }
        &self.targets
    }
}

impl ControlChain {
    pub(crate) fn new(
        model: &Model,
        ik: IkSettings,
        wbc: WbcSettings,
        q0: &DVector<f64>,
        plant_dt: f64,
    ) -> Result<ControlChain, TrialError> {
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
    pub(crate) fn set_privileged_posture(&mut self, q: &DVector<f64>) -> Result<(), TrialError> {
        let joints: Vec<f64> = q.iter().skip(7).copied().collect();
        self.ik.set_privileged_posture(&joints)?;
        Ok(())
    }

    /// Whether plant tick `tick` starts an IK tick (when [`ControlChain::control`] asks for
    /// new targets).
    pub(crate) fn is_ik_tick(&self, tick: u64) -> bool {
        tick.is_multiple_of(self.ik_every)
    }

    /// WBC ticks in `steps` plant ticks.
    pub(crate) fn wbc_ticks_in(&self, steps: u64) -> u64 {
        steps.div_ceil(self.wbc_every)
    }

    /// The ghost robot's configuration (the WBC's posture reference).
    pub(crate) fn ghost_configuration(&self) -> &DVector<f64> {
        &self.ghost_q
    }

    /// The chain's work before plant tick `tick` at time `t`: on IK ticks a new IK solve for
    /// `targets`, on WBC ticks new torques on the plant (with `known_wrench` fed forward).
    /// Counts into `figures`; records the tick's wall time when `record_tick_times`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn control(
        &mut self,
        model: &Model,
        plant: &mut dyn Plant,
        tick: u64,
        t: f64,
        targets: &IkTargets,
        known_wrench: Option<(FrameIndex, Force)>,
        figures: &mut TrialFigures,
        record_tick_times: bool,
    ) -> Result<(), TrialError> {
        if tick.is_multiple_of(self.ik_every) {
            self.targets = *targets;
            self.ghost_from.copy_from(&self.ghost_q);
            let output = self.ik.solve_tick(model, &self.ghost_from, &self.targets);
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
        }
        Ok(())
    }

    /// The WBC's failed solves so far.
    pub(crate) fn wbc_failures(&self) -> u64 {
        self.wbc.failures()
    }
}

/// The balance and joint-limit figures of [`TrialFigures`], measured on the plant after each
/// step against the start state.
pub(crate) struct BalanceMonitor {
    data: Data,
    corners: [FrameIndex; 8],
    corner_start: [Vector3<f64>; 8],
    com_start: Vector3<f64>,
    pelvis_start: f64,
}

impl BalanceMonitor {
    /// Starts measuring from the plant's current state.
    pub(crate) fn new(model: &Model, plant: &dyn Plant) -> Result<BalanceMonitor, TrialError> {
        let mut corners = [0; 8];
        for (slot, name) in corners.iter_mut().zip(SOLE_CORNERS) {
            *slot = model
                .frame_index(name)
                .ok_or(TrialError::MissingFrame(name))?;
        }
        let corner_start = corners.map(|c| plant.frame_pose(c).translation.vector);
        let mut data = Data::new(model);
        let q = plant.configuration();
        center_of_mass(model, &mut data, q);
        Ok(BalanceMonitor {
            com_start: data.com,
            pelvis_start: q[2],
            data,
            corners,
            corner_start,
        })
    }

    /// Folds the plant's state after a step into `figures` (`polygon`: the support polygon,
    /// empty if not known yet).
    pub(crate) fn record(
        &mut self,
        model: &Model,
        plant: &dyn Plant,
        polygon: &[Vector2<f64>],
        figures: &mut TrialFigures,
    ) {
        let q = plant.configuration();
        let v = plant.velocity();
        center_of_mass(model, &mut self.data, q);
        let com = self.data.com;
        figures.com_drift = figures
            .com_drift
            .max(Vector2::new(com.x - self.com_start.x, com.y - self.com_start.y).norm());
        if !polygon.is_empty() {
            figures.min_com_margin = figures
                .min_com_margin
                .min(polygon_margin(polygon, &Vector2::new(com.x, com.y)));
        }
        let height_change = q[2] - self.pelvis_start;
        figures.pelvis_height_change = figures.pelvis_height_change.max(height_change.abs());
        figures.fell |= height_change < -FALL_DROP;
        for (&c, start) in self.corners.iter().zip(&self.corner_start) {
            let p = plant.frame_pose(c).translation.vector;
            figures.foot_slip = figures
                .foot_slip
                .max(Vector2::new(p.x - start.x, p.y - start.y).norm());
            figures.foot_lift = figures.foot_lift.max(p.z - start.z);
        }
        for (j, joint) in model.joints().iter().enumerate() {
            let position = q[7 + j];
            let violation = (position - joint.upper_limit).max(joint.lower_limit - position);
            figures.max_position_limit_violation =
                figures.max_position_limit_violation.max(violation);
            figures.max_velocity_ratio = figures
                .max_velocity_ratio
                .max(v[6 + j].abs() / joint.velocity_limit);
        }
    }
}

/// Reads and parses the URDF at `urdf_path`, returning the model and its text (the plant
/// builds its bodies from the text).
pub(crate) fn load_model(urdf_path: &Path) -> Result<(Model, String), TrialError> {
    let text = std::fs::read_to_string(urdf_path).map_err(|source| TrialError::Read {
        path: urdf_path.to_path_buf(),
        source,
    })?;
    let model = Model::from_urdf_str(&text)?;
    Ok((model, text))
}

/// Runs `script` on nadia from the URDF at `urdf_path` (see the module documentation).
pub fn run_script(
    script: Script,
    urdf_path: &Path,
    options: &TrialOptions,
) -> Result<TrialFigures, TrialError> {
    let duration = options.duration.unwrap_or(script.default_duration());
    if !(duration.is_finite() && duration > 0.0) {
        return Err(TrialError::Duration(duration));
    }
    let (model, text) = load_model(urdf_path)?;
    let q0 = nominal_configuration(&model);
    let (mut plant, _) = build_plant(model.clone(), &text, options.plant.clone(), &q0, &[])?;
    let plant_dt = plant.dt();
    let mut chain = ControlChain::new(
        &model,
        options.ik.clone(),
        options.wbc.clone(),
        &q0,
        plant_dt,
    )?;
    let find = |name: &'static str| {
        model
            .frame_index(name)
            .ok_or(TrialError::MissingFrame(name))
    };
    let palms = [find(LEFT_PALM)?, find(RIGHT_PALM)?];
    let chest = find(CHEST)?;
    let mut balance = BalanceMonitor::new(&model, &*plant)?;

    let pose = |plant: &dyn Plant, frame| plant.frame_pose(frame);
    let plan = Plan::new(
        script,
        pose(&*plant, palms[0]),
        pose(&*plant, palms[1]),
        pose(&*plant, chest).rotation,
    );
    let (tracked_palms, tracked_chest) = plan.tracked();

    let steps = (duration / plant_dt).round() as u64;
    let right_palm_body = model.frames()[palms[1]].body;

    let mut figures = TrialFigures {
        script: Some(script),
        simulated_seconds: steps as f64 * plant_dt,
        min_com_margin: f64::INFINITY,
        ..TrialFigures::default()
    };
    let mut setpoint = Setpoint::default();
    if options.record_wbc_tick_times {
        figures
            .wbc_tick_seconds
            .reserve(chain.wbc_ticks_in(steps) as usize);
    }
    let (mut position_sq, mut orientation_sq, mut samples) = (0.0, 0.0, 0u64);
    let (mut position_max, mut orientation_max) = (0.0_f64, 0.0_f64);

    let start = Instant::now();
    for tick in 0..steps {
        let t = tick as f64 * plant_dt;
        if chain.is_ik_tick(tick) {
            setpoint = plan.setpoint(t);
        }
        let known_wrench = setpoint.push.filter(|_| options.push_known).map(|force| {
            (
                palms[1],
                Force {
                    linear: force,
                    angular: Vector3::zeros(),
                },
            )
        });
        chain.control(
            &model,
            &mut *plant,
            tick,
            t,
            &setpoint.targets,
            known_wrench,
            &mut figures,
            options.record_wbc_tick_times,
        )?;
        match setpoint.push {
            Some(force) => {
                // Force at the palm: moment about the palm body's origin.
                let palm = pose(&*plant, palms[1]).translation.vector;
                let body = plant.body_pose(right_palm_body).translation.vector;
                let moment = (palm - body).cross(&force);
                plant.set_external_wrench(
                    right_palm_body,
                    Force {
                        linear: force,
                        angular: moment,
                    },
                )?;
            }
            None => plant.clear_external_wrenches(),
        }
        plant.step();

        // Figures on the measured state after the step.
        let t = (tick + 1) as f64 * plant_dt;
        balance.record(&model, &*plant, &chain.polygon, &mut figures);
        if t >= SETTLED_FROM - 1e-9 {
            for side in 0..2 {
                if !tracked_palms[side] {
                    continue;
                }
                let goal = plan.goal(side);
                let palm = pose(&*plant, palms[side]);
                let position = (palm.translation.vector - goal.translation.vector).norm();
                let orientation = geodesic_angle(&palm.rotation, &goal.rotation);
                position_max = position_max.max(position);
                orientation_max = orientation_max.max(orientation);
                position_sq += position * position;
                orientation_sq += orientation * orientation;
                samples += 1;
            }
        }
    }
    figures.wall_seconds = start.elapsed().as_secs_f64();
    figures.real_time_factor = figures.simulated_seconds / figures.wall_seconds.max(1e-9);
    figures.wbc_failures = chain.wbc_failures();
    if samples > 0 {
        let n = samples as f64;
        figures.palm_position_error_max = Some(position_max);
        figures.palm_orientation_error_max = Some(orientation_max);
        figures.palm_position_error_rms = Some((position_sq / n).sqrt());
        figures.palm_orientation_error_rms = Some((orientation_sq / n).sqrt());
    }
    if tracked_chest {
        let chest_now = pose(&*plant, chest).rotation;
        figures.chest_orientation_error_end = Some(geodesic_angle(&chest_now, &plan.chest));
        let mut data = Data::new(&model);
        frames_forward_kinematics(&model, &mut data, chain.ghost_configuration());
        let ghost_chest = data.o_m_f[chest].to_isometry().rotation;
        figures.ghost_chest_orientation_error_end = Some(geodesic_angle(&ghost_chest, &plan.chest));
    }
    Ok(figures)
}
