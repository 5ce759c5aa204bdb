//! Punch targets: static boxes that register the robot's hits (DESIGN §6.3, §8).
//!
//! A target is a **sensor** box on a fixed body: it detects overlap with the robot's colliders
//! but exerts no force, so a punch trajectory is not bent by the pad (the punch study compares
//! trajectories; a solid pad would stop the fist and disturb the whole-body controller for a
//! measurement that only needs the moment and speed of impact).
//!
//! A **touch** is recorded when a robot body's collider starts overlapping the box (after the
//! step in which it entered): which model body and URDF link, the tick, the contact point and
//! the **impact speed**, the velocity of that body's material point at the contact point along
//! the inward normal of the face it entered through (the target is static, so this is the
//! relative normal speed). The contact comes from parry's shape-against-shape contact query
//! (deepest point, face normal). A touch is a **hit** when that speed reaches the target's
//! `hit_speed_threshold_m_per_s`. A body must leave the box before it can touch it again.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::dynamics::RigidBodyBuilder;
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle};
use rapier3d_f64::parry::query;
use rapier3d_f64::pipeline::PhysicsWorld;

use super::PlantError;
use super::rapier::{ENVIRONMENT_GROUPS, na, robot_collider_owner};
use crate::robot::FrameIndex;
use crate::scenario::schema::PunchTarget;

/// Index of a punch target in the plant, in the order the targets were added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TargetId(pub(crate) usize);

impl TargetId {
    /// 0 for the first target added, 1 for the next …
    pub fn index(self) -> usize {
        self.0
    }
}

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

/// One target in the rapier world.
#[derive(Debug, Clone)]
pub(super) struct TargetBody {
    pub pose: Isometry3<f64>,
    pub half_extents: Vector3<f64>,
    threshold: f64,
    pub collider: ColliderHandle,
    /// Per model body: overlapping after the previous step.
    inside: Vec<bool>,
    /// Per model body: an overlapping collider after this step (scratch).
    entering: Vec<Option<(ColliderHandle, FrameIndex)>>,
}

impl TargetBody {
    pub fn build(
        world: &mut PhysicsWorld,
        target: &PunchTarget,
        n_bodies: usize,
    ) -> Result<TargetBody, PlantError> {
        let invalid = |field, value: String, expected| PlantError::InvalidConfig {
            field,
            value,
            expected,
        };
        let pose = crate::scenario::pose_of(&target.pose)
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
        let body = world
            .bodies
            .insert(RigidBodyBuilder::fixed().pose(super::rapier::pose(&pose)));
        let collider = world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z)
                .sensor(true)
                .collision_groups(ENVIRONMENT_GROUPS),
            body,
            &mut world.bodies,
        );
        Ok(TargetBody {
            pose,
            half_extents,
            threshold,
            collider,
            inside: vec![false; n_bodies],
            entering: vec![None; n_bodies],
        })
    }

    /// Records the touches of this step into `touches` (bodies in model order).
    pub fn detect(
        &mut self,
        world: &PhysicsWorld,
        id: TargetId,
        tick: u64,
        touches: &mut Vec<TargetTouch>,
    ) {
        for slot in &mut self.entering {
            *slot = None;
        }
        for (h1, c1, h2, c2, intersecting) in world.intersection_pairs_with(self.collider) {
            if !intersecting {
                continue;
            }
            let (other, collider) = if h1 == self.collider {
                (h2, c2)
            } else {
                (h1, c1)
            };
            if let Some((body, link)) = robot_collider_owner(collider.user_data)
                && body < self.entering.len()
            {
                // Keep the lowest collider handle: independent of the pair iteration order.
                match self.entering[body] {
                    Some((h, _)) if h.into_raw_parts() <= other.into_raw_parts() => {}
                    _ => self.entering[body] = Some((other, link)),
                }
            }
        }
        for body in 0..self.entering.len() {
            let now = self.entering[body];
            let was_inside = self.inside[body];
            self.inside[body] = now.is_some();
            let Some((collider, link)) = now else {
                continue;
            };
            if was_inside {
                continue;
            }
            let c = &world.colliders[collider];
            let target = &world.colliders[self.collider];
            let Ok(Some(contact)) = query::contact(
                target.position(),
                target.shape(),
                c.position(),
                c.shape(),
                0.0,
            ) else {
                continue;
            };
            // normal1 points out of the target; inward is its opposite.
            let normal = -na(contact.normal1);
            let point = Point3::from(na(contact.point2));
            let velocity = c
                .parent()
                .map(|rb| na(world.bodies[rb].velocity_at_point(contact.point2)))
                .unwrap_or_else(Vector3::zeros);
            let speed = velocity.dot(&normal);
            touches.push(TargetTouch {
                target: id,
                tick,
                body,
                link,
                point,
                normal,
                impact_speed_m_per_s: speed,
                is_hit: speed >= self.threshold,
            });
        }
    }

    /// Forgets every overlap (a new trial).
    pub fn reset(&mut self) {
        for inside in &mut self.inside {
            *inside = false;
        }
    }
}
