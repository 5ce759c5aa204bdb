//! The robot's balance as a trial's history shows it ([`BalanceTrace`]): where the centre of
//! mass and the feet's centre of pressure are against the support polygon, and the wrench the
//! world exerts on the robot besides its feet (the grasped lever through the hand, any part of
//! the robot touching the door), which no plant reports directly.
//!
//! That wrench comes from the centroidal momentum balance `ḣ_G = W_feet + W_other + m g`, all
//! moments about the centre of mass (Orin, Goswami & Lee 2013): over each history interval the
//! change of `h_G` ([`ccrba`]) divided by its length, minus the feet's mean wrench (each step's
//! contact wrench from the plant, its moment moved to that step's CoM) and the weight. Exact up
//! to the integrator's discretization, it needs nothing of how an engine models a weld or a
//! contact, so both plants are measured the same way. The centre of pressure is that of the
//! feet's mean wrench on the ground plane (the soles' height at the start); the capture point
//! that of the linear inverted pendulum (Pratt et al., "Capture point", Humanoids 2006).
//!
//! Only a trial that keeps its history pays for this: one wrench transfer per step, one
//! [`ccrba`] per history sample.

use nalgebra::{Vector2, Vector3, Vector6};

use super::metrics::polygon_margin;
use crate::control::ik::{LEFT_SOLE, RIGHT_SOLE};
use crate::robot::{Data, FrameIndex, GRAVITY, MissingFrame, Model, ccrba};
use crate::sim::{Plant, Side};

/// The balance figures of one history sample (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceSample {
    pub com: Vector3<f64>,
    /// Signed distance of the CoM's ground projection to the support polygon's edge, m
    /// (positive inside; NaN before the polygon is known).
    pub com_margin_m: f64,
    /// Signed distance of the instantaneous capture point `c + ċ/ω` (ω = √(g / c_z), the
    /// linear inverted pendulum) to the support polygon's edge, m: outside, the robot cannot
    /// stop without a step, whatever its ankles do.
    pub capture_margin_m: f64,
    /// Signed distance of the ghost robot's CoM (the IK's output, whose CoM the whole-body
    /// controller tracks) to the same polygon, m: where the controller is asked to hold the
    /// CoM.
    pub ghost_com_margin_m: f64,
    /// The feet's centre of pressure over the interval (NaN without a vertical load).
    pub cop: Vector2<f64>,
    /// Its signed distance to the support polygon's edge, m: at 0 the feet begin to tip.
    pub cop_margin_m: f64,
    /// The feet's mean force over the interval, N.
    pub feet_force: Vector3<f64>,
    /// The mean external wrench besides the feet over the interval: force, N, and moment
    /// about the CoM, N m (zero for the first sample).
    pub other_force: Vector3<f64>,
    pub other_moment: Vector3<f64>,
}

/// Accumulates the feet's wrench between history samples (module documentation).
pub(super) struct BalanceTrace {
    data: Data,
    soles: [FrameIndex; 2],
    ground_z: f64,
    /// Σ dt · feet force, Σ dt · feet moment about each step's CoM, and about the world origin.
    feet_impulse: Vector3<f64>,
    feet_angular_impulse_com: Vector3<f64>,
    feet_angular_impulse_origin: Vector3<f64>,
    elapsed_s: f64,
    /// `h_G` at the previous sample.
    last_momentum: Option<Vector6<f64>>,
}

impl BalanceTrace {
    pub fn new(model: &Model, plant: &dyn Plant) -> Result<BalanceTrace, MissingFrame> {
        let frame = |name: &'static str| model.frame_index(name).ok_or(MissingFrame(name));
        let soles = [frame(LEFT_SOLE)?, frame(RIGHT_SOLE)?];
        let ground_z = soles
            .iter()
            .map(|&s| plant.frame_pose(s).translation.z)
            .sum::<f64>()
            / 2.0;
        Ok(BalanceTrace {
            data: Data::new(model),
            soles,
            ground_z,
            feet_impulse: Vector3::zeros(),
            feet_angular_impulse_com: Vector3::zeros(),
            feet_angular_impulse_origin: Vector3::zeros(),
            elapsed_s: 0.0,
            last_momentum: None,
        })
    }

    /// Adds the feet's contact wrench of the step just taken (`com`: the CoM after it).
    pub fn after_step(&mut self, plant: &dyn Plant, com: &Vector3<f64>) {
        let dt = plant.dt();
        for side in [Side::Left, Side::Right] {
            let contact = plant.foot_contact(side);
            let sole = plant
                .frame_pose(self.soles[side.index()])
                .translation
                .vector;
            let force = contact.wrench.linear;
            // The plant gives the moment about the sole frame's origin.
            let about_origin = contact.wrench.angular + sole.cross(&force);
            self.feet_impulse += force * dt;
            self.feet_angular_impulse_origin += about_origin * dt;
            self.feet_angular_impulse_com += (about_origin - com.cross(&force)) * dt;
        }
        self.elapsed_s += dt;
    }

    /// The sample for the plant's state now, closing the interval since the last one.
    pub fn sample(
        &mut self,
        model: &Model,
        plant: &dyn Plant,
        polygon: &[Vector2<f64>],
    ) -> BalanceSample {
        ccrba(
            model,
            &mut self.data,
            plant.configuration(),
            plant.velocity(),
        );
        let com = self.data.com;
        let momentum = self.data.hg;
        let omega = (-GRAVITY.z / com.z.max(1e-3)).sqrt();
        let capture = Vector2::new(
            com.x + self.data.vcom.x / omega,
            com.y + self.data.vcom.y / omega,
        );
        let span = self.elapsed_s;
        let mean = |impulse: Vector3<f64>| {
            if span > 0.0 {
                impulse / span
            } else {
                Vector3::zeros()
            }
        };
        let feet_force = mean(self.feet_impulse);
        let feet_moment_com = mean(self.feet_angular_impulse_com);
        let feet_moment_origin = mean(self.feet_angular_impulse_origin);
        let (other_force, other_moment) = match self.last_momentum {
            Some(last) if span > 0.0 => {
                let rate = (momentum - last) / span;
                let weight = GRAVITY * self.data.mass;
                (
                    rate.fixed_rows::<3>(0) - feet_force - weight,
                    rate.fixed_rows::<3>(3) - feet_moment_com,
                )
            }
            _ => (Vector3::zeros(), Vector3::zeros()),
        };
        // The ground-plane point where the feet's mean wrench has no horizontal moment.
        let cop = if feet_force.z > 1e-6 {
            let ground = Vector3::new(0.0, 0.0, self.ground_z);
            let about_ground = feet_moment_origin - ground.cross(&feet_force);
            Vector2::new(
                -about_ground.y / feet_force.z,
                about_ground.x / feet_force.z,
            )
        } else {
            Vector2::repeat(f64::NAN)
        };
        let margin = |p: Vector2<f64>| {
            if polygon.is_empty() {
                f64::NAN
            } else {
                polygon_margin(polygon, &p)
            }
        };
        self.feet_impulse = Vector3::zeros();
        self.feet_angular_impulse_com = Vector3::zeros();
        self.feet_angular_impulse_origin = Vector3::zeros();
        self.elapsed_s = 0.0;
        self.last_momentum = Some(momentum);
        BalanceSample {
            com,
            com_margin_m: margin(Vector2::new(com.x, com.y)),
            capture_margin_m: margin(capture),
            ghost_com_margin_m: f64::NAN,
            cop,
            cop_margin_m: margin(cop),
            feet_force,
            other_force,
            other_moment,
        }
    }
}
