//! The shapes that can hide the marker from the camera, and the ray casts against them.
//!
//! Perception owns this set rather than querying the plant's collision world: a real camera
//! sees geometry, not the physics engine, and keeping the set here keeps the module boundary of
//! DESIGN §2 (perception never reaches into the plant). The caller inserts the shapes once
//! (door leaf and frame, robot arm links, …) and updates their world poses every camera tick
//! through the handles; updating allocates nothing.

use nalgebra::{Point3, Translation3, Vector3};
use rapier3d_f64::parry::math::{Pose as ParryPose, Vector as ParryVector};
use rapier3d_f64::parry::query::Ray;
use rapier3d_f64::parry::shape::SharedShape;

use crate::pose::Pose;
use crate::scenario::Door;

/// Names one occluder of an [`Occluders`] set; handles are given out in insertion order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct OccluderHandle(usize);

impl OccluderHandle {
    /// Position in insertion order (0 for the first shape inserted).
    pub fn index(self) -> usize {
        self.0
    }
}

/// Parry shapes with world poses. Queries visit them in insertion order, so results never
/// depend on hashing.
#[derive(Clone, Default)]
pub struct Occluders {
    shapes: Vec<SharedShape>,
    poses: Vec<ParryPose>,
}

impl std::fmt::Debug for Occluders {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Occluders")
            .field("len", &self.shapes.len())
            .finish()
    }
}

fn parry_pose(t: &Pose) -> ParryPose {
    (*t).into()
}

fn parry_vector(v: &Vector3<f64>) -> ParryVector {
    ParryVector::new(v.x, v.y, v.z)
}

impl Occluders {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `shape` at `t_world_shape` and returns its handle.
    pub fn insert(&mut self, shape: SharedShape, t_world_shape: &Pose) -> OccluderHandle {
        self.shapes.push(shape);
        self.poses.push(parry_pose(t_world_shape));
        OccluderHandle(self.shapes.len() - 1)
    }

    /// Adds a box with the given half extents, centred at `t_world_box`.
    pub fn insert_box(
        &mut self,
        half_extents_m: &Vector3<f64>,
        t_world_box: &Pose,
    ) -> OccluderHandle {
        self.insert(
            SharedShape::cuboid(half_extents_m.x, half_extents_m.y, half_extents_m.z),
            t_world_box,
        )
    }

    /// Moves an occluder. Allocation-free; call it every camera tick for moving bodies.
    ///
    /// # Panics
    /// If `handle` was not returned by this set (a programming error, not user input).
    pub fn set_pose(&mut self, handle: OccluderHandle, t_world_shape: &Pose) {
        self.poses[handle.0] = parry_pose(t_world_shape);
    }

    /// The world pose of an occluder.
    ///
    /// # Panics
    /// If `handle` was not returned by this set.
    pub fn pose(&self, handle: OccluderHandle) -> Pose {
        self.poses[handle.0].into()
    }

    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The first occluder, in insertion order, that the segment from `from` toward `to` meets
    /// before it comes within `stop_short_m` of `to`. Shapes are solid: a segment starting
    /// inside one is blocked by it (so the camera's own head must not be in the set).
    pub fn first_blocker(
        &self,
        from: &Point3<f64>,
        to: &Point3<f64>,
        stop_short_m: f64,
    ) -> Option<OccluderHandle> {
        let delta = to - from;
        let length = delta.norm();
        let reach = length - stop_short_m;
        if reach <= 0.0 {
            return None;
        }
        // Unit direction: the time of impact is then a distance in metres.
        let ray = Ray::new(parry_vector(&from.coords), parry_vector(&(delta / length)));
        self.shapes
            .iter()
            .zip(&self.poses)
            .position(|(shape, pose)| shape.cast_ray(pose, &ray, reach, true).is_some())
            .map(OccluderHandle)
    }
}

/// The closed leaf of `door` as a box: half extents and the box centre in the door frame
/// (origin on the floor at the leaf centre, so the centre is at half height). Multiply by the
/// leaf's world pose (the door frame when shut) to place it.
pub fn door_leaf_box(door: &Door) -> (Vector3<f64>, Pose) {
    (
        Vector3::new(
            0.5 * door.thickness_m,
            0.5 * door.width_m,
            0.5 * door.height_m,
        ),
        Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.5 * door.height_m),
            nalgebra::UnitQuaternion::identity(),
        ),
    )
}
