//! Handles of a plant's world objects and the plain boxes that show them: a [`DoorId`] or a
//! [`TargetId`] is an object's place in the order the plant added it (the scenario's file
//! order), the same on every backend; a [`WorldBox`] is one box of an object at its current
//! pose, for perception's occluders and for drawing.

use nalgebra::{Isometry3, Vector3};

/// Index of a door in the plant, in the order the doors were added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DoorId(pub(crate) usize);

impl DoorId {
    /// 0 for the first door added, 1 for the next …
    pub fn index(self) -> usize {
        self.0
    }
}

/// Index of a punch target in the plant, in the order the targets were added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TargetId(pub(crate) usize);

impl TargetId {
    /// 0 for the first target added, 1 for the next …
    pub fn index(self) -> usize {
        self.0
    }
}

/// A box in the world, in plain form (for occlusion ray casts and drawing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldBox {
    /// Pose of the box centre, axes along the box edges.
    pub pose: Isometry3<f64>,
    /// Half extents along the box's X, Y, Z, m.
    pub half_extents: Vector3<f64>,
    pub kind: WorldBoxKind,
}

/// What a [`WorldBox`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldBoxKind {
    DoorLeaf(DoorId),
    /// A jamb or the head of a door frame.
    DoorFrame(DoorId),
    PunchTarget(TargetId),
}
