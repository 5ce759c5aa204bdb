//! What a trial measures on the plant after every step (ground truth): balance (CoM drift and
//! margin to the support polygon, pelvis height, foot slip and lift, falls), joint limits,
//! effort, the QP's failures and fallbacks, and the wall time they took. Gathered in
//! [`TrialFigures`].

use nalgebra::{Vector2, Vector3};

use crate::control::QpStatus;
use crate::control::ik::SOLE_CORNERS;
use crate::operator::Script;
use crate::robot::{Data, FrameIndex, MissingFrame, Model, center_of_mass};
use crate::sim::Plant;

/// A sole corner higher than this above its start has lifted, m.
pub const LIFT_THRESHOLD: f64 = 1e-3;
/// A pelvis this much below its start means the robot fell, m.
pub const FALL_DROP: f64 = 0.2;

/// Tracking and balance figures of one trial (positions in m, angles in rad, torques as
/// fractions of the effort limits). Each is measured on the plant at every 1 ms tick.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialFigures {
    pub script: Option<Script>,
    pub simulated_seconds: f64,
    /// Palm position error to its goal from the driver's [`SettleGoals::from_s`](crate::operator::SettleGoals::from_s) on (max and
    /// RMS over the goal palms); `None` without palm goals or shorter runs.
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
    /// Chest orientation error to its goal at the end (`None` without a chest goal).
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
    /// Wall time of each WBC tick, s (only with [`Recording::wbc_tick_times`](super::Recording)).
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

/// Signed distance of `p` to the boundary of the counter-clockwise convex polygon (positive
/// inside).
pub(super) fn polygon_margin(polygon: &[Vector2<f64>], p: &Vector2<f64>) -> f64 {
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

/// The balance and joint-limit figures of [`TrialFigures`], measured on the plant after each
/// step against the start state.
pub struct BalanceMonitor {
    data: Data,
    corners: [FrameIndex; 8],
    corner_start: [Vector3<f64>; 8],
    com_start: Vector3<f64>,
    pelvis_start: f64,
}

impl BalanceMonitor {
    /// Starts measuring from the plant's current state.
    pub fn new(model: &Model, plant: &dyn Plant) -> Result<BalanceMonitor, MissingFrame> {
        let mut corners = [0; 8];
        for (slot, name) in corners.iter_mut().zip(SOLE_CORNERS) {
            *slot = model.frame_index(name).ok_or(MissingFrame(name))?;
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

    /// The CoM the last [`BalanceMonitor::record`] computed (world).
    pub fn com(&self) -> &Vector3<f64> {
        &self.data.com
    }

    /// Folds the plant's state after a step into `figures` (`polygon`: the support polygon,
    /// empty if not known yet).
    pub fn record(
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
