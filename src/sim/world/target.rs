//! Punch targets: static boxes that register the robot's hits (DESIGN §6.3, §8).
//!
//! A target is a **sensor** volume: it detects overlap with the robot's colliders but exerts
//! no force, so a punch trajectory is not bent by the pad (the punch study compares
//! trajectories; a solid pad would stop the fist and disturb the whole-body controller for a
//! measurement that only needs the moment and speed of impact). It is no engine's collider:
//! after each step either plant tests it against the robot's collision primitives with parry
//! at the poses of that step (an AABB test, then the exact contact query), so both engines
//! detect the same way (and rapier's narrow phase, which runs at the start of a step, would
//! report an entry one to two ticks late).
//!
//! A **touch** is recorded when a robot body starts overlapping the box: which model body
//! and URDF link, the tick, the contact point and the **impact speed**, the velocity of that
//! body's material point at the contact point along the inward normal of the face it entered
//! through (the target is static, so this is the relative normal speed). The contact is
//! parry's shape-against-shape contact (deepest point, face normal). A touch is a **hit** when
//! that speed reaches the target's `hit_speed_threshold_m_per_s`. A body must leave the box
//! before it can touch it again.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d_f64::parry::math::Pose;
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::{Cuboid, Shape};

use super::convert::{glam, na, pose};
use super::handles::{TargetId, WorldBox, WorldBoxKind};
use crate::robot::FrameIndex;
use crate::scenario::schema::PunchTarget;
use crate::sim::PlantError;

/// A robot body entering a target (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetTouch {
    pub target: TargetId,
    /// Tick of the step after which the overlap was first seen.
    pub tick: u64,
    /// Model body that entered (indexed as in [`crate::robot::Model`]).
    pub body: usize,
    /// Model frame of the URDF link whose collider entered.
    pub link: FrameIndex,
    /// Contact point on the robot's collider, world.
    pub point: Point3<f64>,
    /// Inward normal of the target face, world.
    pub normal: Vector3<f64>,
    /// Speed of the body's point along `normal`, m/s (positive into the target).
    pub impact_speed_m_per_s: f64,
    /// `impact_speed_m_per_s ≥` the target's threshold.
    pub is_hit: bool,
}

/// One robot collision shape at its pose after a step, for the overlap tests.
pub(crate) struct RobotShape<'a> {
    pub shape: &'a dyn Shape,
    pub pose: Pose,
    /// Model body.
    pub body: usize,
    /// Model frame of the URDF link.
    pub link: FrameIndex,
}

/// One target: its box and the overlap state of every robot body.
#[derive(Debug, Clone)]
pub(crate) struct TargetBody {
    pub pose: Isometry3<f64>,
    pub half_extents: Vector3<f64>,
    threshold: f64,
    shape: Cuboid,
    shape_pose: Pose,
    aabb: Aabb,
    /// Per model body: overlapping after the previous step.
    inside: Vec<bool>,
    /// Per model body: overlapping after this step (scratch).
    overlapping: Vec<bool>,
}

impl TargetBody {
    pub fn build(target: &PunchTarget, n_bodies: usize) -> Result<TargetBody, PlantError> {
        let invalid = |field, value: String, expected| PlantError::InvalidConfig {
            field,
            value,
            expected,
        };
        let pose_of = crate::scenario::pose_of(&target.pose)
            .filter(|p| p.translation.vector.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                invalid(
                    "punch_target.pose",
                    format!("{:?}", target.pose),
                    "a finite position and a unit quaternion",
                )
            })?;
        if !target.size_m.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(invalid(
                "punch_target.size_m",
                format!("{:?}", target.size_m),
                "three finite sizes > 0",
            ));
        }
        let threshold = target.hit_speed_threshold_m_per_s;
        if !(threshold.is_finite() && threshold >= 0.0) {
            return Err(invalid(
                "punch_target.hit_speed_threshold_m_per_s",
                threshold.to_string(),
                "a finite speed ≥ 0",
            ));
        }
        let [x, y, z] = target.size_m;
        let half_extents = Vector3::new(0.5 * x, 0.5 * y, 0.5 * z);
        let shape = Cuboid::new(glam(&half_extents));
        let shape_pose = pose(&pose_of);
        let aabb = shape.aabb(&shape_pose);
        Ok(TargetBody {
            pose: pose_of,
            half_extents,
            threshold,
            shape,
            shape_pose,
            aabb,
            inside: vec![false; n_bodies],
            overlapping: vec![false; n_bodies],
        })
    }

    /// Records the touches of this step into `touches`. `shapes` are the robot's collision
    /// shapes at their poses after the step (bodies in model order, a stable order within a
    /// body); `velocity_at(body, point)` is the world velocity of a body's material point.
    pub fn detect<'a>(
        &mut self,
        shapes: impl Iterator<Item = RobotShape<'a>>,
        velocity_at: impl Fn(usize, &Point3<f64>) -> Vector3<f64>,
        id: TargetId,
        tick: u64,
        touches: &mut Vec<TargetTouch>,
    ) {
        for slot in &mut self.overlapping {
            *slot = false;
        }
        for rs in shapes {
            if !rs.shape.compute_aabb(&rs.pose).intersects(&self.aabb) {
                continue;
            }
            let Ok(Some(contact)) =
                query::contact(&self.shape_pose, &self.shape, &rs.pose, rs.shape, 0.0)
            else {
                continue;
            };
            if contact.dist >= 0.0 {
                continue;
            }
            let first_this_step = !self.overlapping[rs.body];
            self.overlapping[rs.body] = true;
            if self.inside[rs.body] || !first_this_step {
                continue;
            }
            // normal1 points out of the target; inward is its opposite.
            let normal = -na(contact.normal1);
            let point = Point3::from(na(contact.point2));
            let speed = velocity_at(rs.body, &point).dot(&normal);
            touches.push(TargetTouch {
                target: id,
                tick,
                body: rs.body,
                link: rs.link,
                point,
                normal,
                impact_speed_m_per_s: speed,
                is_hit: speed >= self.threshold,
            });
        }
        std::mem::swap(&mut self.inside, &mut self.overlapping);
    }

    /// The target's box.
    pub fn world_box(&self, id: TargetId) -> WorldBox {
        WorldBox {
            pose: self.pose,
            half_extents: self.half_extents,
            kind: WorldBoxKind::PunchTarget(id),
        }
    }

    /// Forgets every overlap (a new trial).
    pub fn reset(&mut self) {
        for inside in &mut self.inside {
            *inside = false;
        }
    }
}
